"""The decision-tree engine: a policy set evaluated against a task state.

This is the policy executor's core. Trees are compiled once into plain tuples so one
decision costs microseconds; every answer carries the path of questions taken.

A state that lacks a variable a tree tests (or holds a value outside its domain) makes
that tree fall to its parameter's safe level, and the decision says so in ``fallback``.
The same happens for a parameter that has no tree.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

from stretch_pref.contracts.context import Parameter, StateVariable, Vocabulary
from stretch_pref.contracts.policy import Decision, PolicySet
from stretch_pref.contracts.runtime import ParameterDecision, PathStep
from stretch_pref.policy.checker import NotDeployable, check
from stretch_pref.policy.domains import holds

_MISSING = object()


class Step(NamedTuple):
    question: str
    variable: str
    op: str
    value: Any
    observed: Any
    answer: bool


class Outcome(NamedTuple):
    """One parameter's answer: its level, the questions on the way, any fallback reason."""

    level: str
    path: tuple[Step, ...]
    fallback: str | None


# A compiled node: ("leaf", level) or ("test", question, variable, op, value, yes, no).
_Compiled = tuple[Any, ...]


def _compile(node: Any) -> _Compiled:
    if isinstance(node, Decision):
        value = list(node.value) if isinstance(node.value, list) else node.value
        return (
            "test",
            node.question,
            node.variable,
            node.op,
            value,
            _compile(node.yes),
            _compile(node.no),
        )
    return ("leaf", node.level)


class CompiledPolicy:
    """A policy set ready to evaluate, against the vocabulary it was checked with.

    ``require_perfect`` (the default) refuses a policy set the structural checker faults:
    that is the executor's contract. ``decide`` on the command line may relax it.
    """

    def __init__(
        self, policy: PolicySet, vocabulary: Vocabulary, *, require_perfect: bool = True
    ) -> None:
        self.policy = policy
        self.vocabulary = vocabulary
        self.score = check(policy, vocabulary)
        if require_perfect and not self.score.perfect:
            faults = [f"{t.parameter}: {f.rule}" for t in self.score.trees for f in t.findings]
            raise NotDeployable(
                "refusing a policy with structural faults: " + "; ".join(faults[:5])
            )
        self.policy_id = policy.policy_id()
        self._params: list[Parameter] = list(vocabulary.parameters)
        self._vars: dict[str, StateVariable] = vocabulary.variable_map()
        self._trees: dict[str, _Compiled] = {}
        for tree in policy.trees:
            if tree.parameter in {p.name for p in self._params}:
                self._trees[tree.parameter] = _compile(tree.root)

    def evaluate(self, state: Mapping[str, Any]) -> dict[str, Outcome]:
        """The fast path: plain tuples, no validation objects."""
        return {p.name: self._evaluate_one(p, state) for p in self._params}

    def _evaluate_one(self, param: Parameter, state: Mapping[str, Any]) -> Outcome:
        node = self._trees.get(param.name)
        if node is None:
            return Outcome(param.safe_level, (), f"no tree for {param.name}: safe level")
        path: list[Step] = []
        while node[0] == "test":
            _, question, name, op, value, yes, no = node
            observed = state.get(name, _MISSING)
            var = self._vars.get(name)
            if observed is _MISSING:
                return Outcome(param.safe_level, tuple(path), f"state lacks {name}: safe level")
            if var is None or not var.accepts(observed):
                return Outcome(
                    param.safe_level,
                    tuple(path),
                    f"state has invalid {name}={observed!r}: safe level",
                )
            try:
                answer = holds(op, observed, value)
            except (TypeError, ValueError):
                return Outcome(
                    param.safe_level, tuple(path), f"cannot test {name} {op} {value!r}: safe level"
                )
            path.append(Step(question, name, op, value, observed, answer))
            node = yes if answer else no
        level = node[1]
        if level not in param.levels:
            return Outcome(
                param.safe_level, tuple(path), f"tree gave unknown level {level!r}: safe level"
            )
        return Outcome(level, tuple(path), None)

    def levels(self, state: Mapping[str, Any]) -> dict[str, str]:
        return {name: out.level for name, out in self.evaluate(state).items()}

    def decide(self, state: Mapping[str, Any]) -> dict[str, ParameterDecision]:
        """The full answer as contract models (for topics and files)."""
        return {name: to_decision(name, out) for name, out in self.evaluate(state).items()}


def to_decision(parameter: str, outcome: Outcome) -> ParameterDecision:
    return ParameterDecision(
        parameter=parameter,
        level=outcome.level,
        path=[PathStep(**s._asdict()) for s in outcome.path],
        fallback=outcome.fallback,
    )


def safe_levels(vocabulary: Vocabulary) -> dict[str, str]:
    """Every parameter at its safe level: what the robot does without a valid policy."""
    return {p.name: p.safe_level for p in vocabulary.parameters}


__all__ = ["CompiledPolicy", "Outcome", "Step", "safe_levels", "to_decision"]
