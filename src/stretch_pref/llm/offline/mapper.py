"""Step 2, policy mapping: each belief becomes one binary decision tree.

A belief is a decision list: the first exception whose conditions all hold gives the
level, else the DEFAULT. It is compiled into a tree by splitting on one condition at a
time, tracking what every variable can still be on the path (the checker's own
``Domain``), so a conjunction becomes nested Yes/No nodes, a test already decided by an
ancestor is never asked, an exception that can no longer fire is dropped, and a node whose
branches would be the same collapses. Conditions are normalised to the operators the
checker accepts for the variable's type; ones that cannot be are dropped. When a tree
would be deeper than ``max_depth`` the lowest-priority exception is dropped and the tree
rebuilt, so every tree is closed, valid and within depth.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from stretch_pref.contracts import Belief, Parameter, PolicyDraft, StateVariable
from stretch_pref.policy.checker import canonical
from stretch_pref.policy.domains import Domain, condition_fault, is_number

Node = dict[str, Any]


@dataclass(frozen=True)
class _Test:
    variable: str
    op: str
    value: Any


@dataclass
class _Rule:
    tests: list[_Test]
    level: str
    because: str


def map_policy(inputs: dict[str, Any]) -> dict[str, Any]:
    """The ``mapping`` step: one tree per parameter, from the merged belief list."""
    params = [Parameter.model_validate(p) for p in inputs.get("parameters", [])]
    variables = {}
    for raw in inputs.get("state_variables", []):
        v = StateVariable.model_validate(raw)
        variables[v.name] = v
    max_depth = int(inputs.get("max_depth", 8) or 8)
    beliefs: dict[str, Belief] = {}
    for raw in inputs.get("beliefs", []):
        try:
            b = Belief.model_validate(raw)
        except Exception:
            continue
        beliefs.setdefault(b.parameter, b)
    trees = [
        {
            "parameter": p.name,
            "root": tree_for(p, beliefs.get(p.name), variables, max_depth),
            "description": p.description,
        }
        for p in params
    ]
    return PolicyDraft.model_validate({"trees": trees}).model_dump(mode="json")


def tree_for(
    p: Parameter, belief: Belief | None, variables: dict[str, StateVariable], max_depth: int
) -> Node:
    """The tree of one parameter; a missing belief gives a single default leaf."""
    if belief is None:
        return {
            "level": p.default,
            "because": f"No belief about {p.name}: the default {p.default}.",
        }
    default = belief.default if belief.default in p.levels else p.default
    because = _clip(belief.because.text, 600)
    rules = []
    for e in belief.exceptions:
        if e.then not in p.levels:
            continue
        tests = [
            t
            for t in (_normalise(c.variable, c.op, c.value, variables) for c in e.when)
            if t is not None
        ]
        if tests and len(tests) == len(e.when):
            rules.append(_Rule(tests, e.then, _clip(e.text or because, 600)))
    default_leaf = {"level": default, "because": because}
    while True:
        root, truncated = _compile(rules, default_leaf, {}, variables, 0, max(1, max_depth))
        if not truncated or not rules:
            return root
        rules = rules[:-1]


def _normalise(name: str, op: str, value: Any, variables: dict[str, StateVariable]) -> _Test | None:
    """A condition in the operators the checker accepts for its type, or None."""
    var = variables.get(name)
    if var is None:
        return None
    if var.type == "bool":
        if isinstance(value, bool) and op in ("eq", "ne"):
            return _Test(name, "eq", value if op == "eq" else not value)
        return None
    if var.type == "enum":
        values = value if isinstance(value, list) else [value]
        values = [v for v in var.values if v in values]
        if op == "ne":
            values = [v for v in var.values if v not in values]
        elif op not in ("eq", "in"):
            return None
        if not values or len(values) == len(var.values):
            return None
        return _Test(name, "eq", values[0]) if len(values) == 1 else _Test(name, "in", values)
    if not is_number(value) or op not in (
        "lt",
        "le",
        "gt",
        "ge",
        *(("eq", "ne") if var.type == "int" else ()),
    ):
        return None
    if condition_fault(var, op, value, name=name) is not None:
        return None
    return _Test(name, op, value)


def _compile(
    rules: list[_Rule],
    default_leaf: Node,
    domains: dict[str, Domain],
    variables: dict[str, StateVariable],
    depth: int,
    max_depth: int,
) -> tuple[Node, bool]:
    """(tree, truncated) for a decision list under the path's domains."""
    live: list[_Rule] = []
    for r in rules:
        remaining: list[_Test] = []
        dead = False
        for t in r.tests:
            yes, no = _domain(t, domains, variables).split(t.op, t.value)
            if yes.empty:
                dead = True
                break
            if not no.empty:
                remaining.append(t)
        if dead:
            continue
        live.append(_Rule(remaining, r.level, r.because))
        if not remaining:
            break
    if not live:
        return default_leaf, False
    if not live[0].tests:
        return {"level": live[0].level, "because": live[0].because}, False
    outcomes = {r.level for r in live} | ({default_leaf["level"]} if live[-1].tests else set())
    if len(outcomes) == 1:
        level = outcomes.pop()
        first = next((r for r in live if r.level == level), None)
        return ({"level": level, "because": first.because} if first else default_leaf), False
    if depth >= max_depth:
        return default_leaf, True
    t = live[0].tests[0]
    current = _domain(t, domains, variables)
    value = _narrow(t, current)
    op = "eq" if t.op == "in" and len(value) == 1 else t.op
    value = value[0] if op == "eq" and isinstance(value, list) else value
    yes_d, no_d = current.split(op, value)
    yes, trunc_yes = _compile(
        live, default_leaf, {**domains, t.variable: yes_d}, variables, depth + 1, max_depth
    )
    no, trunc_no = _compile(
        live, default_leaf, {**domains, t.variable: no_d}, variables, depth + 1, max_depth
    )
    if canonical(yes) == canonical(no):
        return yes, trunc_yes or trunc_no
    node = {
        "question": _question(_Test(t.variable, op, value), variables[t.variable]),
        "variable": t.variable,
        "op": op,
        "value": value,
        "yes": yes,
        "no": no,
    }
    return node, trunc_yes or trunc_no


def _domain(t: _Test, domains: dict[str, Domain], variables: dict[str, StateVariable]) -> Domain:
    return domains.get(t.variable) or Domain.of(variables[t.variable])


def _narrow(t: _Test, current: Domain) -> Any:
    """An ``in`` list cut to the values still possible on this path (same answer here)."""
    if t.op != "in" or current.kind != "set":
        return t.value
    return [v for v in t.value if v in current.values]


def _question(t: _Test, var: StateVariable) -> str:
    desc = var.description.rstrip(".")
    if var.type == "bool":
        what = f"Is {var.name} {str(t.value).lower()}"
    elif t.op == "in":
        what = f"Is {var.name} one of {', '.join(map(str, t.value))}"
    elif t.op in ("eq", "ne"):
        what = f"Is {var.name} {'' if t.op == 'eq' else 'not '}{t.value}"
    else:
        sign = {"lt": "below", "le": "at most", "gt": "above", "ge": "at least"}[t.op]
        what = f"Is {var.name} {sign} {t.value}{(' ' + var.unit) if var.unit else ''}"
    return _clip(f"{what}? ({desc})" if desc else f"{what}?", 400)


def _clip(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 3].rstrip() + "..."


__all__ = ["map_policy", "tree_for"]
