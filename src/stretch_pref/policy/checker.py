"""The deterministic structural checker: counts c1, c2, c3 violations in every tree.

It is the gate no LLM can overrule: only a draft it finds perfect becomes a PolicySet.
Each fault is counted once, under exactly one criterion, by these rules.

c1 Atomic Conditions (at most one per decision node):
  missing_variable  the node names no variable
  unknown_variable  the variable is not in the state vocabulary (this includes compound
                    names such as "approaching_user and carrying_object")
  missing_op        no operator
  op_type           an operator not valid for the variable's type: bool eq/ne; enum eq/ne/in;
                    float lt/le/gt/ge (never eq/ne on a continuous measurement);
                    int all of eq/ne/lt/le/gt/ge/in. An unknown operator counts here too.
  compound_value    several values compared with an operator other than ``in``
  missing_value     no value
  value_domain      a value outside the variable's domain: wrong type, not one of the enum's
                    values, outside [min, max], an empty ``in`` list
c2 Distinct Branches:
  missing_branch    a decision without its yes or its no branch (absent or null): one each
  identical_branches  yes and no are the same subtree (compared on variables, operators,
                    values and levels; question and because texts are ignored)
  decided_by_ancestor  the test's answer is already fixed by the tests above it (or by the
                    variable's domain), so one branch can never run. Tests with a c1 fault
                    neither count here nor constrain the nodes below them.
  Inside a branch that can never run nothing more is counted for c2 (it is already one
  violation); c1 and c3 faults there still count.
c3 Valid Closed Logic:
  invalid_level     a leaf whose level is not one of the parameter's levels
  not_a_node        a branch (or root) that is neither a decision nor a leaf: a string, a
                    number, a list, an object with neither a level nor a test; the path ends
                    nowhere. Nothing below it is checked.
  ambiguous_node    an object that is both a leaf (has a level) and a decision (has a test)
  too_deep          a path with more than ``max_depth`` decisions (one per tree)
  missing_tree      no tree for a parameter of the vocabulary (one; c1, c2 score 5 vacuously)
  duplicate_tree    more than one tree for a parameter (one each extra; the first is checked)
Trees for parameters the vocabulary does not have are ignored and listed in the notes:
they can never reach the robot. Scores follow the paper: 0 violations -> 5 ... >= 4 -> 1.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from pydantic import ValidationError

from stretch_pref.contracts.base import one_line_error
from stretch_pref.contracts.context import Parameter, StateVariable, Vocabulary
from stretch_pref.contracts.judgement import (
    MAX_CRITERION_SCORE,
    CriterionScore,
    PolicyScore,
    TreeJudgement,
    Violation,
)
from stretch_pref.contracts.policy import DECISION_KEYS, MAX_TREE_DEPTH, PolicyDraft, PolicySet
from stretch_pref.errors import InputError
from stretch_pref.policy.domains import Domain, condition_fault

CHECKER_NAME = "checker"


class NotDeployable(ValueError):
    """A draft with structural faults was asked to become a deployable PolicySet."""


@dataclass
class _Walk:
    parameter: Parameter
    variables: dict[str, StateVariable]
    max_depth: int
    findings: list[Violation]
    too_deep: bool = False

    def fault(self, criterion: str, rule: str, path: str, message: str) -> None:
        self.findings.append(Violation(criterion=criterion, rule=rule, path=path, message=message))  # type: ignore[arg-type]


def as_draft(policy: PolicyDraft | PolicySet | dict[str, Any]) -> PolicyDraft:
    """Any policy form as a draft; a non-policy raises InputError."""
    if isinstance(policy, PolicyDraft):
        return policy
    if isinstance(policy, PolicySet):
        return PolicyDraft.model_validate(policy.model_dump(mode="json", exclude_none=True))
    try:
        return PolicyDraft.model_validate(policy)
    except ValidationError as exc:
        raise InputError(one_line_error(exc, "policy set")) from exc


def check(
    policy: PolicyDraft | PolicySet | dict[str, Any],
    vocab: Vocabulary,
    *,
    max_depth: int = MAX_TREE_DEPTH,
) -> PolicyScore:
    """Score every parameter's tree on c1, c2, c3 (one TreeJudgement per vocabulary parameter)."""
    draft = as_draft(policy)
    variables = vocab.variable_map()
    known = {p.name for p in vocab.parameters}
    notes = [
        f"ignored a tree for {t.parameter!r}: not a parameter of this task"
        for t in draft.trees
        if t.parameter not in known
    ]
    judgements = []
    for param in vocab.parameters:
        trees = [t for t in draft.trees if t.parameter == param.name]
        walk = _Walk(param, variables, max_depth, [])
        if not trees:
            walk.fault("c3", "missing_tree", "-", f"no tree for parameter {param.name}")
        else:
            for extra in range(1, len(trees)):
                walk.fault("c3", "duplicate_tree", "-", f"tree #{extra + 1} for {param.name}")
            _walk(walk, trees[0].root, "root", {}, depth=0, dead=False)
            if walk.too_deep:
                walk.fault("c3", "too_deep", "root", f"a path has more than {max_depth} decisions")
        judgements.append(_judgement(param.name, walk.findings))
    total = sum(j.total for j in judgements)
    return PolicyScore(
        judge=CHECKER_NAME,
        trees=judgements,
        total=total,
        max=3 * MAX_CRITERION_SCORE * len(judgements),
        notes=notes[:50],
    )


