"""A tiny phrase matcher for the lexicon's patterns over normalised word lists.

Syntax (see ``lexicon``): phrases separated by ", "; words are slots; ``a|b`` a choice; a
trailing ``?`` an optional slot; ``*`` any one word. Matching is longest-first and
non-overlapping, scanned left to right, so the result never depends on dictionary order.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Generic, TypeVar

T = TypeVar("T")

Slot = tuple[frozenset[str], bool]  # (choices, optional); choices {"*"} is a wildcard
Phrase = tuple[Slot, ...]


@lru_cache(maxsize=4096)
def compile_pattern(pattern: str) -> tuple[Phrase, ...]:
    """A pattern string as its phrases of slots."""
    phrases = []
    for phrase in pattern.split(", "):
        slots = []
        for word in phrase.split():
            optional = word.endswith("?")
            slots.append((frozenset(word.rstrip("?").split("|")), optional))
        if slots:
            phrases.append(tuple(slots))
    return tuple(phrases)


def match_at(words: Sequence[str], i: int, phrase: Phrase) -> int | None:
    """The end (exclusive) of the longest match of ``phrase`` starting at ``i``, or None."""
    best: int | None = None

    def walk(pos: int, k: int) -> None:
        nonlocal best
        if k == len(phrase):
            if pos > i and (best is None or pos > best):
                best = pos
            return
        choices, optional = phrase[k]
        if pos < len(words) and ("*" in choices or words[pos] in choices):
            walk(pos + 1, k + 1)
        if optional:
            walk(pos, k + 1)

    walk(i, 0)
    return best


@dataclass(frozen=True)
class Match(Generic[T]):
    start: int
    end: int
    payload: T


def find_all(
    words: Sequence[str],
    entries: Iterable[tuple[str, T]],
    blocked: frozenset[int] = frozenset(),
) -> list[Match[T]]:
    """Non-overlapping matches of every (pattern, payload), longest first, then leftmost.

    Positions in ``blocked`` are never part of a match. Ties in length go to the entry that
    comes first, so the lexicon's order is the tie-break.
    """
    candidates: list[tuple[int, int, int, Match[T]]] = []
    for order, (pattern, payload) in enumerate(entries):
        for phrase in compile_pattern(pattern):
            first, optional = phrase[0]
            anchored = not optional and "*" not in first
            for i in range(len(words)):
                if anchored and words[i] not in first:
                    continue
                end = match_at(words, i, phrase)
                if end is not None and not any(p in blocked for p in range(i, end)):
                    candidates.append((-(end - i), i, order, Match(i, end, payload)))
    candidates.sort(key=lambda c: (c[0], c[1], c[2]))
    taken: set[int] = set()
    out: list[Match[T]] = []
    for _, _, _, m in candidates:
        span = range(m.start, m.end)
        if not any(p in taken for p in span):
            taken.update(span)
            out.append(m)
    out.sort(key=lambda m: (m.start, m.end))
    return out


def contains(words: Sequence[str], pattern: str) -> bool:
    """Whether any phrase of ``pattern`` occurs in ``words``."""
    phrases = compile_pattern(pattern)
    return any(match_at(words, i, p) is not None for p in phrases for i in range(len(words)))


def phrase_pattern(phrases: Iterable[str]) -> str:
    """Plain phrases (no syntax) joined as one pattern."""
    return ", ".join(phrases)


__all__ = ["Match", "compile_pattern", "contains", "find_all", "match_at", "phrase_pattern"]
