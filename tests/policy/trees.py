"""Hand-written trees the policy tests share."""

from __future__ import annotations

from typing import Any

SLOW_NEAR_USER: dict[str, Any] = {
    "trees": [
        {
            "parameter": "movement_speed",
            "root": {
                "question": "Is the robot approaching the user?",
                "variable": "approaching_user",
                "op": "eq",
                "value": True,
                "yes": {"level": "low", "because": "startles easily (Client Factors)"},
                "no": {
                    "question": "Is the robot within 1 m of the user?",
                    "variable": "distance_to_user_m",
                    "op": "lt",
                    "value": 1.0,
                    "yes": {"level": "low"},
                    "no": {"level": "medium"},
                },
            },
        },
        {
            "parameter": "notification_frequency",
            "root": {
                "question": "Is the robot out of the user's view?",
                "variable": "in_user_view",
                "op": "eq",
                "value": False,
                "yes": {"level": "high"},
                "no": {"level": "medium"},
            },
        },
        {
            "parameter": "standoff_distance",
            "root": {
                "question": "Is the robot on the user's left?",
                "variable": "user_side",
                "op": "in",
                "value": ["left", "behind"],
                "yes": {"level": "high"},
                "no": {"level": "medium"},
            },
        },
    ]
}

FULL_STATE: dict[str, Any] = {
    "task_phase": "approach_user",
    "carrying_object": True,
    "object_name": "plate",
    "approaching_user": False,
    "user_side": "left",
    "distance_to_user_m": 0.8,
    "arm_extended": False,
    "base_moving": True,
    "in_user_view": True,
}


def tree_with(root: dict[str, Any], parameter: str = "movement_speed") -> dict[str, Any]:
    """A policy set whose ``parameter`` tree is ``root`` and the other two are valid leaves."""
    others = [
        {"parameter": p, "root": {"level": "medium"}}
        for p in ("movement_speed", "notification_frequency", "standoff_distance")
        if p != parameter
    ]
    return {"trees": [{"parameter": parameter, "root": root}, *others]}


def decision(variable: str, op: str, value: Any, yes: Any, no: Any) -> dict[str, Any]:
    return {
        "question": f"{variable} {op} {value}?",
        "variable": variable,
        "op": op,
        "value": value,
        "yes": yes,
        "no": no,
    }


LOW, MED, HIGH = {"level": "low"}, {"level": "medium"}, {"level": "high"}
