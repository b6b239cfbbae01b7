"""`stretch-pref bag info|play|replay-policy|recover BAG`: debugging from recordings.

- info: duration, topics, types, counts, QoS, plus requests, candidates, judge scores,
  the deployed policy or the review flag, LLM calls and tokens, errors (--json too).
- play: republish into a live graph with the original timing scaled by --rate, latched
  topics with their recorded QoS, optionally /clock. Ctrl-C stops cleanly.
- replay-policy: the recorded task states through another policy set, offline; where and
  how its decisions differ from the recorded interaction parameters. Exit 0 when none
  differ, 1 when some do (like diff).
- rerun: the recorded personalization again, from the recorded context and LLM calls:
  exit 0 when the same policy comes out byte for byte, 1 when not; --model M runs the
  context on another model instead, to compare.
- recover: make a bag whose recorder was killed readable again.
"""

from __future__ import annotations

import argparse
import json
import sys


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bag", help="inspect, replay and recover recorded bags")
    bag_sub = p.add_subparsers(dest="bag_command", required=True, parser_class=type(p))

    info = bag_sub.add_parser("info", help="what a bag holds (like ros2 bag info, and more)")
    info.add_argument("bag", help="bag directory (metadata.yaml + .mcap)")
    info.add_argument("--json", action="store_true", help="print the summary as JSON")
    info.set_defaults(func=run_info)

    summ = bag_sub.add_parser(
        "summary", help="the run summary: decision, deployed trees, per-phase levels and physics"
    )
    summ.add_argument("bag", help="bag directory (metadata.yaml + .mcap)")
    summ.add_argument("--json", action="store_true", help="print the summary as JSON")
    summ.set_defaults(func=run_summary)

    play = bag_sub.add_parser("play", help="republish a bag into a live graph")
    play.add_argument("bag", help="bag directory")
    play.add_argument("--rate", type=_positive, default=1.0, help="time scale (2 = twice as fast)")
    play.add_argument("--topics", nargs="+", metavar="TOPIC", help="only these topics")
    play.add_argument(
        "--start", type=_non_negative, default=0.0, help="seconds into the bag to start at"
    )
    play.add_argument("--loop", action="store_true", help="start again at the end, until Ctrl-C")
    play.add_argument(
        "--clock",
        nargs="?",
        type=_positive,
        const=100.0,
        default=None,
        metavar="HZ",
        help="publish the playback time on /clock (default 100 Hz); the recorded /clock is then not replayed",
    )
    play.add_argument(
        "--delay",
        type=_non_negative,
        default=1.0,
        help="seconds between creating the publishers and the first message (discovery)",
    )
    play.add_argument(
        "--wait-subscribers",
        type=int,
        default=0,
        metavar="N",
        help="after --delay, wait (up to 30 s) until every played topic has N subscribers",
    )
    play.set_defaults(func=run_play)

    rp = bag_sub.add_parser(
        "replay-policy", help="the recorded task states through another policy (offline)"
    )
    rp.add_argument("bag", help="bag directory")
    rp.add_argument("--policy", required=True, help="policy set JSON/YAML or a personalize output")
    rp.add_argument("--json", action="store_true", help="print the comparison as JSON")
    rp.add_argument(
        "--include-fallback",
        action="store_true",
        help="also compare states the recording answered with the safe levels (no policy)",
    )
    rp.set_defaults(func=run_replay_policy)

    rr = bag_sub.add_parser(
        "rerun", help="re-run a recorded personalization (recorded LLM calls, or --model)"
    )
    rr.add_argument("bag", help="bag directory")
    rr.add_argument("--request", help="request_id to re-run (default: the last recorded)")
    rr.add_argument("--model", help="run the context on this model instead of replaying")
    rr.add_argument("--judge-model", help="LLM judge for the rerun (default: the checker)")
    rr.add_argument("--out", help="also write the rerun's result (JSON) here")
    rr.add_argument("--json", action="store_true", help="print the comparison as JSON")
    rr.set_defaults(func=run_rerun)

    rec = bag_sub.add_parser("recover", help="make a bag whose recorder was killed readable")
    rec.add_argument("bag", help="bag directory")
    rec.add_argument("--out", help="write the recovered bag here instead of repairing in place")
    rec.add_argument("--json", action="store_true", help="print what was recovered as JSON")
    rec.set_defaults(func=run_recover)


