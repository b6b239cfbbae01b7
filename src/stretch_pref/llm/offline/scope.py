"""What part of the task a statement is about, and the conditions that observe it.

References are found in a clause's words (phases, nearness, sides, objects, boolean
states such as being in view, and "everything" / "the rest") and then resolved against the
context's own task phases and state variables. A reference the vocabulary cannot observe
(a side when there is no side variable) becomes a note, never an invented variable.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from stretch_pref.llm.offline import lexicon
from stretch_pref.llm.offline.patterns import find_all, phrase_pattern
from stretch_pref.llm.offline.semantics import Semantics, name_words
from stretch_pref.llm.offline.text import stem


@dataclass(frozen=True)
class Ref:
    """One reference: kind is phase, approach, near, side, object, bool, global or rest."""

    kind: str
    key: tuple[object, ...]
    start: int
    end: int
    words: str


@dataclass(frozen=True)
class Cond:
    """An atomic test on one state variable, in the vocabulary's own terms."""

    variable: str
    op: str
    value: object
    text: str

    @property
    def key(self) -> tuple[str, str, str]:
        return (self.variable, self.op, repr(self.value))


@dataclass
class Scope:
    """A clause's resolved scope: conditions (a conjunction), the phases named, notes."""

    conditions: list[Cond] = field(default_factory=list)
    phases: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    unobservable: bool = False
    global_marker: bool = False
    rest_marker: bool = False

    @property
    def key(self) -> tuple[tuple[str, str, str], ...]:
        return tuple(sorted(c.key for c in self.conditions))


def concept_phases(concept: str, sem: Semantics) -> list[str]:
    """The task phases a way of speaking refers to: anchors in ids first, then descriptions."""
    ids = sem.phase_ids
    if not ids:
        return []
    if concept == "start":
        return ids[:1]
    if concept == "end":
        return ids[-1:]
    anchors = {stem(a) for a in lexicon.PHASE_CONCEPTS[concept][1]}
    by_id = [pid for pid in ids if {stem(w) for w in name_words(pid)} & anchors]
    if by_id:
        return by_id
    return [pid for pid, desc in sem.phases if {stem(w) for w in name_words(desc)} & anchors]


def _direct_phase_refs(words: Sequence[str], sem: Semantics, blocked: set[int]) -> list[Ref]:
    """Words naming a phase by its id ("the retreat", "at the counter", "going home")."""
    out = []
    for pid in sem.phase_ids:
        stems = {stem(w) for w in name_words(pid)} - lexicon.PHASE_STOP_STEMS
        for i, w in enumerate(words):
            if i in blocked or len(w) < 4 or stem(w) not in stems:
                continue
            prev = words[i - 1] if i else ""
            if (w == "home" and prev in ("at", "my")) or (w == "place" and prev in ("in", "the")):
                continue
            out.append(Ref("phase", (pid,), i, i + 1, w))
    return out


def find_refs(words: Sequence[str], sem: Semantics, blocked: frozenset[int]) -> list[Ref]:
    """Every scope reference in a clause; positions in ``blocked`` belong to intents."""
    refs: list[Ref] = []
    entries: list[tuple[str, tuple[str, tuple[object, ...]]]] = []
    for concept, (triggers, _) in lexicon.PHASE_CONCEPTS.items():
        entries.append((triggers, ("concept", (concept,))))
    for pattern, side in lexicon.SIDE_PATTERNS:
        entries.append((pattern, ("side", (side,))))
    for pattern, anchors, value in lexicon.BOOL_REFS:
        entries.append((pattern, ("bool", (anchors, value))))
    entries.append((phrase_pattern(lexicon.PROXIMITY), ("near", ())))
    entries.append((phrase_pattern(lexicon.REST_MARKERS), ("rest", ())))
    entries.append((phrase_pattern(lexicon.GLOBAL_MARKERS), ("global", ())))
    used: set[int] = set(blocked)
    for m in find_all(words, entries, frozenset(blocked)):
        kind, key = m.payload
        text = " ".join(words[m.start : m.end])
        refs.append(Ref(kind, key, m.start, m.end, text))
        used.update(range(m.start, m.end))
    objects = _object_refs(words, sem, used)
    refs.extend(objects)
    refs.extend(_direct_phase_refs(words, sem, used))
    refs = [r for r in refs if not (r.kind == "side" and _body_side(words, r))]
    near = next((r for r in refs if r.kind == "near"), None)
    if near is not None:
        radius = _radius(words)
        if radius is not None:
            refs[refs.index(near)] = Ref("near", (radius,), near.start, near.end, near.words)
    return sorted(refs, key=lambda r: (r.start, r.kind))


