"""Text normalisation for spoken and typed feedback: tokens with spans, slips, fuzzy matching.

Feedback arrives as ASR transcripts or typing by people with limited hand function, so it
carries slips ("to fast", "abit", "its to close"), stretched letters ("faaast"), missing
apostrophes ("didnt") and misspellings ("distence"). Every token keeps the character span of
the original text, so whatever the analysis finds can be quoted verbatim.
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Iterable
from dataclasses import dataclass, replace
from functools import lru_cache

from stretch_pref.llm.offline import lexicon


@dataclass(frozen=True)
class Token:
    """One normalised word or punctuation mark and the span of the original text it covers."""

    norm: str
    start: int
    end: int
    raw: str
    corrected: bool = False

    @property
    def is_word(self) -> bool:
        return self.norm[:1].isalnum()

    @property
    def shout(self) -> bool:
        """Written in capitals (a typed shout): emphasis."""
        letters = [c for c in self.raw if c.isalpha()]
        return len(letters) >= 3 and all(c.isupper() for c in letters)


_TOKEN = re.compile(r"[^\W_]+(?:[.,]\d+|['’][^\W\d_]+)?|[.!?;:,()]")
_NUMBER_UNIT = re.compile(r"(\d+(?:[.,]\d+)?)([a-z]+)")
_CONTRACTIONS = {
    "n't": "not",
    "'re": "are",
    "'ve": "have",
    "'ll": "will",
    "'d": "would",
    "'m": "am",
    "'s": "is",
}


def fold(text: str) -> str:
    """Lower case, compatibility-normalised, curly apostrophes straightened."""
    return unicodedata.normalize("NFKC", text).replace("’", "'").replace("‘", "'").lower()


def tokenize(text: str) -> list[Token]:
    """Words and clause punctuation, contractions and known slips expanded, spans kept."""
    out: list[Token] = []
    for m in _TOKEN.finditer(text):
        raw = m.group(0)
        word = fold(raw)
        out.extend(_expand(word, raw, m.start(), m.end()))
    return _fix_slips(out)


def _expand(word: str, raw: str, start: int, end: int) -> list[Token]:
    unit = _NUMBER_UNIT.fullmatch(word)
    if unit and unit.group(2) in lexicon.DISTANCE_UNITS:  # "1.5m"
        return [Token(unit.group(1), start, end, raw), Token(unit.group(2), start, end, raw)]
    if word in lexicon.SPLIT_WORDS:
        return [Token(w, start, end, raw, True) for w in lexicon.SPLIT_WORDS[word]]
    if "'" in word:
        head, _, tail = word.partition("'")
        tail = "'" + tail
        if word in ("won't", "can't", "shan't"):
            base = {"won't": "will", "can't": "can", "shan't": "shall"}[word]
            return [Token(base, start, end, raw), Token("not", start, end, raw)]
        if word.endswith("n't"):
            return [Token(word[:-3], start, end, raw), Token("not", start, end, raw)]
        if tail in _CONTRACTIONS and head in lexicon.CONTRACTION_HEADS:
            return [Token(head, start, end, raw), Token(_CONTRACTIONS[tail], start, end, raw)]
        return [Token(head + tail[1:], start, end, raw)]  # possessive or odd: drop the mark
    return [Token(word, start, end, raw)]


def _fix_slips(tokens: list[Token]) -> list[Token]:
    """Context-dependent slips: to/two -> too before an excess word, clothes -> close, ..."""
    out = list(tokens)
    for i, tok in enumerate(out):
        nxt = out[i + 1].norm if i + 1 < len(out) else ""
        after = out[i + 2].norm if i + 2 < len(out) else ""
        prev = out[i - 1].norm if i > 0 else ""
        if tok.norm in ("to", "two") and _too_follows(nxt, after, prev):
            out[i] = replace(tok, norm="too", corrected=True)
        elif tok.norm == "clothes" and nxt in ("to", "by", "enough"):
            out[i] = replace(tok, norm="close", corrected=True)
        elif tok.norm == "quite" and (
            prev in ("too", "very", "so", "really") or not nxt[:1].isalpha()
        ):
            out[i] = replace(tok, norm="quiet", corrected=True)
    return out


def _too_follows(nxt: str, after: str, prev: str) -> bool:
    fixed = correct_word(nxt) if nxt else ""
    if fixed not in lexicon.TOO_TARGETS:
        return False
    if fixed == "slow" and after == "down":  # "started to slow down"
        return False
    if fixed == "close" and after in ("the", "a", "its", "it", "gripper"):  # "to close the gripper"
        return False
    return prev not in ("want", "wanted", "like", "need", "needs", "have", "has", "had", "used")


# ---------------------------------------------------------------- fuzzy matching


def damerau(a: str, b: str, limit: int) -> int:
    """Optimal-string-alignment edit distance, giving up (returns limit + 1) past ``limit``."""
    if abs(len(a) - len(b)) > limit:
        return limit + 1
    prev2: list[int] = []
    prev = list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        cur = [i] + [0] * len(b)
        best = cur[0]
        for j in range(1, len(b) + 1):
            cost = 0 if a[i - 1] == b[j - 1] else 1
            v = min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost)
            if i > 1 and j > 1 and a[i - 1] == b[j - 2] and a[i - 2] == b[j - 1]:
                v = min(v, prev2[j - 2] + 1)
            cur[j] = v
            best = min(best, v)
        if best > limit:
            return limit + 1
        prev2, prev = prev, cur
    return prev[-1]


def _squeezes(word: str) -> list[str]:
    """Variants of ``word`` with runs of a repeated letter shortened to one or two."""
    runs = [(m.group(0)[0], len(m.group(0))) for m in re.finditer(r"(.)\1*", word)]
    variants = [""]
    for ch, n in runs:
        options = [ch] if n == 1 else [ch, ch * 2]
        variants = [v + o for v in variants for o in options][:64]
    return sorted(set(variants) - {word}, key=lambda v: (len(v), v))


@lru_cache(maxsize=16_384)
def correct_word(word: str, extra: frozenset[str] = frozenset()) -> str:
    """The cue word ``word`` was meant to be, or ``word`` itself.

    Known words are left alone; stretched letters are squeezed; then a bounded edit distance
    to the cue vocabulary (plus ``extra``, the context's own words) is tried. Short words and
    common English words are never "corrected", so "last" does not become "fast".
    """
    if not word.isalpha() or word in lexicon.KNOWN or word in extra:
        return word
    targets = lexicon.CUE_WORDS | extra
    for v in _squeezes(word):
        if v in targets or v in lexicon.KNOWN:
            return v
    if len(word) < 4:
        return word
    limit = 1 if len(word) <= 6 else 2
    best: tuple[int, int, str] | None = None
    for cand in _bucket(len(word), targets):
        if cand[0] != word[0] and not (len(word) > 1 and cand[:2] == word[1::-1]):
            continue
        d = damerau(word, cand, limit)
        if d <= limit:
            key = (d, abs(len(cand) - len(word)), cand)
            if best is None or key < best:
                best = key
    return best[2] if best else word


def _bucket(n: int, targets: frozenset[str]) -> Iterable[str]:
    return sorted(t for t in targets if abs(len(t) - n) <= 2 and len(t) >= 4)


def correct(tokens: list[Token], extra: frozenset[str] = frozenset()) -> list[Token]:
    """Every word token mapped to its intended cue word where it is a recognisable slip."""
    out = []
    for tok in tokens:
        fixed = correct_word(tok.norm, extra) if tok.is_word else tok.norm
        out.append(tok if fixed == tok.norm else replace(tok, norm=fixed, corrected=True))
    return _fix_slips(out)


# ---------------------------------------------------------------- stems and splitting


def stem(word: str) -> str:
    """A light suffix stripper, applied the same way to feedback and to phase texts."""
    w = word.lower()
    for suffix in ("ingly", "ing", "edly", "ed", "ies", "es", "s", "ly", "e"):
        if w.endswith(suffix) and len(w) - len(suffix) >= 3:
            w = w[: -len(suffix)]
            if suffix == "ies":
                w += "y"
            break
    if len(w) >= 4 and w[-1] == w[-2] and w[-1] not in "ls":
        w = w[:-1]
    return w.rstrip("e") if len(w) > 4 else w


SENTENCE_END = frozenset({".", "!", "?", ";"})


def sentences(tokens: list[Token]) -> list[list[Token]]:
    """Split at sentence punctuation (a decimal number is one token, so "1.5 m" stays)."""
    out: list[list[Token]] = [[]]
    for tok in tokens:
        if tok.norm in SENTENCE_END:
            if out[-1]:
                out.append([])
            continue
        out[-1].append(tok)
    return [s for s in out if s]


def words(tokens: list[Token]) -> list[str]:
    return [t.norm for t in tokens]


def quote(text: str, tokens: list[Token], limit: int = 600) -> str:
    """The verbatim original text the tokens cover (trimmed at a word end past ``limit``)."""
    if not tokens:
        return ""
    start, end = tokens[0].start, tokens[-1].end
    if end - start > limit:
        cut = max((t.end for t in tokens if t.end - start <= limit), default=start + limit)
        end = cut
    return text[start:end].strip()


__all__ = [
    "SENTENCE_END",
    "Token",
    "correct",
    "correct_word",
    "damerau",
    "fold",
    "quote",
    "sentences",
    "stem",
    "tokenize",
    "words",
]
