"""The structural checker against injected faults, as the paper's judge study (Fig. 7).

The paper's LLM judge scored 360 perturbed policies (all combinations of injected
violations across c1, c2, c3) with 96.94 % accuracy, MAE 0.0306. This injects every
combination of 0..4 violations per criterion (125) into each tree of the example
participants' deployed policies (examples/policies/, made by the offline pipeline) and of
a few random valid policies, and compares the checker's per-criterion scores with the
injected targets. The generator never calls the checker: the targets are independent.

Run: .venv/bin/python bench/bench_checker.py [--random N] [--seed S]
"""

from __future__ import annotations

import argparse
import itertools
import json
import random
import time
from pathlib import Path

from stretch_pref.contracts.judgement import score_for
from stretch_pref.defaults import default_vocabulary
from stretch_pref.policy.checker import check
from stretch_pref.policy.generate import random_policy
from stretch_pref.policy.perturb import inject

REPO = Path(__file__).resolve().parents[1]


def base_policies(n_random: int, rng: random.Random) -> list[tuple[str, dict]]:
    """The example participants' policies and ``n_random`` seeded random valid ones."""
    vocab = default_vocabulary()
    out: list[tuple[str, dict]] = []
    for path in sorted((REPO / "examples" / "policies").glob("*.json")):
        data = json.loads(path.read_text())
        if check(data, vocab).perfect:
            out.append((path.name, data))
    for i in range(n_random):
        out.append((f"random-{i}", random_policy(vocab, rng, max_depth=3)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, default=4, help="random valid base policies (default 4)")
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args()
    vocab = default_vocabulary()
    rng = random.Random(args.seed)
    hits = {c: 0 for c in ("c1", "c2", "c3")}
    abs_err = {c: 0 for c in ("c1", "c2", "c3")}
    n_policies = 0
    t0 = time.perf_counter()
    check_time = 0.0
    bases = base_policies(args.random, rng)
    for _name, base in bases:
        for index, param in enumerate(vocab.parameters):
            for k in itertools.product(range(5), repeat=3):
                target = dict(zip(("c1", "c2", "c3"), k, strict=True))
                policy = {"trees": [dict(t) for t in base["trees"]]}
                policy["trees"][index] = {
                    "parameter": param.name,
                    "root": inject(base["trees"][index]["root"], param, vocab, target, rng),
                }
                c0 = time.perf_counter()
                score = check(policy, vocab)
                check_time += time.perf_counter() - c0
                n_policies += 1
                tree = score.tree(param.name)
                for c in ("c1", "c2", "c3"):
                    got, want = tree.criterion(c).score, score_for(target[c])
                    hits[c] += got == want
                    abs_err[c] += abs(got - want)
                others_ok = all(t.total == 15 for t in score.trees if t.parameter != param.name)
                assert others_ok, "an untouched tree lost points"
    total = 3 * n_policies
    accuracy = 100.0 * sum(hits.values()) / total
    mae = sum(abs_err.values()) / total
    examples = sum(1 for name, _ in bases if not name.startswith("random-"))
    print(
        f"perturbed policies: {n_policies} ({examples} example + {args.random} random base policies"
        " x 3 trees x 125 combinations)"
    )
    for c in ("c1", "c2", "c3"):
        print(
            f"  {c}: accuracy {100.0 * hits[c] / n_policies:6.2f} %  MAE {abs_err[c] / n_policies:.4f}"
        )
    print(
        f"checker accuracy: {accuracy:.2f} %   MAE: {mae:.4f}   (paper's LLM judge: 96.94 %, MAE 0.0306)"
    )
    print(
        f"mean check time per policy: {1e6 * check_time / n_policies:.0f} us; total run {time.perf_counter() - t0:.1f} s"
    )


if __name__ == "__main__":
    main()