def _body_side(words: Sequence[str], r: Ref) -> bool:
    """ "I can't move my right side", "my left arm": the person's body, not a position."""
    before = set(words[max(0, r.start - 3) : r.start])
    after = set(words[r.end : r.end + 2])
    return bool(before & lexicon.BODY_VERBS or after & lexicon.BODY_PARTS)


def _object_refs(words: Sequence[str], sem: Semantics, used: set[int]) -> list[Ref]:
    index = sem.value_index() if sem.variables else {}
    spoken = {w for syn in lexicon.OBJECT_SYNONYMS.values() for w in syn} | set(index)
    out = []
    for i, w in enumerate(words):
        if i in used or w not in spoken:
            continue
        window = words[max(0, i - 3) : i]
        if not any(t in lexicon.OBJECT_TRIGGERS for t in window):
            continue
        hits = index.get(w, [])
        key: tuple[object, ...] = tuple(hits[0]) if hits else ("?", w)
        out.append(Ref("object", key, i, i + 1, w))
    return out


def _radius(words: Sequence[str]) -> float | None:
    """ "within half a metre", "closer than 1.5 m": a spoken radius in metres."""
    for i, w in enumerate(words):
        unit = lexicon.DISTANCE_UNITS.get(w)
        if unit is None or i == 0:
            continue
        prev = words[i - 1]
        if prev in lexicon.NUMBER_WORDS:
            value = lexicon.NUMBER_WORDS[prev]
        else:
            try:
                value = float(prev.replace(",", "."))
            except ValueError:
                continue
        before = set(words[max(0, i - 5) : i - 1])
        if before & {"within", "than", "under", "inside", "below"}:
            return round(value * unit, 2)
    return None


def resolve(refs: Sequence[Ref], sem: Semantics) -> Scope:
    """The refs as conditions on the context's own variables, with notes for the rest."""
    scope = Scope()
    conds: list[Cond] = []
    phases: list[str] = []
    for r in refs:
        if r.kind == "concept":
            found = concept_phases(str(r.key[0]), sem)
            if found:
                phases.extend(p for p in found if p not in phases)
            elif r.key[0] == "approach":
                conds.extend(_approach_fallback(sem, scope, r.words))
            else:
                scope.notes.append(f'"{r.words}" names no phase of this task')
        elif r.kind == "phase":
            phases.extend(p for p in r.key if isinstance(p, str) and p not in phases)
        elif r.kind == "global":
            scope.global_marker = True
        elif r.kind == "rest":
            scope.rest_marker = True
    if phases:
        ordered = [p for p in sem.phase_ids if p in phases]
        scope.phases = ordered
        conds.extend(_phase_conditions(ordered, sem, scope))
    for r in refs:
        if r.kind == "near":
            conds.extend(_near_conditions(r, sem, scope))
        elif r.kind == "side":
            conds.extend(_side_conditions(r, sem, scope))
        elif r.kind == "object":
            conds.extend(_object_conditions(r, scope))
        elif r.kind == "bool":
            conds.extend(_bool_conditions(r, sem, scope))
    scope.conditions = _merge(conds)[:4]
    return scope


def _phase_conditions(phases: list[str], sem: Semantics, scope: Scope) -> list[Cond]:
    var = sem.phase_var()
    if var is None:
        scope.notes.append(
            f"refers to the phase(s) {', '.join(phases)}, but no state variable holds the task phase"
        )
        scope.unobservable = True
        return []
    values = [v for v in var.values if v in phases]
    if not values or len(values) == len(var.values):
        return []
    if len(values) == 1:
        return [Cond(var.name, "eq", values[0], f"{var.name} is {values[0]}")]
    return [Cond(var.name, "in", values, f"{var.name} is one of {', '.join(values)}")]


