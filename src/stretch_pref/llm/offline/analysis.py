"""The whole feedback F read once: statements, their scopes, and the claims they make.

Each utterance is split into sentences, each sentence into contrast chunks ("fine in the
kitchen | but too fast near me") and each chunk into clauses (at commas and "and it ...").
A clause with an intent but no scope borrows the scope of a clause before it in its chunk
("When it came toward me, it was too fast"); a chunk with a scope and no intent after one
with an intent keeps the old level there ("Too fast, except in the kitchen"); "fine" with
no topic keeps what its sentence talks about, or everything. Untagged, unscoped statements
are global (the DEFAULT); a statement tagged with a phase is about that phase unless it
says otherwise.

Every claim is then given the phase of the chain it is reasoned in (``emit_phase``): the
first phase it names, else the phase it was tagged with, else the first phase of the task.
The profile and belief steps of that phase take it up, so the reasoning moves forward
through the phases and every claim is used exactly once.
"""

from __future__ import annotations

import copy
import json
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from stretch_pref.llm.offline import lexicon
from stretch_pref.llm.offline.cues import ClauseCues, Intent, analyse_clause, judgement_flags
from stretch_pref.llm.offline.guard import is_imperative, is_instruction
from stretch_pref.llm.offline.otpf import Hit, hits
from stretch_pref.llm.offline.scope import Ref, Scope, find_refs, resolve
from stretch_pref.llm.offline.semantics import Semantics
from stretch_pref.llm.offline.text import Token, correct, quote, sentences, tokenize

#: Clauses longer than this are read in pieces (garbage or run-on text stays bounded).
MAX_CLAUSE_WORDS = 60


@dataclass(frozen=True)
class Claim:
    """One intent on one parameter (or family, when the step has no parameters), scoped."""

    parameter: str
    family: str
    intent: Intent
    scope: Scope
    utterance: int
    tagged: str | None
    quote: str
    discomfort: bool
    emit_phase: str
    domains: tuple[str, ...]
    generalized: bool = False


@dataclass(frozen=True)
class Statement:
    """A clause as the profile sees it: its words, OTPF cues, phases and intents."""

    utterance: int
    quote: str
    hits: tuple[Hit, ...]
    phases: tuple[str, ...]
    emit_phase: str
    intents: tuple[Intent, ...]
    notes: tuple[str, ...]
    discomfort: bool
    affect: tuple[str, ...]


@dataclass
class Analysis:
    claims: list[Claim] = field(default_factory=list)
    statements: list[Statement] = field(default_factory=list)
    set_aside: list[tuple[int, str, str]] = field(default_factory=list)


@dataclass
class _Clause:
    tokens: list[Token]
    words: list[str]
    cues: ClauseCues
    refs: list[Ref]
    chunk: int


#: Analyses of recent (feedback, context) pairs: every step of every candidate of a request
#: reads the same feedback, so it is analysed once. Results are copied out, never shared.
_CACHE: OrderedDict[str, Analysis] = OrderedDict()
_CACHE_SIZE = 32
_CACHE_LOCK = threading.Lock()


def analyse(feedback: Sequence[dict[str, Any]], sem: Semantics) -> Analysis:
    """Read every utterance of F against the context ``sem`` (memoised, deterministic)."""
    key = json.dumps([list(feedback), repr(sem)], sort_keys=True, default=str)
    with _CACHE_LOCK:
        hit = _CACHE.get(key)
        if hit is not None:
            _CACHE.move_to_end(key)
            return copy.deepcopy(hit)
    out = _analyse(feedback, sem)
    with _CACHE_LOCK:
        _CACHE[key] = out
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return copy.deepcopy(out)


def _analyse(feedback: Sequence[dict[str, Any]], sem: Semantics) -> Analysis:
    out = Analysis()
    extra = sem.extra_words()
    first = sem.phase_ids[0] if sem.phase_ids else "task"
    for n, utt in enumerate(feedback):
        text = str(utt.get("text", ""))
        index = int(utt.get("index", n)) if isinstance(utt.get("index", n), int) else n
        tagged = utt.get("phase") if utt.get("phase") in sem.phase_ids else None
        tokens = correct(tokenize(text), extra)
        sents = sentences(tokens)
        flagged = False
        for sent in sents:
            words = [t.norm for t in sent if t.is_word]
            raw = text[sent[0].start : sent[-1].end]
            if (
                is_instruction(words, raw, frozenset())
                or (flagged and is_imperative(words))
                or _snake_command(raw, words)
            ):
                flagged = True
                out.set_aside.append((index, quote(text, sent), tagged or first))
                continue
            _read_sentence(out, text, sent, index, tagged, sem, first)
    return out


