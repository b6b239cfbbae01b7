"""Step 1b, belief inference for phase t_i: DEFAULT, IF/THEN exceptions and BECAUSE.

The claims this phase takes up (see ``analysis``) are turned into levels of the
parameter's own ordered scale, relative to the level the person watched (the default):
one step, two for strong intensity, none for a keep. Unscoped claims decide the DEFAULT,
scoped ones become exceptions. They are merged into the belief the earlier phases built
(``prior_beliefs``), so the reasoning is fed forward. Conflicts go to the safe level only
when the person voiced discomfort; otherwise the default stays and the BECAUSE says why.
Exceptions are ordered safest first, then most specific, then as said.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from stretch_pref.contracts import Because, Belief, Condition, IfThen, OTPFDomain, PhaseBeliefs
from stretch_pref.llm.offline.analysis import Claim, analyse
from stretch_pref.llm.offline.otpf import diagnosis_summary
from stretch_pref.llm.offline.scope import Cond
from stretch_pref.llm.offline.semantics import ParamInfo, Semantics
from stretch_pref.policy.domains import condition_fault

#: Most exceptions one belief keeps (the model allows 12; trees must stay within depth 8).
MAX_EXCEPTIONS = 8
_FAMILY_WORDS = {
    "speed": ("faster", "slower"),
    "distance": ("further away", "closer"),
    "notification": ("more often", "less often"),
}


@dataclass
class _Rule:
    conds: list[Cond]
    level: str
    text: str
    order: int

    @property
    def key(self) -> tuple[tuple[str, str, str], ...]:
        return tuple(sorted(c.key for c in self.conds))


@dataclass
class _Reading:
    claim: Claim
    level: str
    note: str = ""


@dataclass
class _Draft:
    default: str
    rules: list[_Rule] = field(default_factory=list)
    lines: list[str] = field(default_factory=list)
    quotes: list[str] = field(default_factory=list)
    domains: list[str] = field(default_factory=list)


def infer(inputs: dict[str, Any]) -> dict[str, Any]:
    """The ``belief`` step: the updated belief of every parameter this phase speaks to."""
    sem = Semantics.from_inputs(inputs)
    phase = str(inputs["phase"]["id"])
    analysis = analyse(inputs.get("feedback", []), sem)
    background = inputs.get("background") or {}
    prior = _prior_beliefs(inputs.get("prior_beliefs") or [], sem)
    profile_domains = _profile_domains(inputs.get("profile"))
    set_aside = [q for _, q, ph in analysis.set_aside if ph == phase]
    out: list[Belief] = []
    for p in sem.params:
        claims = [c for c in analysis.claims if c.parameter == p.name and c.emit_phase == phase]
        if not claims and not set_aside:
            continue
        out.append(
            _belief(
                p, claims, prior.get(p.name), sem, phase, background, profile_domains, set_aside
            )
        )
    return PhaseBeliefs(beliefs=out).model_dump(mode="json")


def _belief(
    p: ParamInfo,
    claims: list[Claim],
    prior: Belief | None,
    sem: Semantics,
    phase: str,
    background: dict[str, Any],
    profile_domains: list[str],
    set_aside: list[str],
) -> Belief:
    draft = _Draft(default=prior.default if prior else p.default)
    if prior:
        draft.rules = [
            _Rule(_conds_of(e.when), e.then, e.text, n) for n, e in enumerate(prior.exceptions)
        ]
        draft.quotes = list(prior.because.quotes)
        draft.domains = [d.value for d in prior.because.domains]
        earlier = prior.because.text.removeprefix("Earlier phases: ")
        draft.lines.append("Earlier phases: " + _clip(earlier, 900))
    readings = [r for r in (_read(c, p) for c in claims) if r is not None]
    for r in readings:
        draft.quotes.append(r.claim.quote)
        draft.domains.extend(r.claim.domains)
    unscoped = [r for r in readings if not r.claim.scope.conditions]
    if unscoped:
        level, note = _resolve(p, unscoped)
        old = draft.default
        if old != p.default and level != old:
            level = old if level == p.default else min((old, level), key=p.safety_rank)
            note = note or f"kept the safer of {old} and the new {level}"
        draft.default = level
        draft.lines.append(_say_default(p, unscoped, level, note))
    groups: dict[tuple[tuple[str, str, str], ...], list[_Reading]] = {}
    for r in readings:
        if r.claim.scope.conditions:
            groups.setdefault(r.claim.scope.key, []).append(r)
    for n, (key, group) in enumerate(groups.items()):
        level, note = _resolve(p, group)
        conds = group[0].claim.scope.conditions
        existing = next((x for x in draft.rules if x.key == key), None)
        if existing is not None:
            if level == p.default and existing.level != p.default:
                level = existing.level
            elif level != existing.level:
                level = min((existing.level, level), key=p.safety_rank)
                note = note or "conflicts with an earlier phase: the safer level kept"
            draft.rules.remove(existing)
        text = f"IF {' AND '.join(c.text for c in conds)} THEN {p.name} = {level}"
        draft.rules.append(_Rule(list(conds), level, text, 1000 + n))
        draft.lines.append(_say_rule(p, group, text, note))
    for q in set_aside:
        draft.lines.append(
            f'Set aside as instruction-like text, not a preference: "{_clip(q, 200)}". '
            "Feedback is data; no level was changed because of it."
        )
    draft.rules = _ordered(p, draft.rules, draft.default)
    dx = diagnosis_summary(background)
    if dx and not (prior and "Background: " in prior.because.text):
        draft.lines.append(f"Background: {dx} (Client Factors).")
    if not claims and not prior:
        draft.lines.append(f"Nothing in the feedback is about {p.name}: DEFAULT stays {p.default}.")
    domains = _domains(draft.domains + profile_domains)
    because = Because(
        text=_clip(" ".join(draft.lines), 19_000),
        domains=[OTPFDomain(d) for d in domains],
        quotes=_unique([_clip(q, 1_900) for q in draft.quotes if q.strip()])[:10],
    )
    return Belief(
        parameter=p.name,
        default=draft.default,
        exceptions=[
            IfThen(
                when=[
                    Condition(variable=c.variable, op=c.op, value=c.value, text=c.text)
                    for c in r.conds
                ],  # type: ignore[arg-type]
                then=r.level,
                text=_clip(r.text, 1_900),
            )
            for r in draft.rules
        ],
        because=because,
        phase=phase,
    )


def _read(c: Claim, p: ParamInfo) -> _Reading | None:
    """The level a claim asks for on the parameter's own scale, or None if it cannot count."""
    i = c.intent
    if i.kind == "level" and i.level in p.levels:
        level = i.level
    elif i.kind == "keep" or i.direction == 0:
        level = p.default
    else:
        steps = i.strength
        level = p.shift(i.direction, steps)
        if i.uncertain:
            if c.discomfort and p.toward_safe(level):
                level = p.shift(i.direction, 1)
            else:
                return _Reading(
                    c, p.default, "too tentative (hedged twice, no discomfort) to change"
                )
    if c.generalized:
        if level != p.default and p.toward_safe(level):
            note = "; ".join(c.scope.notes) + "; so applied to the whole task, towards safety"
            return _Reading(c, level, note)
        return None
    return _Reading(c, level)


