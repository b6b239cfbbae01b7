"""Inject exactly k violations of chosen criteria into a valid tree (the judge study).

The paper checked its LLM judge on 360 policies with injected faults across c1, c2, c3.
This generator does the same for any valid tree: ``inject(root, ..., {"c1": 2, "c3": 1})``
returns a new root with exactly those counts by the rules of ``stretch_pref.policy.checker``.

It first grows the tree with valid refinements until there are enough disjoint sites,
then edits each site once:
  c1: a decision's condition gets a unique unknown variable, an unknown operator, a value
      outside the domain, or several values for one ``eq``;
  c2: a leaf-parent loses a branch, or its two leaves are made identical, or a leaf is
      replaced by a decision repeating an ancestor's test (one branch can never run);
  c3: a leaf gets a level that does not exist, or is replaced by something that is not a
      node (a bare string, number or list).
Edits carry unique tokens so two edits cannot make sibling subtrees equal by accident;
the rare draw where copied leaves still would is re-drawn (checked by canonical equality
of siblings, the generator's own bookkeeping, not by calling the checker).
"""

from __future__ import annotations

import copy
import random
from dataclasses import dataclass, field
from typing import Any

from stretch_pref.contracts.context import Parameter, Vocabulary
from stretch_pref.contracts.judgement import Criterion
from stretch_pref.contracts.policy import MAX_TREE_DEPTH
from stretch_pref.policy.checker import canonical, node_kind
from stretch_pref.policy.domains import VALID_OPS, Domain
from stretch_pref.policy.generate import random_decision

Node = dict[str, Any]
C2_KINDS = ("missing_branch", "identical_branches", "decided_by_ancestor")
C3_KINDS = ("invalid_level", "not_a_node")


@dataclass
class _Site:
    node: Any
    parent: Node | None
    key: str | None  # "yes" / "no" in parent, None for the root
    ancestors: list[Node]  # decisions from the root down to the parent
    domains: dict[str, Domain] = field(default_factory=dict)

    @property
    def depth(self) -> int:
        return len(self.ancestors)


def _sites(root: Node, vocab: Vocabulary) -> list[_Site]:
    variables = vocab.variable_map()
    out: list[_Site] = []

    def visit(
        node: Any,
        parent: Node | None,
        key: str | None,
        ancestors: list[Node],
        domains: dict[str, Domain],
    ) -> None:
        out.append(_Site(node, parent, key, ancestors, domains))
        if node_kind(node) != "decision":
            return
        var = variables[node["variable"]]
        yes_d, no_d = (domains.get(var.name) or Domain.of(var)).split(node["op"], node["value"])
        visit(node["yes"], node, "yes", [*ancestors, node], {**domains, var.name: yes_d})
        visit(node["no"], node, "no", [*ancestors, node], {**domains, var.name: no_d})

    visit(root, None, None, [], {})
    return out


class PerturbationError(RuntimeError):
    """The tree could not be grown to hold the requested violations."""


def inject(
    root: Node,
    parameter: Parameter,
    vocab: Vocabulary,
    counts: dict[Criterion, int],
    rng: random.Random,
    *,
    max_depth: int = MAX_TREE_DEPTH,
    attempts: int = 50,
) -> Node:
    """A copy of the valid ``root`` with exactly ``counts[c]`` violations of each criterion."""
    for _ in range(attempts):
        result = _try_inject(copy.deepcopy(root), parameter, vocab, counts, rng, max_depth)
        if result is not None:
            return result
    raise PerturbationError(f"could not inject {counts} into a tree for {parameter.name}")