def _snake_command(raw: str, words: list[str]) -> bool:
    import re

    return is_imperative(words) and re.search(lexicon.IDENTIFIER_RE, raw.lower()) is not None


def _split(sent: list[Token]) -> list[tuple[int, list[Token]]]:
    """(chunk index, clause tokens): chunks at contrast words, clauses at commas and "and it"."""
    out: list[tuple[int, list[Token]]] = []
    chunk, cur = 0, []
    for i, tok in enumerate(sent):
        nxt = sent[i + 1].norm if i + 1 < len(sent) else ""
        if tok.norm in lexicon.CONTRAST and (cur or out):
            if cur:
                out.append((chunk, cur))
            chunk, cur = chunk + 1, [tok]
            continue
        if tok.norm in (",", ":", "(", ")"):
            if nxt in ("which", "who", "what") and cur:  # "it was slow, which I liked"
                continue
            if cur:
                out.append((chunk, cur))
            cur = []
            continue
        if (
            tok.norm in ("and", "so", "then", "because", "cause")
            and nxt in lexicon.CLAUSE_SUBJECTS
            and cur
        ):
            out.append((chunk, cur))
            cur = []
            continue
        cur.append(tok)
        if len(cur) >= MAX_CLAUSE_WORDS:
            out.append((chunk, cur))
            cur = []
    if cur:
        out.append((chunk, cur))
    return out


def _read_sentence(
    out: Analysis,
    text: str,
    sent: list[Token],
    utterance: int,
    tagged: str | None,
    sem: Semantics,
    first: str,
) -> None:
    sentence_quote = quote(text, sent, limit=400)
    clauses: list[_Clause] = []
    parts = [(chunk, [t for t in toks if t.is_word]) for chunk, toks in _split(sent)]
    parts = [(chunk, toks) for chunk, toks in parts if toks]
    flags = [judgement_flags([t.norm for t in toks]) for _, toks in parts]
    for n, (chunk, words_tokens) in enumerate(parts):
        words = [t.norm for t in words_tokens]
        others = [flags[k] for k, (ch, _) in enumerate(parts) if ch == chunk and k != n]
        nearby = (any(f[0] for f in others), any(f[1] for f in others))
        shouts = [t.shout for t in words_tokens]
        cues = analyse_clause(words, shouts, sem, nearby)
        refs = find_refs(words, sem, cues.blocked)
        clauses.append(_Clause(words_tokens, words, cues, refs, chunk))
    if not clauses:
        return
    _borrow_scopes(clauses)
    _contrast_keeps(clauses)
    directional = [i.family for c in clauses for i in c.cues.intents if i.direction != 0]
    for c in clauses:
        intents = list(c.cues.intents)
        if (
            not intents
            and (c.cues.positive or c.cues.keep or c.cues.reassured)
            and not c.cues.negative
        ):
            families = c.cues.topic_families or sorted(set(directional)) or sem.families
            intents = [Intent(f, 0, 0, "keep", " ".join(c.words[:6]), 0, 0) for f in families]
            intents = [_attach(i, c.words, sem) for i in intents]
        if c.cues.discomfort and not any(
            i.direction != 0 and i.kind != "inferred"
            for x in clauses
            if x.chunk == c.chunk
            for i in x.cues.intents
        ):
            intents += _inferred(c, sem)
        scope = resolve(c.refs, sem)
        explicit = [r for r in c.refs if r.kind not in ("global", "rest")]
        if not explicit and not scope.global_marker and not scope.rest_marker and tagged:
            scope = resolve([Ref("phase", (tagged,), 0, 0, tagged)], sem)
        emit = scope.phases[0] if scope.phases else (tagged or first)
        domains = tuple(dict.fromkeys(["client_factors", *(h.domain for h in hits(c.words))]))
        discomfort = any(x.cues.discomfort for x in clauses if x.chunk == c.chunk)
        for intent in intents:
            targets = intent.params or ((intent.family,) if not sem.params else ())
            for param in targets:
                out.claims.append(
                    Claim(
                        parameter=param,
                        family=intent.family,
                        intent=intent,
                        scope=scope,
                        utterance=utterance,
                        tagged=tagged,
                        quote=sentence_quote,
                        discomfort=discomfort,
                        emit_phase=emit,
                        domains=domains,
                        generalized=bool(explicit) and not scope.conditions and scope.unobservable,
                    )
                )
        h = tuple(hits(c.words))
        if h or intents or scope.notes:
            phases = tuple(scope.phases) or ((tagged,) if tagged else ())
            out.statements.append(
                Statement(
                    utterance,
                    sentence_quote,
                    h,
                    phases,
                    emit,
                    tuple(intents),
                    tuple(scope.notes),
                    c.cues.discomfort,
                    tuple(c.cues.affect_words),
                )
            )


