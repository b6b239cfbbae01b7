"""The typed tree schema the mapping step asks for (the reply is still parsed leniently)."""

from __future__ import annotations

import asyncio
import json
from typing import Any

import pytest
from pydantic import ValidationError

from stretch_pref.llm.fake import FakeProvider, belief_tree, valid_reply
from stretch_pref.llm.providers import register_provider
from stretch_pref.pipeline.personalize import personalize
from stretch_pref.pipeline.settings import Settings
from stretch_pref.pipeline.wire import (
    beliefs_wire_model,
    judge_wire_model,
    policy_wire_model,
    profile_wire_model,
)

from .helpers import context

BELIEF = {
    "parameter": "movement_speed",
    "default": "medium",
    "exceptions": [
        {
            "when": [
                {"variable": "approaching_user", "op": "eq", "value": True},
                {"variable": "distance_to_user_m", "op": "lt", "value": 1.0},
            ],
            "then": "low",
        },
        {
            "when": [{"variable": "object_name", "op": "in", "value": ["cup", "bowl"]}],
            "then": "low",
        },
    ],
    "because": {"text": "t", "domains": ["client_factors"]},
}


def test_a_valid_policy_fits_the_wire_schema() -> None:
    wire = policy_wire_model(context().vocabulary(), 8)
    wire.model_validate({"trees": [{"parameter": "movement_speed", "root": belief_tree(BELIEF)}]})


@pytest.mark.parametrize(
    ("path", "value"),
    [(("variable",), "user_mood"), (("yes", "level"), "ludicrous"), (("op",), "approx")],
)
def test_the_wire_schema_refuses_unknown_names(path: tuple[str, ...], value: str) -> None:
    root: dict[str, Any] = belief_tree(BELIEF)
    node = root
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(ValidationError):
        policy_wire_model(context().vocabulary(), 8).model_validate(
            {"trees": [{"parameter": "movement_speed", "root": root}]}
        )


def test_the_wire_schema_bounds_the_depth() -> None:
    leaf = {"level": "low"}
    deep: dict[str, Any] = leaf
    for _ in range(3):
        deep = {
            "question": "q",
            "variable": "base_moving",
            "op": "eq",
            "value": True,
            "yes": deep,
            "no": leaf,
        }
    vocab = context().vocabulary()
    policy_wire_model(vocab, 3).model_validate(
        {"trees": [{"parameter": "movement_speed", "root": deep}]}
    )
    with pytest.raises(ValidationError):
        policy_wire_model(vocab, 2).model_validate(
            {"trees": [{"parameter": "movement_speed", "root": deep}]}
        )


def test_mapping_asks_the_model_for_the_typed_trees(fake: FakeProvider) -> None:
    formats: dict[str, Any] = {}

    class Spy(FakeProvider):
        async def acompletion(self, model, messages, *args, **kwargs):  # type: ignore[no-untyped-def,override]
            step = json.loads(
                messages[-1]["content"].split("<input_json>")[1].split("</input_json>")[0]
            )["step"]
            formats[step] = kwargs["optional_params"]["response_format"]["json_schema"]
            return await super().acompletion(model, messages, *args, **kwargs)

    register_provider("fake", Spy())
    result = asyncio.run(personalize(context(), Settings(model="fake/m", n_candidates=1))).result
    assert result.status == "deployed"
    assert formats["mapping"]["name"] == "PolicyWire"
    text = json.dumps(formats["mapping"]["schema"])
    assert '"user_side"' in text and '"ludicrous"' not in text and "Decision8" in text
    assert formats["belief"]["name"] == "PhaseBeliefsWire"
    assert formats["profile"]["name"] == "OccupationalProfileWire"
    belief = json.dumps(formats["belief"]["schema"])
    assert '"distance_to_user_m"' in belief and '"return_home"' in belief  # the last phase


def test_the_fake_replies_fit_every_wire_model(fake: FakeProvider) -> None:
    """Every valid reply the pipeline accepts must also be expressible in its wire model."""
    vocab = context().vocabulary()
    asyncio.run(
        personalize(context(), Settings(model="fake/m", n_candidates=1, judge_model="fake/j"))
    )
    for call in fake.stats.calls:
        reply = valid_reply(call.inputs)
        if call.step == "profile":
            profile_wire_model(call.phase or "").model_validate(reply)
        elif call.step == "belief":
            for b in reply["beliefs"]:
                b["phase"] = call.phase
            beliefs_wire_model(vocab, call.phase or "").model_validate(reply)
        elif call.step == "judge":
            judge_wire_model(vocab).model_validate(reply)


def test_wire_models_refuse_names_outside_the_vocabulary() -> None:
    vocab = context().vocabulary()
    because = {"text": "t", "domains": ["client_factors"]}
    bad = {
        "beliefs": [
            {
                "parameter": "volume",
                "default": "low",
                "exceptions": [],
                "because": because,
                "phase": "retreat",
            }
        ]
    }
    with pytest.raises(ValidationError):
        beliefs_wire_model(vocab, "retreat").model_validate(bad)
    with pytest.raises(ValidationError):
        profile_wire_model("retreat").model_validate({"phase": "grasp_object", "entries": []})
