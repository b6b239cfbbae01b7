"""Contexts and fake behaviours shared by the pipeline tests."""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterable
from typing import Any

from stretch_pref.contracts import Context
from stretch_pref.llm.fake import FakeCall, valid_reply


def context(**extra: Any) -> Context:
    data: dict[str, Any] = {
        "user_id": "P07",
        "background": {
            "diagnosis": "C4 spinal cord injury",
            "age": 41,
            "mobility_aid": "power chair",
        },
        "feedback": [
            {
                "text": "It came at me way too fast when it brought the plate.",
                "phase": "approach_user",
            },
            {"text": "The talking was fine."},
        ],
    }
    data.update(extra)
    return Context.model_validate(data)


def mapping_with(
    mutate: Callable[[dict[str, Any]], None], candidates: Iterable[int]
) -> Callable[[FakeCall], Any]:
    """A behaviour whose mapping reply for ``candidates`` is the valid one, mutated."""
    chosen = set(candidates)

    def behaviour(call: FakeCall) -> Any:
        if call.step != "mapping" or call.candidate not in chosen:
            return None
        reply = copy.deepcopy(valid_reply(call.inputs))
        mutate(reply)
        return reply

    return behaviour


def bad_level(reply: dict[str, Any]) -> None:
    reply["trees"][0]["root"]["yes"]["level"] = "ludicrous"


def unknown_variable(reply: dict[str, Any]) -> None:
    reply["trees"][0]["root"]["variable"] = "user_mood"


def two_faults(reply: dict[str, Any]) -> None:
    bad_level(reply)
    unknown_variable(reply)
