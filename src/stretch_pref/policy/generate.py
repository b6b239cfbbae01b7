"""Random structurally valid trees over a vocabulary (for property tests and the benchmark).

Every test is drawn so that both its branches can run given the tests above it, and no
decision has identical branches: the checker must find every generated tree perfect.
"""

from __future__ import annotations

import random
from typing import Any

from stretch_pref.contracts.context import Parameter, StateVariable, Vocabulary
from stretch_pref.policy.checker import canonical
from stretch_pref.policy.domains import Domain

Node = dict[str, Any]


def random_test(var: StateVariable, domain: Domain, rng: random.Random) -> tuple[str, Any] | None:
    """An (op, value) on ``var`` that is undecided within ``domain``, or None."""
    for _ in range(12):
        op, value = _draw(var, domain, rng)
        if op is None:
            return None
        yes, no = domain.split(op, value)
        if not yes.empty and not no.empty:
            return op, value
    return None


def _draw(var: StateVariable, domain: Domain, rng: random.Random) -> tuple[str | None, Any]:
    if var.type in ("bool", "enum"):
        values = sorted(domain.values, key=str)
        if len(values) < 2:
            return None, None
        if var.type == "bool":
            return rng.choice(["eq", "ne"]), rng.choice(values)
        roll = rng.random()
        if roll < 0.5:
            return "eq", rng.choice(values)
        if roll < 0.7:
            return "ne", rng.choice(values)
        subset = rng.sample(values, rng.randint(1, len(values) - 1))
        return "in", sorted(subset)
    iv = domain.interval
    lo = iv.lo if iv.lo != float("-inf") else -10.0
    hi = iv.hi if iv.hi != float("inf") else 10.0
    if hi - lo < 1e-6:
        return None, None
    if var.type == "int":
        if hi - lo < 2:
            return None, None
        return rng.choice(["lt", "le", "gt", "ge"]), rng.randint(int(lo) + 1, int(hi) - 1)
    value = round(lo + (hi - lo) * rng.uniform(0.15, 0.85), 2)
    return rng.choice(["lt", "le", "gt", "ge"]), value


def question_for(var: str, op: str, value: Any) -> str:
    words = {
        "eq": "is",
        "ne": "is not",
        "lt": "below",
        "le": "at most",
        "gt": "above",
        "ge": "at least",
        "in": "one of",
    }
    return f"Is {var.replace('_', ' ')} {words[op]} {value}?"


def random_decision(
    parameter: Parameter,
    vocab: Vocabulary,
    domains: dict[str, Domain],
    rng: random.Random,
) -> Node | None:
    """A decision node with two different leaves, undecided on the path ``domains``."""
    variables = list(vocab.state_variables)
    rng.shuffle(variables)
    for var in variables:
        test = random_test(var, domains.get(var.name) or Domain.of(var), rng)
        if test is None:
            continue
        op, value = test
        yes_level, no_level = rng.sample(parameter.levels, 2)
        return {
            "question": question_for(var.name, op, value),
            "variable": var.name,
            "op": op,
            "value": value,
            "yes": {"level": yes_level},
            "no": {"level": no_level},
        }
    return None


def random_tree(
    parameter: Parameter,
    vocab: Vocabulary,
    rng: random.Random,
    *,
    max_depth: int = 4,
    split_probability: float = 0.6,
) -> Node:
    """A random valid root for ``parameter``: at most ``max_depth`` decisions on a path."""
    variables = vocab.variable_map()

    def grow(domains: dict[str, Domain], depth: int) -> Node:
        if depth >= max_depth or rng.random() > split_probability:
            return {"level": rng.choice(parameter.levels)}
        node = random_decision(parameter, vocab, domains, rng)
        if node is None:
            return {"level": rng.choice(parameter.levels)}
        var = variables[node["variable"]]
        yes_d, no_d = (domains.get(var.name) or Domain.of(var)).split(node["op"], node["value"])
        node["yes"] = grow({**domains, var.name: yes_d}, depth + 1)
        node["no"] = grow({**domains, var.name: no_d}, depth + 1)
        if canonical(node["yes"]) == canonical(node["no"]):
            if "level" in node["no"]:
                node["no"] = {
                    "level": next(lv for lv in parameter.levels if lv != node["no"]["level"])
                }
            else:  # two equal subtrees: a leaf differs from any decision
                node["no"] = {"level": rng.choice(parameter.levels)}
        return node

    return grow({}, 0)


def random_policy(vocab: Vocabulary, rng: random.Random, **kwargs: Any) -> dict[str, Any]:
    """A random valid policy set: one tree per parameter of the vocabulary."""
    return {
        "trees": [
            {"parameter": p.name, "root": random_tree(p, vocab, rng, **kwargs)}
            for p in vocab.parameters
        ]
    }


__all__ = ["question_for", "random_decision", "random_policy", "random_test", "random_tree"]