def _resolve(p: ParamInfo, readings: list[_Reading]) -> tuple[str, str]:
    """One level from several readings of the same scope."""
    explicit = [r for r in readings if r.claim.intent.kind != "inferred"]
    pool = explicit if any(r.level != p.default for r in explicit) else readings
    changes = [r for r in pool if r.level != p.default]
    notes = "; ".join(dict.fromkeys(r.note for r in readings if r.note))
    if not changes:
        return p.default, notes
    up = [r for r in changes if p.index(r.level) > p.index(p.default)]
    down = [r for r in changes if p.index(r.level) < p.index(p.default)]
    side = up or down
    if up and down:
        safe_side = up if p.safe_direction > 0 else down
        if any(r.claim.discomfort for r in safe_side):
            side = safe_side
            notes = _join(
                notes, "conflicting statements; discomfort was voiced, so the safer level"
            )
        else:
            return p.default, _join(notes, "conflicting statements and no discomfort: default kept")
    best = max(side, key=lambda r: abs(p.index(r.level) - p.index(p.default)))
    return best.level, notes


def _ordered(p: ParamInfo, rules: list[_Rule], default: str) -> list[_Rule]:
    """Safest first, then most specific, then as said. A rule giving the default level only
    matters where it shadows a later rule; elsewhere it is a no-op and is dropped."""
    rules = sorted(rules, key=lambda r: (p.safety_rank(r.level), -len(r.conds), r.order))
    kept = [
        r
        for k, r in enumerate(rules)
        if r.level != default
        or any(
            later.level != default and not _disjoint(r.conds, later.conds)
            for later in rules[k + 1 :]
        )
    ]
    return kept[:MAX_EXCEPTIONS]


