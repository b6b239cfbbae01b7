"""The typed tree schema the mapping step asks for (the reply is still parsed leniently)."""

from __future__ import annotations

import asyncio
import json
from typing import Any

import pytest
from pydantic import ValidationError

from stretch_pref.llm.fake import FakeProvider, belief_tree
from stretch_pref.llm.providers import register_provider
from stretch_pref.pipeline.personalize import personalize
from stretch_pref.pipeline.settings import Settings
from stretch_pref.pipeline.wire import policy_wire_model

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
    assert formats["belief"]["name"] == "PhaseBeliefs"
