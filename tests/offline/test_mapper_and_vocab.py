"""The mapper's trees and contexts with other tasks, parameters and variables."""

from __future__ import annotations

import pytest

from stretch_pref.errors import InputError
from stretch_pref.llm.offline import UnsupportedStep, respond
from stretch_pref.policy.checker import check, to_policy_set
from stretch_pref.policy.engine import CompiledPolicy
from tests.offline.chain import run_chain
from tests.offline.helpers import context


def _mapping(beliefs: list[dict], ctx) -> dict:  # type: ignore[no-untyped-def]
    return respond(
        {
            "step": "mapping",
            "request_id": "r",
            "candidate": 0,
            "beliefs": beliefs,
            "parameters": [p.model_dump(mode="json") for p in ctx.params],
            "state_variables": [v.model_dump(mode="json") for v in ctx.variables],
            "max_depth": 8,
        }
    )


def _belief(param: str, default: str, exceptions: list[dict]) -> dict:
    return {
        "parameter": param,
        "default": default,
        "exceptions": exceptions,
        "because": {"text": "test", "domains": ["client_factors"]},
    }


def test_a_conjunction_becomes_nested_nodes() -> None:
    ctx = context("x")
    when = [
        {"variable": "task_phase", "op": "eq", "value": "place_object"},
        {"variable": "user_side", "op": "eq", "value": "left"},
    ]
    draft = _mapping(
        [_belief("standoff_distance", "medium", [{"when": when, "then": "high"}])], ctx
    )
    root = next(t for t in draft["trees"] if t["parameter"] == "standoff_distance")["root"]
    assert root["variable"] == "task_phase" and root["yes"]["variable"] == "user_side"
    assert root["yes"]["yes"]["level"] == "high" and root["yes"]["no"]["level"] == "medium"
    assert root["no"]["level"] == "medium"
    assert check(draft, ctx.vocabulary()).perfect


def test_decided_and_invalid_tests_are_never_emitted() -> None:
    ctx = context("x")
    exceptions = [
        {"when": [{"variable": "task_phase", "op": "eq", "value": "approach_user"}], "then": "low"},
        {
            "when": [
                {"variable": "task_phase", "op": "in", "value": ["approach_user", "place_object"]}
            ],
            "then": "low",
        },
        {"when": [{"variable": "no_such_variable", "op": "eq", "value": True}], "then": "high"},
        {"when": [{"variable": "distance_to_user_m", "op": "eq", "value": 1.0}], "then": "high"},
        {
            "when": [{"variable": "task_phase", "op": "eq", "value": "approach_user"}],
            "then": "nonsense",
        },
        {"when": [{"variable": "approaching_user", "op": "ne", "value": False}], "then": "low"},
    ]
    draft = _mapping([_belief("movement_speed", "medium", exceptions)], ctx)
    score = check(draft, ctx.vocabulary())
    assert score.perfect, [f.rule for t in score.trees for f in t.findings]
    policy = CompiledPolicy(to_policy_set(draft, ctx.vocabulary()), ctx.vocabulary())
    state = {
        "task_phase": "place_object",
        "carrying_object": True,
        "object_name": "plate",
        "approaching_user": False,
        "user_side": "front",
        "distance_to_user_m": 0.6,
        "arm_extended": True,
        "base_moving": False,
        "in_user_view": True,
    }
    assert policy.levels(state)["movement_speed"] == "low"
    assert policy.levels({**state, "task_phase": "retreat"})["movement_speed"] == "medium"
    assert (
        policy.levels({**state, "task_phase": "retreat", "approaching_user": True})[
            "movement_speed"
        ]
        == "low"
    )


def test_depth_is_bounded_by_dropping_the_lowest_priority() -> None:
    ctx = context("x")
    exceptions = [
        {
            "when": [
                {"variable": "distance_to_user_m", "op": "lt", "value": 0.5 + k / 10},
                {"variable": "approaching_user", "op": "eq", "value": k % 2 == 0},
            ],
            "then": ["low", "high"][k % 2],
        }
        for k in range(12)
    ]
    draft = respond(
        {
            "step": "mapping",
            "beliefs": [_belief("movement_speed", "medium", exceptions)],
            "parameters": [p.model_dump(mode="json") for p in ctx.params],
            "state_variables": [v.model_dump(mode="json") for v in ctx.variables],
            "max_depth": 3,
        }
    )
    assert check(draft, ctx.vocabulary(), max_depth=3).perfect


