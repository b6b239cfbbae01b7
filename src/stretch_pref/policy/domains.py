"""What a state variable can still be on a tree path, so dead branches can be found.

Each domain starts as the variable's whole domain and is split by every test on the way
down. A test whose yes or no side is empty is decided by its ancestors: one of its branches
can never run. Used by the structural checker (c1, c2) and the perturbation generator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from stretch_pref.contracts.context import StateVariable

#: Operators valid for each variable type (c1). Floats have no eq/ne: a continuous
#: measurement never reliably equals a constant. Bools and enums are not ordered.
VALID_OPS: dict[str, frozenset[str]] = {
    "bool": frozenset({"eq", "ne"}),
    "enum": frozenset({"eq", "ne", "in"}),
    "float": frozenset({"lt", "le", "gt", "ge"}),
    "int": frozenset({"eq", "ne", "lt", "le", "gt", "ge", "in"}),
}


def is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def condition_fault(
    var: StateVariable | None, op: Any, value: Any, *, name: Any
) -> tuple[str, str] | None:
    """Why (variable, op, value) is not one valid atomic test, as (rule, message), or None."""
    if not isinstance(name, str) or not name:
        return "missing_variable", "the node names no variable"
    if var is None:
        return "unknown_variable", f"{name!r} is not an observable state variable"
    if not isinstance(op, str) or not op:
        return "missing_op", f"the test on {name} has no operator"
    if op not in VALID_OPS[var.type]:
        allowed = ", ".join(sorted(VALID_OPS[var.type]))
        return "op_type", f"operator {op!r} is not valid for {var.type} {name} (use {allowed})"
    if op == "in":
        if not isinstance(value, list) or not value:
            return "value_domain", f"'in' on {name} needs a non-empty list of values"
        bad = [v for v in value if not var.accepts(v)]
        if bad:
            return "value_domain", f"{bad[0]!r} is not a value of {name}"
        return None
    if isinstance(value, list | dict):
        return "compound_value", f"the test on {name} compares against several values with {op!r}"
    if value is None:
        return "missing_value", f"the test on {name} has no value"
    if not var.accepts(value):
        return "value_domain", f"{value!r} is outside the domain of {name}"
    return None


@dataclass(frozen=True)
class Interval:
    """A set of reals lo..hi; closed ends where the flags say so."""

    lo: float
    hi: float
    lo_closed: bool = True
    hi_closed: bool = True

    @property
    def empty(self) -> bool:
        if self.lo < self.hi:
            return False
        return not (self.lo == self.hi and self.lo_closed and self.hi_closed)

    def intersect(self, other: Interval) -> Interval:
        if self.lo > other.lo or (self.lo == other.lo and not self.lo_closed):
            lo, lo_c = self.lo, self.lo_closed
        else:
            lo, lo_c = other.lo, other.lo_closed
        if self.hi < other.hi or (self.hi == other.hi and not self.hi_closed):
            hi, hi_c = self.hi, self.hi_closed
        else:
            hi, hi_c = other.hi, other.hi_closed
        return Interval(lo, hi, lo_c, hi_c)


INF = math.inf


def holds(op: str, observed: Any, value: Any) -> bool:
    """The one definition of what a test means, shared by the engine and the checker."""
    if op == "eq":
        return observed == value and isinstance(observed, bool) == isinstance(value, bool)
    if op == "ne":
        return not holds("eq", observed, value)
    if op == "in":
        return any(holds("eq", observed, v) for v in value)
    if op == "lt":
        return observed < value
    if op == "le":
        return observed <= value
    if op == "gt":
        return observed > value
    if op == "ge":
        return observed >= value
    raise ValueError(f"unknown operator {op!r}")


def _ray(op: str, v: float) -> tuple[Interval, Interval]:
    """(where op holds, where it fails) for an ordering test against v."""
    below_open, below_closed = Interval(-INF, v, False, False), Interval(-INF, v, False, True)
    above_open, above_closed = Interval(v, INF, False, False), Interval(v, INF, True, False)
    return {
        "lt": (below_open, above_closed),
        "le": (below_closed, above_open),
        "gt": (above_open, below_closed),
        "ge": (above_closed, below_open),
    }[op]


@dataclass(frozen=True)
class Domain:
    """The values a variable may still take: a finite set, or an interval (+ exclusions)."""

    kind: str  # "set" | "real" | "int"
    values: frozenset[Any] = frozenset()
    interval: Interval = Interval(-INF, INF)
    excluded: frozenset[float] = field(default_factory=frozenset)

    @classmethod
    def of(cls, var: StateVariable) -> Domain:
        lo = -INF if var.min is None else float(var.min)
        hi = INF if var.max is None else float(var.max)
        if var.type == "bool":
            return cls("set", frozenset({True, False}))
        if var.type == "enum":
            return cls("set", frozenset(var.values))
        if var.type == "int":
            return cls("int", interval=Interval(math.ceil(lo), math.floor(hi)))
        return cls("real", interval=Interval(lo, hi))

    @property
    def empty(self) -> bool:
        if self.kind == "set":
            return not self.values
        if self.interval.empty:
            return True
        if self.kind == "int":
            lo, hi = self.interval.lo, self.interval.hi
            if math.isinf(lo) or math.isinf(hi):
                return False
            count = int(hi - lo + 1)
            return count <= sum(1 for x in self.excluded if lo <= x <= hi)
        return False

    def split(self, op: str, value: Any) -> tuple[Domain, Domain]:
        """(the domain where the test holds, where it fails); the test must be valid."""
        if self.kind == "set":
            yes = frozenset(x for x in self.values if holds(op, x, value))
            return Domain("set", yes), Domain("set", self.values - yes)
        if self.kind == "int":
            return self._split_int(op, value)
        yes_i, no_i = _ray(op, float(value))
        return (
            Domain("real", interval=self.interval.intersect(yes_i)),
            Domain("real", interval=self.interval.intersect(no_i)),
        )

    def _split_int(self, op: str, value: Any) -> tuple[Domain, Domain]:
        iv, ex = self.interval, self.excluded

        def within(lo: float, hi: float) -> Domain:
            return Domain("int", interval=iv.intersect(Interval(lo, hi)), excluded=ex)

        if op in ("lt", "le", "gt", "ge"):
            v = float(value)
            if op in ("lt", "le"):  # holds for x <= cut
                cut = math.ceil(v) - 1 if op == "lt" else math.floor(v)
                return within(-INF, cut), within(cut + 1, INF)
            first = math.floor(v) + 1 if op == "gt" else math.ceil(v)  # holds for x >= first
            return within(first, INF), within(-INF, first - 1)
        members = [float(v) for v in (value if op == "in" else [value])]
        inside = [m for m in members if iv.lo <= m <= iv.hi and m not in ex]
        hit = Domain("set", frozenset(inside))
        miss = Domain("int", interval=iv, excluded=ex | frozenset(members))
        return (miss, hit) if op == "ne" else (hit, miss)


__all__ = ["VALID_OPS", "Domain", "Interval", "condition_fault", "holds", "is_number"]