def _positive(text: str) -> float:
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number")
    return value


def _non_negative(text: str) -> float:
    value = _number(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number >= 0")
    return value


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def run_info(args: argparse.Namespace) -> int:
    from stretch_pref.bags import format_info, open_bag, summarize

    with open_bag(args.bag) as bag:
        info = summarize(bag)
    print(json.dumps(info, indent=2) if args.json else format_info(info))
    return 0


def run_summary(args: argparse.Namespace) -> int:
    from stretch_pref.bags import open_bag
    from stretch_pref.bags.summary import format_summary, summary

    with open_bag(args.bag) as bag:
        text = (
            json.dumps(summary(bag, args.bag), indent=2)
            if args.json
            else format_summary(bag, args.bag)
        )
    print(text)
    return 0


def run_recover(args: argparse.Namespace) -> int:
    from pathlib import Path

    from stretch_pref.bags import needs_recovery, recover

    if args.out is None and not needs_recovery(Path(args.bag)) and Path(args.bag).is_dir():
        if args.json:
            print(json.dumps({"output": args.bag, "complete": True, "recovered": False}))
        else:
            print(f"{args.bag}: complete already, nothing to recover")
        return 0
    result = recover(args.bag, args.out)
    if args.json:
        print(json.dumps(result.as_dict(), indent=2))
    else:
        lost = "nothing lost" if result.complete else f"{result.lost_bytes} trailing bytes lost"
        print(
            f"recovered {result.messages} messages on {len(result.topics)} topics into "
            f"{result.output} ({lost})"
        )
        for note in result.skipped:
            print(f"skipped {note}", file=sys.stderr)
    return 0


def run_play(args: argparse.Namespace) -> int:
    from stretch_pref.nodes.bag_player import play

    return play(
        args.bag,
        rate=args.rate,
        topics=args.topics,
        start_s=args.start,
        loop=args.loop,
        clock_hz=args.clock,
        delay_s=args.delay,
        wait_subscribers=args.wait_subscribers,
    )


def run_replay_policy(args: argparse.Namespace) -> int:
    from stretch_pref.bags import open_bag
    from stretch_pref.bags.replay_policy import compare, format_comparison
    from stretch_pref.fileio import load_policy_file_with_status
    from stretch_pref.policy.engine import CompiledPolicy

    policy, vocab, status = load_policy_file_with_status(args.policy)
    compiled = CompiledPolicy(policy, vocab, require_perfect=False)
    if status == "review_required":
        print("warning: this policy was flagged for human review, not deployed", file=sys.stderr)
    if not compiled.score.perfect:
        print(
            f"warning: structural score {compiled.score.total}/{compiled.score.max}: "
            "the executor would refuse this policy; comparing its trees anyway",
            file=sys.stderr,
        )
    with open_bag(args.bag) as bag:
        result = compare(bag, compiled, include_fallback=args.include_fallback)
    print(json.dumps(result, indent=2) if args.json else format_comparison(result))
    return 1 if result["differing_states"] else 0


def run_rerun(args: argparse.Namespace) -> int:
    from pathlib import Path

    from stretch_pref.bags import open_bag
    from stretch_pref.bags.rerun import format_rerun, recorded_run, rerun

    with open_bag(args.bag) as bag:
        recorded = recorded_run(bag, args.request)
    report, result = rerun(recorded, model=args.model, judge_model=args.judge_model)
    if args.out:
        Path(args.out).write_text(result.model_dump_json(indent=2) + "\n", encoding="utf-8")
    print(json.dumps(report, indent=2) if args.json else format_rerun(report))
    return 0 if report["reproduced"] else 1
