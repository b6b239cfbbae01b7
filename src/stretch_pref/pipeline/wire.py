"""What each step asks the model for (``response_format``): its output model, typed.

The contracts' output models are generic (any identifier for a parameter, a level, a
variable); these wire models put the run's own names in as enums, so strict
structured-output modes and grammar-constrained local models can only produce names that
exist. Replies are still parsed and validated with the contracts' models.

For mapping, the reply is parsed as a ``PolicyDraft`` (any tree shape, so the checker counts a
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

from stretch_pref.contracts import Because, ProfileEntry, Vocabulary
from stretch_pref.contracts.judgement import LLMCriterionVerdict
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


def profile_wire_model(phase: str) -> type[BaseModel]:
    """OccupationalProfile with ``phase`` fixed to the phase asked for."""
    return _profile(phase)


@cache
def _profile(phase: str) -> type[BaseModel]:
    return create_model(
        "OccupationalProfileWire",
        __config__=_STRICT,
        phase=(Literal[(phase,)], ...),  # type: ignore[valid-type]
        entries=(list[ProfileEntry], Field(max_length=50)),
        summary=(str, Field(default="", max_length=2_000)),
    )


def beliefs_wire_model(vocab: Vocabulary, phase: str) -> type[BaseModel]:
    """PhaseBeliefs whose names are the vocabulary's: parameters, levels, variables, ops."""
    levels = sorted({level for p in vocab.parameters for level in p.levels})
    return _beliefs(
        tuple(p.name for p in vocab.parameters),
        tuple(levels),
        tuple(v.name for v in vocab.state_variables),
        phase,
    )


@cache
def _beliefs(
    parameters: tuple[str, ...], levels: tuple[str, ...], variables: tuple[str, ...], phase: str
) -> type[BaseModel]:
    level_type: Any = Literal[levels]  # type: ignore[valid-type]
    condition = create_model(
        "ConditionWire",
        __config__=_STRICT,
        variable=(Literal[variables], ...),  # type: ignore[valid-type]
        op=(Literal[OPS], ...),  # type: ignore[valid-type]
        value=(Scalar | list[Scalar], ...),
        text=(str, Field(default="", max_length=300)),
    )
    if_then = create_model(
        "IfThenWire",
        __config__=_STRICT,
        when=(list[condition], Field(min_length=1, max_length=4)),  # type: ignore[valid-type]
        then=(level_type, ...),
        text=(str, Field(default="", max_length=300)),
    )
    belief = create_model(
        "BeliefWire",
        __config__=_STRICT,
        parameter=(Literal[parameters], ...),  # type: ignore[valid-type]
        default=(level_type, ...),
        exceptions=(list[if_then], Field(max_length=12)),  # type: ignore[valid-type]
        because=(Because, ...),
        phase=(Literal[(phase,)], ...),  # type: ignore[valid-type]
    )
    return create_model(
        "PhaseBeliefsWire",
        __config__=_STRICT,
        beliefs=(list[belief], Field(max_length=len(parameters))),  # type: ignore[valid-type]
    )


def judge_wire_model(vocab: Vocabulary) -> type[BaseModel]:
    """LLMJudgeReply with the parameter names of the vocabulary."""
    return _judge(tuple(p.name for p in vocab.parameters))


@cache
def _judge(parameters: tuple[str, ...]) -> type[BaseModel]:
    verdict = create_model(
        "TreeVerdictWire",
        __config__=_STRICT,
        parameter=(Literal[parameters], ...),  # type: ignore[valid-type]
        c1=(LLMCriterionVerdict, ...),
        c2=(LLMCriterionVerdict, ...),
        c3=(LLMCriterionVerdict, ...),
    )
    return create_model(
        "LLMJudgeReplyWire",
        __config__=_STRICT,
        trees=(list[verdict], Field(min_length=1, max_length=len(parameters))),  # type: ignore[valid-type]
    )
