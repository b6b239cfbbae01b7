"""`stretch-pref personalize CONTEXT --out POLICY`: the whole pipeline in one process.

Exit 0: a perfect policy set was deployed (written to POLICY). Exit 3: no candidate was
perfect, flagged for human review (POLICY is still written, with status
"review_required", the best draft and the reasons). Exit 2: bad input (the context, the
settings, credentials or model name, a replay trace that does not fit), one line on stderr.
A progress line is drawn on stderr only when stderr is a terminal; a summary is printed
at the end.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any, TextIO

EXIT_DEPLOYED, EXIT_BAD_INPUT, EXIT_REVIEW = 0, 2, 3


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be at least 1")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{value} must be positive")
    return value


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "personalize",
        help="turn a context (background, task, feedback) into a checked policy set",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    p.add_argument("context", help="context JSON/YAML: user_id, background, feedback, ...")
    p.add_argument("--out", required=True, help="where to write the result (JSON)")
    p.add_argument(
        "--model",
        help="litellm model string for reasoning and mapping (default: the offline backend, "
        "not an LLM); local/smollm2 or local/PATH.gguf runs a GGUF model in-process",
    )
    p.add_argument("--judge-model", help="litellm model string of an LLM judge (default: none)")
    p.add_argument("--api-base", help="base URL of an OpenAI-compatible server for --model")
    p.add_argument("--judge-api-base", help="base URL of an OpenAI-compatible server for the judge")
    p.add_argument(
        "-n",
        "--candidates",
        type=_positive_int,
        help="candidates N (default: the context's n_candidates, else 10)",
    )
    p.add_argument(
        "--window",
        type=_positive_int,
        help="most candidates in flight at once (default: all N; fewer saves calls when an "
        "early candidate is perfect)",
    )
    p.add_argument(
        "--concurrency", type=_positive_int, default=16, help="most LLM calls in flight (16)"
    )
    p.add_argument(
        "--timeout", type=_positive_float, default=120.0, help="seconds per LLM call (120)"
    )
    p.add_argument("--retries", type=int, default=3, help="transport retries per call (3)")
    p.add_argument("--reasks", type=int, default=2, help="re-asks per call on a bad reply (2)")
    p.add_argument("--seed", type=int, help="base seed (candidate i uses seed + i)")
    p.add_argument("--temperature", type=float, help="sampling temperature for the models")
    p.add_argument("--no-early-stop", action="store_true", help="run every candidate to the end")
    p.add_argument("--replay", help="re-run from recorded LLM calls (a JSONL trace); no new call")
    p.add_argument("--trace-out", help="write every LLM call as JSONL (for audit and --replay)")
    p.add_argument("--prompts-dir", help="prompt templates (default: the repository's prompts/)")
    p.add_argument("--request-id", help="request id (default: the context's, or a new one)")
    p.add_argument("--quiet", action="store_true", help="no summary")
    p.set_defaults(func=run)


class Progress:
    """One status line on a terminal: where each candidate is in its chain."""

    def __init__(self, stream: TextIO, n: int) -> None:
        self.stream = stream
        self.n = n
        self.where: dict[int, str] = {}
        self.done: dict[int, str] = {}
        self.last = 0.0

    def __call__(self, event: Any) -> None:
        c = event.candidate
        if event.kind == "phase" and c is not None:
            self.where[c] = f"phase {event.index + 1}/{event.count} {event.phase}"
        elif event.kind == "mapping" and c is not None:
            self.where[c] = "mapping"
        elif event.kind == "judge" and c is not None:
            self.where[c] = f"judge ({event.detail})"
        elif event.kind == "candidate" and c is not None:
            self.where.pop(c, None)
            self.done[c] = event.detail
        elif event.kind == "early_stop":
            self.where.clear()
        now = time.monotonic()
        if now - self.last < 0.02 and event.kind not in ("candidate", "early_stop"):
            return
        self.last = now
        groups = Counter(self.where.values()).most_common()
        running = ", ".join(f"{count}x {where}" for where, count in groups[:2])
        more = f" (+{len(groups) - 2} more)" if len(groups) > 2 else ""
        perfect = sum(1 for d in self.done.values() if "perfect" in d)
        line = f"judged {len(self.done)}/{self.n}, {perfect} perfect" + (
            f" | running: {running}{more}" if running else ""
        )
        self.stream.write("\r\x1b[K" + line[:200])
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\r\x1b[K")
        self.stream.flush()


def summary(prun: Any, out: Path) -> str:
    r = prun.result
    sel = r.selection
    tokens = r.usage.prompt_tokens + r.usage.completion_tokens
    lines = []
    if r.status == "deployed":
        lines.append(f"deployed candidate {sel.selected}: S = {sel.score}/{sel.max} (perfect)")
    else:
        best = (
            f"best candidate {sel.selected}: S = {sel.score}/{sel.max}"
            if sel.selected is not None
            else "no candidate was produced"
        )
        lines.append(f"REVIEW REQUIRED, nothing deployed; {best}")
        lines.extend(f"  - {reason}" for reason in sel.reasons[:6])
    judged = sum(1 for c in sel.candidates if c.total is not None)
    lines.append(
        f"candidates: {judged}/{sel.n_requested} judged"
        + (f", {len(prun.cancelled)} cancelled by early stop" if prun.cancelled else "")
    )
    offline_only = r.usage.backends == ["offline"]
    what = "calls to the offline backend (not an LLM)" if offline_only else "LLM calls"
    lines.append(
        f"{what}: {r.usage.calls} ({', '.join(r.usage.backends) or 'none'}), "
        f"tokens: {tokens} ({r.usage.prompt_tokens} prompt + {r.usage.completion_tokens} "
        f"completion)" + (f", calls saved: {prun.calls_saved}" if prun.calls_saved else "")
    )
    lines.append(f"generator: {r.generator}")
    lines.append(f"wall time: {r.wall_time_s:.2f} s; wrote {out}")
    return "\n".join(lines)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        from stretch_pref.errors import InputError

        raise InputError(f"{path}: cannot write ({exc.strerror or exc})") from exc


def run(args: argparse.Namespace) -> int:
    import asyncio

    from stretch_pref.errors import InputError
    from stretch_pref.fileio import load_context

    context = load_context(args.context)
    out = Path(args.out)
    if out.is_dir():
        raise InputError(f"{out}: is a directory; --out needs a file path")
    if not out.parent.exists():
        raise InputError(f"{out.parent}: no such directory for --out")
    if args.retries < 0 or args.reasks < 0:
        raise InputError("--retries and --reasks cannot be negative")

    from stretch_pref.contracts import LLMCallTrace
    from stretch_pref.llm.errors import LLMCallError
    from stretch_pref.llm.replay import write_traces
    from stretch_pref.pipeline.personalize import personalize
    from stretch_pref.pipeline.settings import Settings

    traces: list[LLMCallTrace] = []
    n = args.candidates or context.n_candidates or 10
    progress = Progress(sys.stderr, n) if sys.stderr.isatty() else None
    settings = Settings(
        model=args.model,
        judge_model=args.judge_model,
        api_base=args.api_base,
        judge_api_base=args.judge_api_base,
        n_candidates=n,
        candidate_window=args.window,
        max_concurrency=args.concurrency,
        early_stop=not args.no_early_stop,
        timeout_s=args.timeout,
        max_retries=args.retries,
        max_reasks=args.reasks,
        temperature=args.temperature,
        seed=args.seed,
        request_id=args.request_id,
        prompts_dir=args.prompts_dir,
        replay=args.replay,
        on_trace=traces.append,
        on_event=progress,
    )
    try:
        prun = asyncio.run(personalize(context, settings))
    except LLMCallError as exc:
        # Only fatal errors reach here (credentials, model name, replay mismatch): every
        # candidate would fail the same way, so it is bad input, not a review case.
        raise InputError(str(exc)) from None
    finally:
        if progress is not None:
            progress.close()
        if args.trace_out:
            _write_trace_file(Path(args.trace_out), traces, write_traces)
    _write_atomic(out, prun.result.model_dump_json(indent=2) + "\n")
    if not args.quiet:
        print(summary(prun, out))
    return EXIT_DEPLOYED if prun.result.status == "deployed" else EXIT_REVIEW


def _write_trace_file(path: Path, traces: list[Any], writer: Any) -> None:
    try:
        writer(path, traces)
    except OSError as exc:
        print(f"stretch-pref personalize: cannot write {path}: {exc.strerror}", file=sys.stderr)