def _judgement(parameter: str, findings: list[Violation]) -> TreeJudgement:
    counts = {c: sum(1 for f in findings if f.criterion == c) for c in ("c1", "c2", "c3")}
    return TreeJudgement(
        parameter=parameter,
        c1=CriterionScore.of(counts["c1"]),
        c2=CriterionScore.of(counts["c2"]),
        c3=CriterionScore.of(counts["c3"]),
        findings=findings[:500],
    )


def node_kind(node: Any) -> str:
    """'decision', 'leaf', 'ambiguous' or 'junk' for any JSON value in a tree."""
    if not isinstance(node, dict):
        return "junk"
    has_test = bool(DECISION_KEYS & node.keys())
    has_level = "level" in node
    if has_test and has_level:
        return "ambiguous"
    if has_test:
        return "decision"
    return "leaf" if has_level else "junk"


def _walk(
    w: _Walk, node: Any, path: str, domains: dict[str, Domain], *, depth: int, dead: bool
) -> None:
    kind = node_kind(node)
    if kind == "junk":
        w.fault("c3", "not_a_node", path, f"the path ends in {_describe(node)}, not a leaf")
        return
    if kind == "ambiguous":
        w.fault("c3", "ambiguous_node", path, "a node is both a leaf (level) and a decision (test)")
        return
    if kind == "leaf":
        level = node["level"]
        if not isinstance(level, str) or level not in w.parameter.levels:
            w.fault(
                "c3",
                "invalid_level",
                path,
                f"level {level!r} is not one of {w.parameter.name}'s levels {w.parameter.levels}",
            )
        return
    if depth + 1 > w.max_depth:
        w.too_deep = True
    name, op, value = node.get("variable"), node.get("op"), node.get("value")
    var = w.variables.get(name) if isinstance(name, str) else None
    fault = condition_fault(var, op, value, name=name)
    yes_domains = no_domains = domains
    yes_dead = no_dead = dead
    if fault is not None:
        w.fault("c1", fault[0], path, fault[1])
    else:
        assert var is not None
        current = domains.get(var.name) or Domain.of(var)
        yes_d, no_d = current.split(op, value)
        if not dead and (yes_d.empty or no_d.empty):
            never = "yes" if yes_d.empty else "no"
            w.fault(
                "c2",
                "decided_by_ancestor",
                path,
                f"{var.name} {op} {value!r} is decided above: the {never} branch never runs",
            )
        yes_domains, no_domains = {**domains, var.name: yes_d}, {**domains, var.name: no_d}
        yes_dead, no_dead = dead or yes_d.empty, dead or no_d.empty
    branches = {"yes": (yes_domains, yes_dead), "no": (no_domains, no_dead)}
    present = {}
    for key, (sub_domains, sub_dead) in branches.items():
        child = node.get(key)
        if child is None:
            if not dead:
                w.fault("c2", "missing_branch", path, f"the {key} branch is missing")
            continue
        present[key] = child
        _walk(w, child, f"{path}.{key}", sub_domains, depth=depth + 1, dead=sub_dead)
    both_nodes = len(present) == 2 and all(
        node_kind(c) in ("leaf", "decision") for c in present.values()
    )
    if not dead and both_nodes and canonical(present["yes"]) == canonical(present["no"]):
        w.fault("c2", "identical_branches", path, "the yes and no branches are the same")


def canonical(node: Any) -> str:
    """A tree's logic as text: variables, operators, values and levels, no prose."""
    return json.dumps(_strip_text(node), sort_keys=True, separators=(",", ":"), default=str)


def _strip_text(node: Any) -> Any:
    if isinstance(node, dict):
        return {
            k: _strip_text(v)
            for k, v in node.items()
            if k not in ("question", "because", "description")
        }
    if isinstance(node, list):
        return [_strip_text(v) for v in node]
    return node


def _describe(node: Any) -> str:
    if node is None:
        return "nothing"
    if isinstance(node, dict):
        return "an object with neither a level nor a test"
    text = json.dumps(node, default=str)
    return f"{type(node).__name__} {text[:40]}"


def to_policy_set(policy: PolicyDraft | dict[str, Any], vocab: Vocabulary) -> PolicySet:
    """The deployable form of a draft the checker finds perfect; NotDeployable otherwise.

    Only the fields the checker examined are kept (texts bounded), so nothing unchecked
    rides along to the robot.
    """
    draft = as_draft(policy)
    score = check(draft, vocab)
    if not score.perfect:
        faults = [f"{t.parameter}: {f.rule} at {f.path}" for t in score.trees for f in t.findings]
        raise NotDeployable(
            f"policy has {len(faults)} structural fault(s): " + "; ".join(faults[:5])
        )
    known = {p.name for p in vocab.parameters}
    trees = [
        {"parameter": t.parameter, "root": _clean(t.root), "description": t.description[:2_000]}
        for t in draft.trees
        if t.parameter in known
    ]
    return PolicySet.model_validate({"trees": trees})


def _clean(node: dict[str, Any]) -> dict[str, Any]:
    def text(key: str, limit: int) -> str | None:
        value = node.get(key)
        return value[:limit] if isinstance(value, str) else None

    if node_kind(node) == "leaf":
        out: dict[str, Any] = {"level": node["level"]}
        if (because := text("because", 20_000)) is not None:
            out["because"] = because
        return out
    out = {
        "question": text("question", 2_000) or "",
        "variable": node["variable"],
        "op": node["op"],
        "value": node["value"],
        "yes": _clean(node["yes"]),
        "no": _clean(node["no"]),
    }
    if (because := text("because", 20_000)) is not None:
        out["because"] = because
    return out


__all__ = [
    "CHECKER_NAME",
    "NotDeployable",
    "as_draft",
    "canonical",
    "check",
    "node_kind",
    "to_policy_set",
]
