"""OTPF domain cues: which of the five domains a piece of feedback or background speaks to.

Client Factors (values and beliefs, body functions such as fatigue, tremor, startle,
vision, hearing), Contexts (the kitchen, the table, the wheelchair, people), Performance
Patterns (routines, habits), Performance Skills (motor, process, social interaction) and
Occupations (eating, meal preparation), each found with the words that show it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from stretch_pref.llm.offline import lexicon
from stretch_pref.llm.offline.patterns import find_all
from stretch_pref.llm.offline.text import Token, correct, quote, tokenize


@dataclass(frozen=True)
class Hit:
    """One domain cue: the OTPF domain, its subcategory, what it means, and the words."""

    domain: str
    subcategory: str
    finding: str
    start: int
    end: int
    words: str


def hits(words: Sequence[str]) -> list[Hit]:
    """Every OTPF cue in a word list, one per domain and subcategory (the first one)."""
    entries = [(pattern, (d, sub, finding)) for pattern, d, sub, finding in lexicon.OTPF_CUES]
    seen: set[tuple[str, str]] = set()
    out = []
    for m in find_all(words, entries):
        domain, sub, finding = m.payload
        if (domain, sub) in seen:
            continue
        seen.add((domain, sub))
        out.append(Hit(domain, sub, finding, m.start, m.end, " ".join(words[m.start : m.end])))
    return out


@dataclass(frozen=True)
class BackgroundFact:
    """A finding from the intake (B) with the verbatim words it rests on."""

    domain: str
    subcategory: str
    finding: str
    quote: str


def background_facts(background: dict[str, object]) -> list[BackgroundFact]:
    """The background B classified: diagnosis, aids, input methods, age, notes."""
    out: list[BackgroundFact] = []
    diagnosis = str(background.get("diagnosis", "") or "")
    if diagnosis:
        found = _diagnoses(diagnosis)
        for meaning in found or ["the diagnosis as stated"]:
            out.append(
                BackgroundFact(
                    "client_factors", "body functions (diagnosis)", meaning, diagnosis[:600]
                )
            )
    aid = background.get("mobility_aid")
    if isinstance(aid, str) and aid.strip():
        out.append(
            BackgroundFact(
                "contexts",
                "environmental factors: products and technology (mobility aid)",
                "the mobility aid is part of the person's space",
                aid.strip()[:600],
            )
        )
    methods = background.get("input_methods")
    if isinstance(methods, list):
        for m in methods:
            if isinstance(m, str) and m.strip():
                out.append(
                    BackgroundFact(
                        "contexts",
                        "environmental factors: products and technology (input methods)",
                        "how the person gives feedback and controls technology",
                        m.strip()[:600],
                    )
                )
    age = background.get("age")
    if isinstance(age, int) and not isinstance(age, bool):
        out.append(BackgroundFact("contexts", "personal factors", f"age {age}", str(age)))
    texts = [
        str(v)
        for k, v in sorted(background.items())
        if k not in ("diagnosis", "mobility_aid", "input_methods", "age") and isinstance(v, str)
    ]
    for text in texts:
        tokens = correct(tokenize(text))
        words = [t.norm for t in tokens if t.is_word]
        word_tokens = [t for t in tokens if t.is_word]
        for h in hits(words):
            span = _sentence_of(text, word_tokens, h.start, h.end)
            out.append(BackgroundFact(h.domain, h.subcategory, h.finding, span))
    return out


def diagnosis_summary(background: dict[str, object]) -> str:
    """A short clinical reading of the diagnosis, for BECAUSE texts."""
    diagnosis = str(background.get("diagnosis", "") or "")
    found = _diagnoses(diagnosis)
    return "; ".join(found) if found else diagnosis[:200]


def _diagnoses(diagnosis: str) -> list[str]:
    words = [t.norm for t in tokenize(diagnosis) if t.is_word]
    entries = [(pattern, meaning) for pattern, meaning in lexicon.DIAGNOSES]
    out: list[str] = []
    for m in find_all(words, entries):
        if m.payload not in out:
            out.append(m.payload)
    return out


def _sentence_of(text: str, tokens: list[Token], start: int, end: int) -> str:
    """The sentence of ``text`` around the word span, verbatim."""
    if not tokens:
        return text[:600]
    a, b = tokens[start].start, tokens[min(end, len(tokens)) - 1].end
    left = max(
        text.rfind(".", 0, a), text.rfind("!", 0, a), text.rfind("?", 0, a), text.rfind(";", 0, a)
    )
    stops = [
        i
        for i in (text.find(".", b), text.find("!", b), text.find("?", b), text.find(";", b))
        if i != -1
    ]
    right = min(stops) if stops else len(text)
    span = text[left + 1 : right].strip()
    return span[:600] if span else quote(text, tokens[start:end])


__all__ = ["BackgroundFact", "Hit", "background_facts", "diagnosis_summary", "hits"]
