"""Decision trees and policy sets, in two forms.

``PolicyDraft`` is what a mapper (an LLM or the offline backend) produced: well-formed JSON
with a list of trees, each a parameter name and a root of any shape. The structural checker
(``stretch_pref.policy.checker``) scores drafts, so a broken tree is *counted*, not refused.

``PolicySet`` is the strict, deployable form: every decision has a valid operator and both
branches, every leaf a level. Only a draft the checker finds perfect is turned into one
(``stretch_pref.policy.checker.to_policy_set``), and only a PolicySet ever reaches the robot.
"""

from __future__ import annotations

import hashlib
import json
from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, JsonValue, Tag, field_validator

from stretch_pref.contracts.base import Identifier, LongText, Model, RequestId, Scalar, ShortText

Op = Literal["eq", "ne", "lt", "le", "gt", "ge", "in"]
OPS: tuple[str, ...] = ("eq", "ne", "lt", "le", "gt", "ge", "in")
#: Keys that make a JSON object a decision node rather than a leaf.
DECISION_KEYS = frozenset({"question", "variable", "op", "value", "yes", "no"})
#: Deepest tree (decisions on one path) the checker accepts; deeper is a c3 violation.
MAX_TREE_DEPTH = 8
#: Most nodes a tree may hold before the draft is refused outright as not a policy.
MAX_TREE_NODES = 512
#: Deepest nesting a draft may have at all (deeper is refused, not scored).
MAX_DRAFT_NESTING = 64


class Leaf(Model):
    """A terminal node: the level of the tree's parameter, and why."""

    level: Identifier
    because: LongText | None = None


class Decision(Model):
    """A Yes/No question: (variable, op, value) is what the executor evaluates."""

    question: ShortText = ""
    variable: Identifier
    op: Op
    value: Scalar | list[Scalar]
    yes: Node
    no: Node
    because: LongText | None = None


def _node_kind(raw: Any) -> str:
    if isinstance(raw, dict):
        return "decision" if DECISION_KEYS & raw.keys() else "leaf"
    return "decision" if hasattr(raw, "variable") else "leaf"


Node = Annotated[
    Annotated[Decision, Tag("decision")] | Annotated[Leaf, Tag("leaf")],
    Discriminator(_node_kind),
]
Decision.model_rebuild()


class Tree(Model):
    """One binary decision tree: it sets one interaction parameter."""

    parameter: Identifier
    root: Node
    description: ShortText = ""


class PolicySet(Model):
    """Pi: one tree per interaction parameter, checked and deployable."""

    trees: list[Tree] = Field(min_length=1, max_length=20)

    @field_validator("trees")
    @classmethod
    def _one_tree_per_parameter(cls, trees: list[Tree]) -> list[Tree]:
        names = [t.parameter for t in trees]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ValueError(f"more than one tree for: {', '.join(dupes)}")
        return trees

    def tree(self, parameter: str) -> Tree | None:
        return next((t for t in self.trees if t.parameter == parameter), None)

    def policy_id(self) -> str:
        """A content hash: the same trees give the same id on every machine."""
        return policy_id_of(self.model_dump(mode="json"))


class TreeDraft(Model):
    """A tree as produced: a parameter name and a root that may be malformed."""

    model_config = Model.model_config | {"extra": "ignore"}

    parameter: Annotated[str, Field(max_length=128)]
    root: JsonValue = None
    description: Annotated[str, Field(max_length=2_000)] = ""


class PolicyDraft(Model):
    """A candidate policy set before checking: any JSON trees, counted by the checker."""

    model_config = Model.model_config | {"extra": "ignore"}

    trees: list[TreeDraft] = Field(max_length=50)

    @field_validator("trees")
    @classmethod
    def _bounded(cls, trees: list[TreeDraft]) -> list[TreeDraft]:
        for t in trees:
            nodes, nesting = _shape(t.root, MAX_TREE_NODES + 1)
            if nodes > MAX_TREE_NODES:
                raise ValueError(f"tree {t.parameter!r} has more than {MAX_TREE_NODES} nodes")
            if nesting > MAX_DRAFT_NESTING:
                raise ValueError(f"tree {t.parameter!r} is nested deeper than {MAX_DRAFT_NESTING}")
        return trees


class Candidate(Model):
    """One candidate policy set i of a personalization, as published on /pref/candidates."""

    request_id: RequestId
    candidate: int = Field(ge=0, le=1000)
    policy: PolicyDraft
    beliefs_ref: str | None = Field(
        default=None, description="Which belief set it was mapped from."
    )
    backend: ShortText = ""
    model: ShortText = ""
    error: ShortText = Field(
        default="", description="Why no policy could be mapped (policy is then empty)."
    )


def _shape(root: Any, limit: int) -> tuple[int, int]:
    """(tree nodes, deepest JSON nesting) of a draft root, without recursion."""
    stack, nodes, deepest, seen = [(root, 1)], 0, 0, 0
    while stack and nodes <= limit and seen <= 100 * limit:
        value, depth = stack.pop()
        seen += 1
        deepest = max(deepest, depth)
        if isinstance(value, dict):
            if "yes" in value or "no" in value or "level" in value:
                nodes += 1
            stack.extend((v, depth + 1) for v in value.values())
        elif isinstance(value, list):
            stack.extend((v, depth + 1) for v in value)
    return nodes, deepest


def policy_id_of(policy_json: dict[str, Any]) -> str:
    canon = json.dumps(policy_json, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(canon.encode("utf-8")).hexdigest()[:16]


__all__ = [
    "DECISION_KEYS",
    "MAX_DRAFT_NESTING",
    "MAX_TREE_DEPTH",
    "MAX_TREE_NODES",
    "OPS",
    "Candidate",
    "Decision",
    "Leaf",
    "Node",
    "Op",
    "PolicyDraft",
    "PolicySet",
    "Tree",
    "TreeDraft",
    "policy_id_of",
]
