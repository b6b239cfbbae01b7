"""The schema the mapping step sends as ``response_format``: typed trees of bounded depth.

The reply is still parsed as a ``PolicyDraft`` (any tree shape, so the checker counts a
broken tree instead of refusing it), but what the model is *asked* for is the exact node
format: decisions with one of the vocabulary's variables and operators, leaves with one of
the parameters' levels, at most ``depth`` decisions on a path. ``PolicyDraft``'s free-form
root (any JSON) has no type, which strict structured-output modes refuse and which lets a
grammar-constrained local model emit anything; this one is fully typed and not recursive
(one definition per depth), so every provider and llama.cpp's grammar can take it.
"""

from __future__ import annotations

from functools import cache
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, create_model

from stretch_pref.contracts import Vocabulary
from stretch_pref.contracts.policy import OPS

Scalar = bool | int | float | str
_STRICT = ConfigDict(extra="forbid")


def policy_wire_model(vocab: Vocabulary, depth: int) -> type[BaseModel]:
    """The response model for mapping under ``vocab`` (cached per vocabulary and depth)."""
    levels = sorted({level for p in vocab.parameters for level in p.levels})
    return _build(
        tuple(p.name for p in vocab.parameters),
        tuple(levels),
        tuple(v.name for v in vocab.state_variables),
        depth,
    )


@cache
def _build(
    parameters: tuple[str, ...], levels: tuple[str, ...], variables: tuple[str, ...], depth: int
) -> type[BaseModel]:
    level_type: Any = Literal[levels]  # type: ignore[valid-type]
    leaf = create_model(
        "Leaf",
        __config__=_STRICT,
        level=(level_type, ...),
        because=(str, Field(default="", max_length=500)),
    )
    node: Any = leaf
    for d in range(1, depth + 1):
        decision = create_model(
            f"Decision{d}",
            __config__=_STRICT,
            question=(str, Field(max_length=300)),
            variable=(Literal[variables], ...),  # type: ignore[valid-type]
            op=(Literal[OPS], ...),  # type: ignore[valid-type]
            value=(Scalar | list[Scalar], ...),
            yes=(node, ...),
            no=(node, ...),
        )
        node = decision | leaf
    tree = create_model(
        "TreeWire",
        __config__=_STRICT,
        parameter=(Literal[parameters], ...),  # type: ignore[valid-type]
        root=(node, ...),
    )
    return create_model(
        "PolicyWire",
        __config__=_STRICT,
        trees=(list[tree], Field(min_length=1, max_length=len(parameters))),  # type: ignore[valid-type]
    )
