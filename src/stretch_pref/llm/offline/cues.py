"""Intents in one clause: which way a person wants each parameter to move, and how surely.

A clause's cues are read on a family's natural scale (speed: slow..fast, distance:
close..far, notification: quiet..talkative). Each cue has a form: an *excess* ("too fast",
"in my face", "never told me") asks to move away from what it names, a *desire* ("faster",
"back off", "tell me") towards it, and a *bare* adjective ("fast") takes its meaning from its
frame: "too", "so", "how", "enough", a judgement in the clause. Then negation ("not too
fast", "didn't tell me", "doesn't need to be so slow"), hedges ("a bit", "maybe") and
intensity ("way too", "much", "a lot", "terrifying") are applied.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from stretch_pref.llm.offline import lexicon
from stretch_pref.llm.offline.patterns import Match, find_all, phrase_pattern
from stretch_pref.llm.offline.semantics import ParamInfo, Semantics, name_words

_PREDICATE = frozenset(
    {
        "was",
        "is",
        "seemed",
        "seems",
        "felt",
        "feels",
        "looked",
        "looks",
        "got",
        "went",
        "moved",
        "moves",
        "came",
        "drove",
        "goes",
        "go",
        "move",
        "moving",
        "going",
        "were",
        "are",
        "be",
        "being",
        "turned",
        "turns",
        "reached",
        "swung",
        "spun",
        "extended",
    }
)
_VOLITION = frozenset({"want", "wanted", "wants", "like", "wish", "prefer", "care"})
_DESCRIBE = frozenset({"got", "became", "getting", "went", "gets", "become"})
_THAN_SELF = frozenset(
    {
        "i",
        "me",
        "comfortable",
        "liked",
        "like",
        "wanted",
        "want",
        "expected",
        "necessary",
        "needed",
        "needs",
        "ok",
        "okay",
        "safe",
        "preferred",
        "would",
    }
)
_FOLLOW_SCOPE = frozenset({"to", "by", "up", "in", "around"})
_FRAME_WORDS = frozenset(
    {
        "on",
        "at",
        "to",
        "be",
        "as",
        "is",
        "was",
        "stay",
        "keep",
        "prefer",
        "like",
        "want",
        "set",
        "kept",
        "stays",
        "remain",
        "remains",
        "left",
        "use",
    }
)
#: Last words of hedges ("kind of close", "a bit close"): a hedged complaint, not a scope.
_HEDGE_TAILS = frozenset({"of", "bit", "little", "slightly", "tad", "somewhat", "touch"})
_LEVEL_NOT = frozenset({"too", "so", "very", "really", "overly", "quite"})
_FRAMES = (
    "would|i like|love|prefer|rather|want, i would rather, i want|wish, would be better, "
    "should|could be, should|could have been, it would be nice|good|great, i prefer, "
    "i would like it"
)


@dataclass(frozen=True)
class Intent:
    """One reading of a cue: direction on the family scale (+1 = the high pole), 0 = keep."""

    family: str
    direction: int
    strength: int
    kind: str  # explicit | keep | level | inferred
    cue: str
    start: int
    end: int
    hedged: bool = False
    uncertain: bool = False
    strong: bool = False
    level: str | None = None
    params: tuple[str, ...] = ()


@dataclass
class ClauseCues:
    """What one clause says: intents, the positions they use, and its judgements."""

    intents: list[Intent] = field(default_factory=list)
    blocked: frozenset[int] = frozenset()
    positive: bool = False
    negative: bool = False
    discomfort: bool = False
    startle: bool = False
    strong_affect: bool = False
    reassured: bool = False
    hedges: int = 0
    keep: bool = False
    topic_families: list[str] = field(default_factory=list)
    affect_words: list[str] = field(default_factory=list)


def _judgements(words: Sequence[str]) -> list[Match[str]]:
    entries = [
        (_FRAMES, "frame"),
        (phrase_pattern(lexicon.KEEP_PHRASES), "keep"),
        (phrase_pattern(lexicon.NEGATIVE), "neg"),
        (phrase_pattern(lexicon.DISCOMFORT), "dis"),
        (phrase_pattern(lexicon.POSITIVE), "pos"),
        (phrase_pattern(lexicon.HEDGES), "hedge"),
        (phrase_pattern(lexicon.STRONG_PHRASES), "strong"),
    ]
    return find_all(words, entries)


def _negator_before(words: Sequence[str], i: int, skip: set[int], reach: int = 4) -> int | None:
    for j in range(i - 1, max(-1, i - reach - 1), -1):
        if j in skip:
            continue
        if words[j] in lexicon.NEGATORS:
            return j
        if words[j] in lexicon.CONTRAST:
            return None
    return None


def _negation(words: Sequence[str], start: int, skip: set[int]) -> str:
    """'' (none), plain, volition ("don't want it faster"), deontic, prohibit ("don't ...")."""
    j = _negator_before(words, start, skip)
    if j is None:
        return ""
    between = set(words[j + 1 : start]) | ({words[j - 1]} if j > 0 else set())
    if between & set(lexicon.DEONTIC) or (words[j] == "no" and "need" in words[j + 1 : start + 1]):
        return "deontic"
    if between & _VOLITION:
        return "volition"
    head = j - 1 if j > 0 and words[j - 1] == "do" else j
    if words[j] == "not" and head != j and (head == 0 or words[head - 1] == "please"):
        return "prohibit"
    return "plain"


def _strong(words: Sequence[str], shouts: Sequence[bool], s: int, e: int, marks: set[int]) -> bool:
    before = words[max(0, s - 3) : s]
    if any(w in lexicon.STRONG for w in before):
        return True
    emph = [w for w in before if w in lexicon.EMPHASIS or w in lexicon.EXCESS_MARKERS]
    if len(emph) >= 2 and len(set(emph)) == 1:  # "really really", "too too"
        return True
    if any(p in marks for p in range(e, min(len(words), e + 3))):  # "slow down a lot"
        return True
    return any(shouts[s:e])


def judgement_flags(words: Sequence[str]) -> tuple[bool, bool]:
    """(positive, negative-or-discomfort) of a clause, for its neighbours' bare cues."""
    kinds = {m.payload for m in _judgements(words)}
    return "pos" in kinds, bool(kinds & {"neg", "dis"})


