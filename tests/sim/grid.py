"""The 27 combinations of levels, each run once (in worker processes) and summarised.

Each (speed, standoff) pair gets one approach side and one object, so the nine pairs cover
every side with every object, and the three notification levels of a pair differ in nothing
else: their notification counts can be compared directly.
"""

from __future__ import annotations

import itertools
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

LEVELS = ("low", "medium", "high")
SIDES = ("front", "left", "right")
OBJECTS = ("cup", "plate", "bowl")


def combos() -> list[dict[str, str]]:
    out = []
    for i, (speed, standoff) in enumerate(itertools.product(LEVELS, LEVELS)):
        for notify in LEVELS:
            out.append(
                {
                    "movement_speed": speed,
                    "standoff_distance": standoff,
                    "notification_frequency": notify,
                    "side": SIDES[i % 3],
                    "object": OBJECTS[(i // 3) % 3],
                }
            )
    return out


def combo_id(c: dict[str, str]) -> str:
    return (
        f"speed={c['movement_speed']}-standoff={c['standoff_distance']}-"
        f"notify={c['notification_frequency']}-{c['side']}-{c['object']}"
    )


def run_combo(c: dict[str, str]) -> dict[str, Any]:
    """One full task run with constant levels, summarised in plain data (picklable)."""
    from stretch_pref.sim.runner import Runner

    levels = {k: c[k] for k in ("movement_speed", "standoff_distance", "notification_frequency")}
    runner = Runner(c["side"], object_name=c["object"])
    t0 = time.perf_counter()
    place_state = None
    while not runner.task.done:
        state = runner.step(lambda s: levels)
        if state is not None and place_state is None and runner.task.phase == "place_object":
            place_state = state.state
    result = runner.finish(time.perf_counter() - t0)
    return {
        "combo": c,
        "json": result.to_json(),
        "failure": result.failure,
        "robot_contacts": result.robot_contacts,
        "object_contacts": result.object_contacts,
        "warnings": result.warnings,
        "near_user": max(p.max_base_speed_near_user for p in result.phases),
        "lift": max(p.max_lift_speed for p in result.phases),
        "extension": max(p.max_extension_speed for p in result.phases),
        "reasons": [n.reason for n in result.notifications],
        "place_state": place_state,
        "steps": result.physics_steps,
    }


def run_all() -> list[dict[str, Any]]:
    """All 27, on as many worker processes as there are cores (two on CI).

    Spawned, not forked: earlier tests in the same pytest process may have left DDS threads
    running, and a fork of a threaded process can deadlock.
    """
    workers = max(1, min(2, os.cpu_count() or 1))
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        return list(pool.map(run_combo, combos()))