def _try_inject(
    root: Node,
    parameter: Parameter,
    vocab: Vocabulary,
    counts: dict[Criterion, int],
    rng: random.Random,
    max_depth: int,
) -> Node | None:
    k1, k2, k3 = (counts.get(c, 0) for c in ("c1", "c2", "c3"))
    c2_kinds = [rng.choice(C2_KINDS) for _ in range(k2)]
    n_pairs = sum(1 for k in c2_kinds if k != "decided_by_ancestor")
    n_decided = k2 - n_pairs
    # Grow until there are enough leaf-parents and leaves (each growth adds one of each).
    for _ in range(40):
        sites = _sites(root, vocab)
        decisions = [s for s in sites if node_kind(s.node) == "decision"]
        pairs = [s for s in decisions if all(node_kind(s.node[b]) == "leaf" for b in ("yes", "no"))]
        leaves = [s for s in sites if node_kind(s.node) == "leaf"]
        if (
            len(decisions) >= max(k1, 1 if n_decided else 0)
            and len(pairs) >= n_pairs
            and (len(leaves) >= 2 * n_pairs + n_decided + k3 + 1)
        ):
            break
        growable = [s for s in leaves if s.depth < max_depth - 2]
        if not growable:
            return None
        site = rng.choice(growable)
        new = random_decision(parameter, vocab, site.domains, rng)
        if new is None:
            return None
        _replace(root, site, new)
    else:
        return None

    sites = _sites(root, vocab)
    decisions = [s for s in sites if node_kind(s.node) == "decision"]
    pair_sites = [
        s for s in decisions if all(node_kind(s.node[b]) == "leaf" for b in ("yes", "no"))
    ]
    rng.shuffle(pair_sites)
    chosen_pairs = pair_sites[:n_pairs]
    if len(chosen_pairs) < n_pairs:
        return None
    reserved = {id(s.node[b]) for s in chosen_pairs for b in ("yes", "no")}
    free_leaves = [s for s in sites if node_kind(s.node) == "leaf" and id(s.node) not in reserved]
    rng.shuffle(free_leaves)
    # Decided-by-ancestor sites: a free leaf with an ancestor whose condition stays valid.
    c1_nodes = rng.sample(decisions, k1) if k1 <= len(decisions) else None
    if c1_nodes is None:
        return None
    broken = {id(n.node) for n in c1_nodes}
    decided_sites = []
    for s in free_leaves:
        if len(decided_sites) == n_decided:
            break
        valid_ancestors = [a for a in s.ancestors if id(a) not in broken]
        if valid_ancestors and s.depth < max_depth:
            decided_sites.append((s, rng.choice(valid_ancestors)))
    if len(decided_sites) < n_decided:
        return None
    used = {id(s.node) for s, _ in decided_sites}
    c3_sites = [s for s in free_leaves if id(s.node) not in used][:k3]
    if len(c3_sites) < k3:
        return None

    token = iter(range(1, 1000))
    for site in c1_nodes:
        _break_condition(site.node, vocab, rng, next(token))
    pair_kinds = [k for k in c2_kinds if k != "decided_by_ancestor"]
    for site, kind in zip(chosen_pairs, pair_kinds, strict=True):
        if kind == "missing_branch":
            del site.node[rng.choice(("yes", "no"))]
        else:
            site.node["no"] = {"level": site.node["yes"]["level"]}
    for site, ancestor in decided_sites:
        yes_level, no_level = rng.sample(parameter.levels, 2)
        repeat = {
            "question": ancestor.get("question", ""),
            "variable": ancestor["variable"],
            "op": ancestor["op"],
            "value": copy.deepcopy(ancestor["value"]),
            "yes": {"level": yes_level},
            "no": {"level": no_level},
        }
        _replace(root, site, repeat)
    for site in c3_sites:
        n = next(token)
        if rng.choice(C3_KINDS) == "invalid_level":
            site.node["level"] = f"invalid_level_{n}"
        else:
            junk: Any = rng.choice([f"{rng.choice(parameter.levels)} {n}", n, [f"junk_{n}"]])
            _replace(root, site, junk)
    if _accidental_twins(root, {id(s.node) for s in chosen_pairs}):
        return None
    return root


def _replace(root: Node, site: _Site, new: Any) -> None:
    if site.parent is None:
        if not isinstance(new, dict):
            raise PerturbationError("cannot replace the root by a non-node")
        root.clear()
        root.update(new)
        site.node = root
    else:
        assert site.key is not None
        site.parent[site.key] = new


def _break_condition(node: Node, vocab: Vocabulary, rng: random.Random, n: int) -> None:
    var = vocab.variable_map()[node["variable"]]
    kind = rng.choice(("unknown_variable", "op_type", "value_domain", "compound_value"))
    if kind == "unknown_variable":
        node["variable"] = rng.choice(
            [f"unknown_variable_{n}", f"{var.name}_and_carrying_object_{n}"]
        )
    elif kind == "op_type":
        invalid = sorted({"eq", "ne", "lt", "le", "gt", "ge", "in"} - VALID_OPS[var.type])
        node["op"] = (
            invalid[n % len(invalid)] if invalid and rng.random() < 0.5 else f"approximately_{n}"
        )
        if node["op"] == "in":
            node["op"] = (
                f"roughly_{n}"  # keep one fault: 'in' with a scalar would also be a value fault
            )
    elif kind == "value_domain":
        if var.type in ("float", "int"):
            top = var.max if var.max is not None else 1e6
            node["value"] = float(top) + 100.0 + n
            if node["op"] == "in":
                node["value"] = [float(top) + 100.0 + n]
        else:
            node["value"] = [f"not_a_value_{n}"] if node["op"] == "in" else f"not_a_value_{n}"
    elif node["op"] == "in":
        node["op"] = "eq"
        node["value"] = [*node["value"], f"extra_{n}"]
    else:
        node["value"] = [node["value"], f"extra_{n}"]


def _accidental_twins(root: Node, intended: set[int]) -> bool:
    """Whether some decision other than an intended one now has identical branches."""
    stack = [root]
    while stack:
        node = stack.pop()
        if not isinstance(node, dict) or node_kind(node) != "decision":
            continue
        yes, no = node.get("yes"), node.get("no")
        if (
            id(node) not in intended
            and yes is not None
            and no is not None
            and node_kind(yes) in ("leaf", "decision")
            and node_kind(no) in ("leaf", "decision")
            and canonical(yes) == canonical(no)
        ):
            return True
        stack.extend(c for c in (yes, no) if c is not None)
    return False


__all__ = ["C2_KINDS", "C3_KINDS", "PerturbationError", "inject"]
