"""The structural checker against injected faults, as the paper's judge study (Fig. 7).

The paper's LLM judge scored 360 perturbed policies (all combinations of injected
violations across c1, c2, c3) with 96.94 % accuracy, MAE 0.0306. This injects every
combination of 0..4 violations per criterion (125) into each tree of several valid base
policies and compares the checker's per-criterion scores with the injected targets.

Run: .venv/bin/python bench/bench_checker.py [--bases N] [--seed S]
"""

from __future__ import annotations

import argparse
import itertools
import random
import time
from pathlib import Path

from stretch_pref.contracts.judgement import score_for
from stretch_pref.defaults import default_vocabulary
from stretch_pref.policy.checker import check
from stretch_pref.policy.generate import random_policy
from stretch_pref.policy.perturb import inject

REPO = Path(__file__).resolve().parents[1]


def base_policies(n: int, rng: random.Random) -> list[tuple[str, dict]]:
    """Hand-made example policies (if any are on disk) and seeded random valid ones."""
    vocab = default_vocabulary()
    out: list[tuple[str, dict]] = []
    for path in sorted((REPO / "examples" / "policies").glob("*.json")):
        import json

        data = json.loads(path.read_text())
        if check(data, vocab).perfect:
            out.append((path.name, data))
    while len(out) < n:
        out.append((f"random-{len(out)}", random_policy(vocab, rng, max_depth=3)))
    return out[:n]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bases", type=int, default=4, help="valid base policies (default 4)")
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args()
    vocab = default_vocabulary()
    rng = random.Random(args.seed)
    hits = {c: 0 for c in ("c1", "c2", "c3")}
    abs_err = {c: 0 for c in ("c1", "c2", "c3")}
    n_policies = 0
    t0 = time.perf_counter()
    check_time = 0.0
    for _name, base in base_policies(args.bases, rng):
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
    print(
        f"perturbed policies: {n_policies} ({args.bases} base policies x 3 trees x 125 combinations)"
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