def _attach(intent: Intent, words: list[str], sem: Semantics) -> Intent:
    from stretch_pref.llm.offline.cues import params_for

    return replace(intent, params=tuple(p.name for p in params_for(intent.family, words, sem)))


def _borrow_scopes(clauses: list[_Clause]) -> None:
    """Scopes said in clauses of their own join the intents of their chunk: the scope-only
    clauses right before an unscoped intent ("When it came toward me, it was too fast"),
    else the nearest scoped clause before it, else a scope-only clause after it; a
    scope-only clause right after an intent adds to it ("too close, on my left")."""

    def scope_only(x: _Clause) -> bool:
        return bool(x.refs) and not x.cues.intents and not x.cues.positive and not x.cues.discomfort

    own = [list(c.refs) for c in clauses]
    for i, c in enumerate(clauses):
        if own[i] and c.cues.intents:
            for x in clauses[i + 1 :]:
                if x.chunk != c.chunk or not scope_only(x):
                    break
                c.refs = c.refs + [r for r in x.refs if r.kind not in ("global", "rest")]
            continue
        if own[i] or not (c.cues.intents or c.cues.positive or c.cues.discomfort):
            continue
        run: list[Ref] = []
        for k in range(i - 1, -1, -1):
            x = clauses[k]
            if x.chunk != c.chunk or not scope_only(x):
                break
            run = own[k] + run
        if not run:
            before = [own[k] for k in range(i) if clauses[k].chunk == c.chunk and own[k]]
            after = [
                own[k]
                for k in range(i + 1, len(clauses))
                if c.cues.intents and clauses[k].chunk == c.chunk and scope_only(clauses[k])
            ]
            run = before[-1] if before else (after[0] if after else [])
        c.refs = list(run)


def _contrast_keeps(clauses: list[_Clause]) -> None:
    """A chunk with a scope and nothing else after a chunk with an intent keeps the old
    level there: "way too fast, except in the kitchen"."""
    chunks = sorted({c.chunk for c in clauses})
    for k in chunks[1:]:
        members = [c for c in clauses if c.chunk == k]
        if any(c.cues.intents or c.cues.positive or c.cues.negative for c in members):
            continue
        scoped = [c for c in members if any(r.kind not in ("global", "rest") for r in c.refs)]
        prev = [i for c in clauses if c.chunk == k - 1 for i in c.cues.intents if i.direction != 0]
        if not scoped or not prev:
            continue
        target = scoped[0]
        target.cues.intents = [
            Intent(
                i.family,
                0,
                0,
                "keep",
                "(contrast) " + " ".join(target.words[:6]),
                0,
                0,
                params=i.params,
            )
            for i in prev
        ]


def _inferred(c: _Clause, sem: Semantics) -> list[Intent]:
    """Discomfort with no parameter named: the OT reading of it, towards safety.

    A startle asks for warnings and calmer motion; fear asks for slower motion, and for
    more room when it is about nearness.
    """
    strength = 2 if c.cues.strong_affect else 1
    near = any(
        r.kind == "near" or (r.kind == "concept" and r.key[0] in ("approach", "place"))
        for r in c.refs
    )
    near |= bool({"close", "near", "closer"} & set(c.words))
    wanted: list[tuple[str, int]] = [("speed", -1)]
    if c.cues.startle:
        wanted.append(("notification", +1))
    if near:
        wanted.append(("distance", +1))
    cue = ", ".join(c.cues.affect_words[:3])
    out = []
    for family, direction in wanted:
        if family not in sem.families:
            continue
        intent = Intent(
            family, direction, strength, "inferred", cue, 0, 0, hedged=c.cues.hedges > 0
        )
        out.append(_attach(intent, c.words, sem) if sem.params else intent)
    return out


__all__ = ["Analysis", "Claim", "Statement", "analyse"]
