"""Recorder throughput without loss: 2 KB JSON messages from a real publisher process into
the real recorder process, at rising rates; then the bag writer alone, offline.

Prints, per target rate: messages sent, recorded, lost, the rate the publisher achieved
and the rate the recorder logged. Asserts nothing about time (DEVELOPING.md).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PUBLISH = REPO / "tests" / "bags" / "publish.py"
DOMAIN = "79"  # outside the tests' 80-89, so a benchmark never meets a test graph
SIZE = 2000  # padding: each message is ~2 KB of JSON
RATES = (500, 1000, 2000, 4000, 8000)
SECONDS = 3.0


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env.update(
        ROS_DOMAIN_ID=DOMAIN, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1"
    )
    return env


def live(rate: int, tmp: Path) -> dict[str, float]:
    from stretch_pref.bags import open_bag

    bag = tmp / f"rate{rate}"
    log = (tmp / f"rec{rate}.log").open("wb")
    rec = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "stretch_pref.nodes.recorder",
            "--ros-args",
            "-p",
            f"output:={bag}",
            "-p",
            "topics:=[/stretch/task_state]",
        ],
        stdout=log,
        stderr=subprocess.STDOUT,
        env=_env(),
    )
    try:
        count = int(rate * SECONDS)
        pub = subprocess.run(
            [
                sys.executable,
                str(PUBLISH),
                "--count",
                str(count),
                "--rate",
                str(rate),
                "--size",
                str(SIZE),
                "--latched",
                "0",
                "--topics",
                "/stretch/task_state",
            ],
            capture_output=True,
            text=True,
            env=_env(),
            timeout=120,
            check=True,
        )
        summary = json.loads(pub.stdout.strip().splitlines()[-1])
        time.sleep(0.5)
    finally:
        os.kill(rec.pid, signal.SIGINT)
        rec.wait(30)
        log.close()
    with open_bag(bag) as b:
        stamps = [m.log_ns for m in b.messages(["/stretch/task_state"])]
    recorded = len(stamps)
    span = (stamps[-1] - stamps[0]) / 1e9 if recorded > 1 else 0.0
    return {
        "target": rate,
        "sent": count,
        "recorded": recorded,
        "lost": count - recorded,
        "sent_per_s": count / summary["elapsed_s"],
        "recorded_per_s": recorded / span if span else 0.0,
    }


def offline(tmp: Path, n: int = 100_000) -> float:
    from stretch_pref.bags import BagWriter
    from stretch_pref.bags.cdr import encode_string

    data = encode_string(json.dumps({"seq": 0, "pad": "x" * SIZE}))
    t0 = time.perf_counter()
    with BagWriter(tmp / "offline") as w:
        w.add_topic("/stretch/task_state", "std_msgs/msg/String")
        for i in range(n):
            w.write("/stretch/task_state", i, data)
    return n / (time.perf_counter() - t0)


def main() -> int:
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        print(f"recorder, live: {SIZE} B JSON on /stretch/task_state for {SECONDS:.0f} s per rate")
        print(
            f"{'target/s':>9} {'sent':>7} {'recorded':>9} {'lost':>5} {'sent/s':>8} {'logged/s':>9}"
        )
        for rate in RATES:
            r = live(rate, tmp)
            print(
                f"{r['target']:>9} {r['sent']:>7} {r['recorded']:>9} {r['lost']:>5} "
                f"{r['sent_per_s']:>8.0f} {r['recorded_per_s']:>9.0f}",
                flush=True,
            )
        print(f"bag writer, offline: {offline(tmp):,.0f} messages/s of {SIZE} B")
    return 0


if __name__ == "__main__":
    sys.exit(main())