def test_missing_beliefs_give_default_leaves() -> None:
    ctx = context("x")
    draft = _mapping([], ctx)
    assert [t["root"]["level"] for t in draft["trees"]] == [p.default for p in ctx.params]


def test_judge_and_bad_steps_raise_clearly() -> None:
    with pytest.raises(UnsupportedStep, match="does not judge"):
        respond({"step": "judge"})
    with pytest.raises(InputError, match="unknown step"):
        respond({"step": "dance"})
    with pytest.raises(InputError, match="lack"):
        respond({"step": "belief", "phase": {"id": "x"}})


OTHER = {
    "task": {
        "id": "feeding",
        "phases": [
            {"id": "scoop_food", "description": "The robot scoops food from the bowl."},
            {
                "id": "bring_to_mouth",
                "description": "The robot moves the spoon towards the user's mouth.",
            },
            {
                "id": "wait_for_bite",
                "description": "The robot holds the spoon still while the user eats.",
            },
            {"id": "withdraw", "description": "The robot pulls the spoon back away from the user."},
        ],
    },
    "parameters": [
        {
            "name": "arm_velocity",
            "description": "How fast the arm moves.",
            "levels": ["slow", "normal", "fast", "very_fast"],
            "default": "normal",
            "safe_level": "slow",
        },
        {
            "name": "voice_prompts",
            "description": "How much the robot talks.",
            "levels": ["off", "some", "all"],
            "default": "some",
            "safe_level": "all",
        },
        {
            "name": "gripper_force",
            "description": "How hard the gripper squeezes the spoon.",
            "levels": ["soft", "firm"],
            "default": "firm",
            "safe_level": "soft",
        },
    ],
    "state_variables": [
        {"name": "phase", "type": "enum", "values_from_task": True},
        {"name": "spoon_loaded", "type": "bool", "description": "Food is on the spoon."},
        {
            "name": "gap_to_face_cm",
            "type": "int",
            "min": 0,
            "max": 200,
            "unit": "cm",
            "description": "Distance from the spoon to the user's face.",
        },
    ],
}


def test_another_task_with_other_parameters_and_variables() -> None:
    ctx = context(
        "It came towards my mouth way too fast. It kept talking the whole time. "
        "The gripper squeezed too hard.",
        **OTHER,
    )
    result = run_chain(ctx)
    vocab = ctx.vocabulary()
    assert check(result.draft, vocab).perfect
    beliefs = {b.parameter: b for b in result.beliefs}
    velocity = beliefs["arm_velocity"]
    assert velocity.default == "normal"
    assert [(c.variable, c.value) for e in velocity.exceptions for c in e.when] == [
        ("phase", "bring_to_mouth")
    ]
    assert velocity.exceptions[0].then == "slow"  # two steps down from normal, clamped
    assert beliefs["voice_prompts"].default == "off"
    assert beliefs["gripper_force"].default == "soft"
    for b in result.beliefs:
        levels = next(p.levels for p in ctx.params if p.name == b.parameter)
        assert b.default in levels and all(e.then in levels for e in b.exceptions)


def test_an_unobservable_side_is_said_not_invented() -> None:
    ctx = context("On my left it was scary.", **OTHER)
    velocity = next(b for b in run_chain(ctx).beliefs if b.parameter == "arm_velocity")
    assert "no state variable tells sides" in velocity.because.text
    assert velocity.default == "slow" and not velocity.exceptions  # generalised, towards safety
    ctx = context("On my left it could be faster.", **OTHER)
    velocity = next(b for b in run_chain(ctx).beliefs if b.parameter == "arm_velocity")
    assert velocity.default == "normal"  # never generalised away from safety


def test_near_me_uses_whatever_distance_variable_exists() -> None:
    ctx = context("It was too fast near me.", **OTHER)
    velocity = next(b for b in run_chain(ctx).beliefs if b.parameter == "arm_velocity")
    cond = velocity.exceptions[0].when[0]
    assert cond.variable == "gap_to_face_cm" and cond.op == "lt" and isinstance(cond.value, int)
