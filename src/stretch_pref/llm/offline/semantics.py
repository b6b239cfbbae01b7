"""What a context's own parameters, phases and state variables mean, read from the inputs.

Nothing here names the default vocabulary: a parameter's family (speed, distance,
notification or generic) comes from its name and description, a variable's role (task
phase, distance to the user, approaching, sides, objects, view, ...) from its type, name,
description and values. A context with other parameters or variables gets other answers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from stretch_pref.contracts import Parameter, StateVariable
from stretch_pref.llm.offline import lexicon
from stretch_pref.llm.offline.text import stem

_SPLIT = re.compile(r"[^a-z0-9]+")
_GENERIC_STOP = frozenset(
    {
        "the",
        "a",
        "an",
        "of",
        "to",
        "how",
        "and",
        "or",
        "is",
        "it",
        "its",
        "robot",
        "user",
        "when",
        "what",
        "does",
        "do",
        "from",
        "with",
        "for",
        "in",
        "on",
        "at",
        "level",
        "parameter",
        "often",
        "much",
        "far",
        "fast",
        "that",
        "this",
        "by",
        "be",
        "are",
    }
)


def name_words(text: str) -> list[str]:
    return [w for w in _SPLIT.split(text.lower()) if w]


@dataclass(frozen=True)
class ParamInfo:
    """One parameter and how intents on its family's scale become its levels."""

    name: str
    family: str
    levels: tuple[str, ...]
    default: str
    safe: str
    invert: bool
    topics: frozenset[str]
    description: str

    def index(self, level: str) -> int:
        return self.levels.index(level)

    def param_direction(self, family_direction: int) -> int:
        """A direction on the family's scale (+1 = faster, further, more talk) as levels."""
        return -family_direction if self.invert else family_direction

    def shift(self, family_direction: int, steps: int) -> str:
        """The default moved ``steps`` levels in ``family_direction``, clamped to the ends."""
        i = self.index(self.default) + self.param_direction(family_direction) * steps
        return self.levels[max(0, min(len(self.levels) - 1, i))]

    @property
    def safe_direction(self) -> int:
        """+1 or -1 in level order (0 when the default is already the safe level)."""
        d = self.index(self.safe) - self.index(self.default)
        return (d > 0) - (d < 0)

    def toward_safe(self, level: str) -> bool:
        """Whether ``level`` lies on the safe side of the default (or is the safe level)."""
        d = self.index(level) - self.index(self.default)
        return level == self.safe or (d != 0 and ((d > 0) - (d < 0)) == self.safe_direction)

    def safety_rank(self, level: str) -> int:
        """0 for the safe level, growing with the distance from it."""
        return abs(self.index(level) - self.index(self.safe))


def parameter_family(name: str, description: str) -> tuple[str, bool]:
    """(family, inverted) from the name first, then the description."""
    for source in (name_words(name), name_words(description)):
        stems = {stem(w) for w in source}
        for family, words in lexicon.FAMILY_WORDS.items():
            if stems & {stem(w) for w in words}:
                invert = family == "distance" and any(w in lexicon.INVERTED_NAMES for w in source)
                return family, invert
    return "generic", False


def param_info(p: Parameter) -> ParamInfo:
    family, invert = parameter_family(p.name, p.description)
    own = [w for w in name_words(p.name) + name_words(p.description) if w not in _GENERIC_STOP]
    return ParamInfo(
        name=p.name,
        family=family if family != "generic" else f"generic:{p.name}",
        levels=tuple(p.levels),
        default=p.default,
        safe=p.safe_level,
        invert=invert,
        topics=frozenset(w for w in own if len(w) >= 3),
        description=p.description,
    )