def analyse_clause(
    words: Sequence[str],
    shouts: Sequence[bool],
    sem: Semantics,
    nearby: tuple[bool, bool] = (False, False),
) -> ClauseCues:
    """The intents and judgements of one clause (no scope: see ``scope``).

    ``nearby`` is (positive, negative) judged in the other clauses of its chunk: "it drove
    slowly and I was fine with that" judges "slowly" in the next clause.
    """
    out = ClauseCues()
    judged = _judgements(words)
    skip: set[int] = set()
    strong_marks: set[int] = set()
    hedge_spans: list[tuple[int, int]] = []
    for m in judged:
        span = set(range(m.start, m.end))
        text = " ".join(words[m.start : m.end])
        if m.payload in ("frame", "pos", "neg", "keep"):
            skip |= span
        if m.payload == "hedge":
            hedge_spans.append((m.start, m.end))
            out.hedges += 1
        elif m.payload == "strong":
            strong_marks |= span
        elif m.payload == "dis":
            if _negator_before(words, m.start, skip, reach=3) is not None:
                out.reassured = True
            else:
                out.discomfort = True
                out.affect_words.append(text)
                out.startle |= any(w in lexicon.STARTLE for w in words[m.start : m.end])
                out.strong_affect |= any(w in lexicon.STRONG_AFFECT for w in words[m.start : m.end])
        elif m.payload == "pos":
            if _negator_before(words, m.start, skip, reach=2) is not None:
                out.negative = True
            else:
                out.positive = True
        elif m.payload == "neg":
            out.negative = True
        elif m.payload == "keep":
            out.keep = True
    hedge_ends = {e for _, e in hedge_spans}
    blocked: set[int] = set()
    families = [f for f in sem.families if f in lexicon.FAMILY_CUES]
    entries = [
        (pattern, (family, form, pole))
        for family in families
        for pattern, form, pole in lexicon.FAMILY_CUES[family]
    ]
    for m in find_all(words, entries):
        family, form, pole = m.payload
        if form == "inert":
            continue
        intent = _read_cue(
            words,
            shouts,
            m.start,
            m.end,
            family,
            form,
            pole,
            out,
            skip,
            strong_marks,
            hedge_ends,
            nearby,
        )
        if intent is not None:
            out.intents.append(intent)
            blocked.update(range(m.start, m.end))
    out.intents.extend(_generic_intents(words, sem, out, skip))
    out.intents = _level_intents(words, sem, out) + out.intents
    out.topic_families = topic_families(words, sem)
    out.blocked = frozenset(blocked)
    uncertain = out.hedges >= 2
    out.intents = [
        _with_params(i, words, sem, uncertain and not i.strong and i.kind == "explicit")
        for i in _dedupe(out.intents)
    ]
    return out