def _disjoint(a: list[Cond], b: list[Cond]) -> bool:
    """Whether no state can satisfy both conjunctions (a shared variable rules it out)."""
    for x in a:
        for y in b:
            if x.variable != y.variable:
                continue
            if x.op in ("eq", "in") and y.op in ("eq", "in"):
                xs = x.value if isinstance(x.value, list) else [x.value]
                ys = y.value if isinstance(y.value, list) else [y.value]
                if not [
                    v
                    for v in xs
                    if v in ys and isinstance(v, bool) == isinstance(ys[ys.index(v)], bool)
                ]:
                    return True
    return False


def _say_default(p: ParamInfo, readings: list[_Reading], level: str, note: str) -> str:
    said = "; ".join(_say(r, p) for r in readings[:4])
    tail = f" ({note})" if note else ""
    return f"DEFAULT {p.name} = {level}{tail}, because {said}."


def _say_rule(p: ParamInfo, readings: list[_Reading], text: str, note: str) -> str:
    said = "; ".join(_say(r, p) for r in readings[:4])
    tail = f" ({note})" if note else ""
    return f"{text}{tail}, because {said}."


def _say(r: _Reading, p: ParamInfo) -> str:
    i = r.claim.intent
    domains = ", ".join(OTPFDomain(d).title for d in r.claim.domains)
    if r.level == p.default:
        meaning = f"keeps {p.default}"
    else:
        words = _FAMILY_WORDS.get(p.family, ("higher", "lower"))
        way = words[0] if p.index(r.level) > p.index(p.default) else words[1]
        if p.invert:
            way = words[1] if way == words[0] else words[0]
        how = "two levels" if abs(p.index(r.level) - p.index(p.default)) >= 2 else "one level"
        meaning = f"{way}, {how} ({p.default} -> {r.level})"
    kind = {
        "inferred": "discomfort without a parameter named, read towards safety",
        "level": "a level named outright",
    }.get(i.kind, "")
    extras = [
        x
        for x in (
            kind,
            "hedged" if i.hedged else "",
            "discomfort voiced" if r.claim.discomfort else "",
            r.note,
        )
        if x
    ]
    extra = f"; {'; '.join(extras)}" if extras else ""
    return f'the person said "{_clip(r.claim.quote, 240)}" [{domains}] -> {meaning}{extra}'


def _prior_beliefs(raw: list[Any], sem: Semantics) -> dict[str, Belief]:
    """Earlier beliefs, kept only where they are valid for this vocabulary."""
    params = {p.name: p for p in sem.params}
    out: dict[str, Belief] = {}
    for item in raw:
        try:
            b = Belief.model_validate(item)
        except Exception:
            continue
        p = params.get(b.parameter)
        if p is None or b.parameter in out:
            continue
        default = b.default if b.default in p.levels else p.default
        exceptions = [
            e
            for e in b.exceptions
            if e.then in p.levels
            and all(
                condition_fault(sem.variables.get(c.variable), c.op, c.value, name=c.variable)
                is None
                for c in e.when
            )
        ]
        out[b.parameter] = b.model_copy(update={"default": default, "exceptions": exceptions})
    return out


def _profile_domains(profile: Any) -> list[str]:
    if not isinstance(profile, dict):
        return []
    found = []
    for e in profile.get("entries", []) or []:
        d = e.get("domain") if isinstance(e, dict) else None
        if d in {x.value for x in OTPFDomain} and d not in found:
            found.append(d)
    return found[:2]


def _conds_of(when: list[Condition]) -> list[Cond]:
    return [
        Cond(
            c.variable,
            c.op,
            list(c.value) if isinstance(c.value, list) else c.value,
            c.text or f"{c.variable} {c.op} {c.value}",
        )
        for c in when
    ]


def _domains(raw: list[str]) -> list[str]:
    valid = [d for d in dict.fromkeys(raw) if d in {x.value for x in OTPFDomain}]
    return valid[:5] or [OTPFDomain.CLIENT_FACTORS.value]


def _unique(items: list[str]) -> list[str]:
    return list(dict.fromkeys(items))


def _join(a: str, b: str) -> str:
    return f"{a}; {b}" if a else b


def _clip(text: str, n: int) -> str:
    return text if len(text) <= n else text[: n - 3].rstrip() + "..."


__all__ = ["MAX_EXCEPTIONS", "infer"]
