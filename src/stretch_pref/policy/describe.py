"""Decision trees as indented text a person can read (the demo summary, logs, the README).

movement_speed
  IF approaching_user == true  (Is the robot approaching the user?)
    -> low    because: startles easily (Client Factors)
  ELSE
    -> medium
"""

from __future__ import annotations

import json
from typing import Any

from stretch_pref.contracts.policy import Decision, PolicySet, Tree

SYMBOLS = {"eq": "==", "ne": "!=", "lt": "<", "le": "<=", "gt": ">", "ge": ">=", "in": "in"}


def condition_text(variable: str, op: str, value: Any) -> str:
    return f"{variable} {SYMBOLS.get(op, op)} {json.dumps(value)}"


def tree_lines(tree: Tree, *, because: bool = True, width: int = 60) -> list[str]:
    lines = [tree.parameter]

    def walk(node: Any, depth: int) -> None:
        pad = "  " * depth
        if isinstance(node, Decision):
            q = f"  ({node.question})" if node.question else ""
            lines.append(f"{pad}IF {condition_text(node.variable, node.op, node.value)}{q}")
            walk(node.yes, depth + 1)
            lines.append(f"{pad}ELSE")
            walk(node.no, depth + 1)
            return
        why = ""
        if because and node.because:
            text = " ".join(node.because.split())
            why = f"    because: {text[:width]}{'...' if len(text) > width else ''}"
        lines.append(f"{pad}-> {node.level}{why}")

    walk(tree.root, 1)
    return lines


def policy_text(policy: PolicySet, **kwargs: Any) -> str:
    return "\n".join("\n".join(tree_lines(t, **kwargs)) for t in policy.trees)


__all__ = ["condition_text", "policy_text", "tree_lines"]