def _approach_fallback(sem: Semantics, scope: Scope, words: str) -> list[Cond]:
    var = sem.bool_var(("approach",))
    if var is None:
        scope.notes.append(f'"{words}": no phase or state variable observes the approach')
        scope.unobservable = True
        return []
    return [Cond(var.name, "eq", True, f"{var.name} is true")]


def _near_conditions(r: Ref, sem: Semantics, scope: Scope) -> list[Cond]:
    var = sem.distance_var()
    if var is not None:
        radius = float(r.key[0]) if r.key else lexicon.NEAR_RADIUS_M
        lo = var.min if var.min is not None else float("-inf")
        hi = var.max if var.max is not None else float("inf")
        if lo < radius <= hi:
            value: float | int = (
                int(radius) if var.type == "int" and radius.is_integer() else radius
            )
            if var.type == "int" and not float(value).is_integer():
                value = int(radius) + 1
            return [Cond(var.name, "lt", value, f"{var.name} below {value}")]
    approach = sem.bool_var(("approach",))
    if approach is not None:
        scope.notes.append(f'"{r.words}" read as {approach.name} (no distance variable fits)')
        return [Cond(approach.name, "eq", True, f"{approach.name} is true")]
    scope.notes.append(f'"{r.words}": no state variable measures nearness to the user')
    scope.unobservable = True
    return []


def _side_conditions(r: Ref, sem: Semantics, scope: Scope) -> list[Cond]:
    side = str(r.key[0])
    var = sem.side_var()
    if var is None:
        scope.notes.append(
            f'"{r.words}" refers to the {side} side, but no state variable tells sides: '
            "it cannot become a condition"
        )
        scope.unobservable = True
        return []
    if side not in var.values:
        scope.notes.append(f'"{r.words}": {var.name} has no value {side!r}')
        scope.unobservable = True
        return []
    return [Cond(var.name, "eq", side, f"{var.name} is {side}")]


def _object_conditions(r: Ref, scope: Scope) -> list[Cond]:
    var, value = str(r.key[0]), r.key[1]
    if var == "?":
        scope.notes.append(f'"{r.words}" is not an object the state variables know')
        scope.unobservable = True
        return []
    return [Cond(var, "eq", value, f"{var} is {value}")]


def _bool_conditions(r: Ref, sem: Semantics, scope: Scope) -> list[Cond]:
    anchors, value = r.key
    var = sem.bool_var(tuple(anchors))  # type: ignore[arg-type]
    if var is None:
        scope.notes.append(f'"{r.words}": no state variable observes this')
        scope.unobservable = True
        return []
    return [Cond(var.name, "eq", bool(value), f"{var.name} is {str(bool(value)).lower()}")]


def _merge(conds: list[Cond]) -> list[Cond]:
    """One condition per variable: enum values united with ``in``, contradictions dropped."""
    out: dict[str, Cond] = {}
    dropped: set[str] = set()
    for c in conds:
        if c.variable in dropped:
            continue
        prev = out.get(c.variable)
        if prev is None:
            out[c.variable] = c
            continue
        if prev.key == c.key:
            continue
        if prev.op in ("eq", "in") and c.op in ("eq", "in") and not isinstance(c.value, bool):
            values = _as_list(prev.value) + [
                v for v in _as_list(c.value) if v not in _as_list(prev.value)
            ]
            out[c.variable] = Cond(
                c.variable, "in", values, f"{c.variable} is one of {', '.join(map(str, values))}"
            )
        elif prev.op == c.op == "lt":
            out[c.variable] = prev if float(prev.value) <= float(c.value) else c  # type: ignore[arg-type]
        else:
            del out[c.variable]
            dropped.add(c.variable)
    return list(out.values())


def _as_list(value: object) -> list[object]:
    return list(value) if isinstance(value, list) else [value]


__all__ = ["Cond", "Ref", "Scope", "concept_phases", "find_refs", "resolve"]