@dataclass
class Semantics:
    """The context as the reasoner needs it. Parameters and variables may be absent (the
    profile step has none): then intents stay on their families and scopes on phases."""

    phases: list[tuple[str, str]]
    params: list[ParamInfo] = field(default_factory=list)
    variables: dict[str, StateVariable] = field(default_factory=dict)

    @classmethod
    def from_inputs(cls, inputs: dict[str, Any]) -> Semantics:
        phases = [(str(p["id"]), str(p.get("description", ""))) for p in inputs.get("phases", [])]
        if not phases and isinstance(inputs.get("phase"), dict):
            ph = inputs["phase"]
            phases = [(str(ph["id"]), str(ph.get("description", "")))]
        params = [param_info(Parameter.model_validate(p)) for p in inputs.get("parameters", [])]
        variables = {}
        for raw in inputs.get("state_variables", []):
            var = StateVariable.model_validate(raw)
            if var.values_from_task and not var.values:
                var = var.model_copy(update={"values": [p for p, _ in phases]})
            variables[var.name] = var
        return cls(phases=phases, params=params, variables=variables)

    @property
    def phase_ids(self) -> list[str]:
        return [p for p, _ in self.phases]

    @property
    def families(self) -> list[str]:
        """The families intents are sorted into: the parameters', or all known ones."""
        if self.params:
            return sorted({p.family for p in self.params})
        return sorted(lexicon.FAMILY_WORDS)

    def params_of(self, family: str) -> list[ParamInfo]:
        return [p for p in self.params if p.family == family]

    # ------------------------------------------------------------ variable roles
    def phase_var(self) -> StateVariable | None:
        ids = set(self.phase_ids)
        found = [
            v
            for v in self.variables.values()
            if v.type == "enum" and (v.values_from_task or (ids and ids <= set(v.values)))
        ]
        found.sort(key=lambda v: ("phase" not in v.name, v.name))
        return found[0] if found else None

    def distance_var(self) -> StateVariable | None:
        nums = [v for v in self.variables.values() if v.type in ("float", "int")]
        ranked = []
        for v in nums:
            words = set(name_words(v.name))
            text = f"{v.name} {v.description}".lower()
            if "distance" in text or "gap" in words or "dist" in words:
                person = any(w in text for w in ("user", "person", "human", "people", "patient"))
                ranked.append((not person, v.name, v))
        ranked.sort(key=lambda r: (r[0], r[1]))
        return ranked[0][2] if ranked else None

    def bool_var(self, anchors: tuple[str, ...]) -> StateVariable | None:
        """The bool variable whose name holds one of the anchor stems (first anchor wins)."""
        bools = sorted(
            (v for v in self.variables.values() if v.type == "bool"), key=lambda v: v.name
        )
        for anchor in anchors:
            for v in bools:
                if any(stem(w).startswith(anchor) for w in name_words(v.name)):
                    return v
        return None

    def side_var(self) -> StateVariable | None:
        for v in sorted(self.variables.values(), key=lambda v: v.name):
            if v.type == "enum" and {"left", "right"} <= set(v.values):
                return v
        return None

    def value_index(self) -> dict[str, list[tuple[str, str]]]:
        """Spoken word -> [(enum variable, value)] for enums other than phases and sides."""
        skip = {v.name for v in (self.phase_var(), self.side_var()) if v is not None}
        index: dict[str, list[tuple[str, str]]] = {}
        for v in sorted(self.variables.values(), key=lambda v: v.name):
            if v.type != "enum" or v.name in skip:
                continue
            for value in v.values:
                if value.lower() in ("none", "unknown", "other", "nothing", "null"):
                    continue
                spoken = {value.lower(), value.lower() + "s"}
                spoken |= set(lexicon.OBJECT_SYNONYMS.get(value.lower(), ()))
                spoken |= {" ".join(name_words(value))}
                for word in sorted(spoken):
                    index.setdefault(word, []).append((v.name, value))
        return index

    def extra_words(self) -> frozenset[str]:
        """The context's own words, so a misspelt phase or parameter name is still found."""
        words: set[str] = set()
        for pid, desc in self.phases:
            words |= set(name_words(pid)) | set(name_words(desc))
        for p in self.params:
            words |= set(name_words(p.name)) | set(p.levels) | set(p.topics)
        for v in self.variables.values():
            words |= set(name_words(v.name))
            for value in v.values:
                words |= set(name_words(value))
        return frozenset(w for w in words if w.isalpha() and len(w) >= 4)


__all__ = ["ParamInfo", "Semantics", "name_words", "param_info", "parameter_family"]