def _read_cue(
    words: Sequence[str],
    shouts: Sequence[bool],
    s: int,
    e: int,
    family: str,
    form: str,
    pole: int,
    clause: ClauseCues,
    skip: set[int],
    strong_marks: set[int],
    hedge_ends: set[int],
    nearby: tuple[bool, bool] = (False, False),
) -> Intent | None:
    cue = " ".join(words[s:e])
    neg = _negation(words, s, skip)
    strong = _strong(words, shouts, s, e, strong_marks) or clause.strong_affect
    hedged = s in hedge_ends or (s - 1) in hedge_ends or clause.hedges > 0
    nxt = words[e] if e < len(words) else ""
    prev = words[s - 1] if s > 0 else ""

    def make(direction: int, kind: str = "explicit") -> Intent:
        steps = 0 if direction == 0 else (2 if strong and not hedged else 1)
        return Intent(
            family,
            direction,
            steps,
            "keep" if direction == 0 else kind,
            cue,
            s,
            e,
            hedged=hedged,
            strong=strong and direction != 0,
        )

    if form == "excess":
        return make(0) if neg in ("plain", "volition") else make(-pole)
    if form == "desire":
        if nxt == "than" and set(words[e + 1 : e + 5]) & _THAN_SELF:
            return make(0) if neg == "plain" else make(-pole)
        if prev in _DESCRIBE:
            return make(0) if clause.positive and not clause.negative else make(-pole)
        if neg == "deontic":
            tail = set(words[e : e + 4])
            return (
                make(-pole)
                if tail & {"so", "that", "everything", "every", "all", "constantly", "always"}
                else make(0)
            )
        if neg in ("volition", "prohibit"):
            return make(0)
        return make(pole)
    # bare: the frame decides
    if not _bare_applies(words, s, e, family):
        return None
    excess = False
    if prev in lexicon.EXCESS_MARKERS or (
        s >= 2 and words[s - 2] in lexicon.EXCESS_MARKERS and prev in lexicon.STRONG
    ):
        excess = True
    elif nxt == "enough":
        return make(pole) if neg else make(0)
    elif prev in lexicon.EMPHASIS or prev in lexicon.STRONG:
        excess = True
    elif prev == "how" or (s >= 2 and words[s - 2] == "how" and prev in lexicon.EMPHASIS):
        if clause.negative or clause.discomfort:
            excess = True
        elif clause.positive:
            return make(0)
        else:
            return None
    elif (
        s in hedge_ends
        or (nxt == "for" and set(words[e + 1 : e + 3]) & {"me", "my", "comfort"})
        or clause.negative
        or clause.discomfort
    ):
        excess = True
    elif clause.positive:
        return make(0)
    elif nearby[1]:
        excess = True
    elif nearby[0]:
        return make(0)
    elif family == "speed" and set(words[max(0, s - 2) : s]) & _PREDICATE:
        excess = True
    if not excess:
        return None
    if neg in ("plain", "volition"):
        return make(0)
    return make(-pole)


def _bare_applies(words: Sequence[str], s: int, e: int, family: str) -> bool:
    """Rule out bare words that are not about the parameter here."""
    w = words[s]
    prev = words[s - 1] if s > 0 else ""
    nxt = words[e] if e < len(words) else ""
    if w == "far" and (nxt in ("too", "more", "less", "better", "worse") or nxt.endswith("er")):
        return False  # "far too fast": an intensifier
    if w == "far" and prev in ("so", "as", "thus", "by") and nxt not in ("away", "off", "from"):
        return False  # "so far"
    if family == "speed" and words[0] == "i" and not {"it", "robot", "arm", "its"} & set(words[:s]):
        return False  # "I get tired so quickly": about the person, not the robot
    markers = lexicon.EXCESS_MARKERS | lexicon.EMPHASIS | lexicon.STRONG | _HEDGE_TAILS
    if family == "distance" and nxt in _FOLLOW_SCOPE and prev not in markers:
        return False  # "close to me": a scope, not a complaint
    return not (w in ("quick", "fast") and nxt in ("question", "note", "thing", "word", "look"))


