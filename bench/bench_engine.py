"""Decision-tree engine speed: microseconds per decision (all parameters for one state).

Run: .venv/bin/python bench/bench_engine.py
"""

from __future__ import annotations

import random
import time

from stretch_pref.contracts import PolicySet
from stretch_pref.defaults import default_vocabulary
from stretch_pref.policy.engine import CompiledPolicy
from stretch_pref.policy.generate import random_policy


def main() -> None:
    vocab = default_vocabulary()
    rng = random.Random(7)
    engine = CompiledPolicy(PolicySet.model_validate(random_policy(vocab, rng, max_depth=6)), vocab)
    states = [
        {
            "task_phase": rng.choice(vocab.variable_map()["task_phase"].values),
            "carrying_object": rng.random() < 0.5,
            "object_name": rng.choice(["none", "plate", "cup", "bowl", "utensils"]),
            "approaching_user": rng.random() < 0.5,
            "user_side": rng.choice(["front", "left", "right", "behind"]),
            "distance_to_user_m": rng.uniform(0, 6),
            "arm_extended": rng.random() < 0.5,
            "base_moving": rng.random() < 0.5,
            "in_user_view": rng.random() < 0.5,
        }
        for _ in range(1000)
    ]
    for name, fn in (
        ("evaluate (tuples)", engine.evaluate),
        ("decide (pydantic models)", engine.decide),
    ):
        reps = 20 if fn is engine.evaluate else 3
        t0 = time.perf_counter()
        for _ in range(reps):
            for s in states:
                fn(s)
        us = 1e6 * (time.perf_counter() - t0) / (reps * len(states))
        print(f"{name:<26} {us:7.1f} us per decision of {len(vocab.parameters)} trees")


if __name__ == "__main__":
    main()