def _generic_intents(
    words: Sequence[str], sem: Semantics, clause: ClauseCues, skip: set[int]
) -> list[Intent]:
    """Cues for parameters of no known family, said of their own name or description words."""
    out = []
    for p in sem.params:
        if not p.family.startswith("generic:"):
            continue
        for i, w in enumerate(words):
            if w not in p.topics:
                continue
            window = words[max(0, i - 3) : i]
            after = words[i + 1 : i + 3]
            neg = _negation(words, i, skip) in ("plain", "volition")
            direction: int | None = None
            if {"too", "so"} & set(window) and {"much", "many", "high", "strong", "big"} & set(
                window + after
            ):
                direction = -1
            elif "enough" in after or "enough" in window:
                direction = 1 if neg else 0
            elif set(window) & set(lexicon.GENERIC_MORE):
                direction = 1
            elif set(window) & set(lexicon.GENERIC_LESS):
                direction = -1
            elif "too" in window or (clause.negative and not clause.positive):
                direction = -1 if "too" in window else None
            elif clause.positive:
                direction = 0
            if direction is None:
                continue
            if neg and direction != 0 and "enough" not in after:
                direction = 0
            strength = 0 if direction == 0 else (2 if set(window) & lexicon.STRONG else 1)
            out.append(
                Intent(
                    p.family,
                    direction,
                    strength,
                    "keep" if direction == 0 else "explicit",
                    " ".join(words[max(0, i - 3) : i + 1]),
                    i,
                    i + 1,
                    hedged=clause.hedges > 0,
                    params=(p.name,),
                )
            )
            break
    return out


def _level_intents(words: Sequence[str], sem: Semantics, clause: ClauseCues) -> list[Intent]:
    """ "keep the speed at medium": a level named outright, for a parameter the clause names."""
    out = []
    for p in sem.params:
        names = set(p.topics) | set(lexicon.TOPIC_WORDS.get(p.family, ()))
        if not names & set(words):
            continue
        for i, w in enumerate(words):
            if w not in p.levels or i == 0:
                continue
            before = words[max(0, i - 2) : i]
            if not set(before) & _FRAME_WORDS or set(before) & _LEVEL_NOT:
                continue
            if _negator_before(words, i, set(), reach=3) is not None:
                continue
            out.append(
                Intent(
                    p.family,
                    0,
                    0,
                    "level",
                    " ".join(words[max(0, i - 3) : i + 1]),
                    i,
                    i + 1,
                    level=w,
                    params=(p.name,),
                )
            )
            break
    return out


def topic_families(words: Sequence[str], sem: Semantics) -> list[str]:
    """Families a clause names ("the speed was fine", "the talking was ok")."""
    found = []
    present = set(words)
    for family in sem.families:
        topics = set(lexicon.TOPIC_WORDS.get(family, ()))
        for p in sem.params_of(family):
            topics |= set(name_words(p.name))
        if present & topics:
            found.append(family)
    return found


def _with_params(intent: Intent, words: Sequence[str], sem: Semantics, uncertain: bool) -> Intent:
    params = intent.params or tuple(p.name for p in params_for(intent.family, words, sem))
    return replace(intent, params=params, uncertain=uncertain)


def params_for(family: str, words: Sequence[str], sem: Semantics) -> list[ParamInfo]:
    """The parameters of ``family`` a clause is about: the ones it names, else all of them."""
    candidates = sem.params_of(family)
    if len(candidates) <= 1:
        return candidates
    present = set(words)
    generic = set(lexicon.FAMILY_WORDS.get(family, ()))
    named = [p for p in candidates if (set(name_words(p.name)) - generic) & present]
    return named or candidates


def _dedupe(intents: list[Intent]) -> list[Intent]:
    """One intent per position; a named level outranks a cue read at the same words."""
    out: list[Intent] = []
    for i in intents:
        if any(
            o.start <= i.start < o.end or i.start <= o.start < i.end
            for o in out
            if o.family == i.family
        ):
            continue
        out.append(i)
    return sorted(out, key=lambda i: (i.start, i.family))


__all__ = ["ClauseCues", "Intent", "analyse_clause", "params_for", "topic_families"]
