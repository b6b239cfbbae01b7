"""Real-time factor of the whole meal-preparation task on the simulated Stretch 3.

Runs the task as fast as possible (no rendering, no ROS) and prints, per run and overall:
simulated seconds, wall seconds, the real-time factor (target >= 20x), physics steps per
second, and how the wall time splits between MuJoCo stepping and the Python around it
(controller, observer, policy). Also the bare physics rate of the idle scene. Figures only:
nothing is asserted.

Run: .venv/bin/python bench/bench_sim.py [--runs 3] [--speed medium] [--scene front]
"""

from __future__ import annotations

import argparse
import time

import mujoco

from stretch_pref.sim.runner import Runner
from stretch_pref.sim.world import World


def bare_physics(scene: str, steps: int = 20_000) -> float:
    """Physics steps per second of the idle scene (objects asleep, robot stowed)."""
    world = World(scene)
    m, d = world.model, world.data
    mujoco.mj_step(m, d, nstep=500)
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=steps)
    return steps / (time.perf_counter() - t0)


def one_run(scene: str, obj: str, levels: dict[str, str]) -> dict[str, float]:
    runner = Runner(scene, object_name=obj)
    world = runner.world
    step_wall = 0.0
    original = world.step

    def timed_step() -> None:
        nonlocal step_wall
        t = time.perf_counter()
        original()
        step_wall += time.perf_counter() - t

    world.step = timed_step  # type: ignore[method-assign]
    t0 = time.perf_counter()
    while not runner.task.done:
        runner.step(lambda s: levels)
    wall = time.perf_counter() - t0
    result = runner.finish(wall)
    return {
        "sim": result.sim_time_s,
        "wall": wall,
        "steps": float(result.physics_steps),
        "physics": step_wall,
        "completed": float(result.completed),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--speed", default="medium", choices=("low", "medium", "high"))
    ap.add_argument("--scene", default="front")
    args = ap.parse_args()
    levels = {
        "movement_speed": args.speed,
        "standoff_distance": "medium",
        "notification_frequency": "high",
    }
    World(args.scene)  # compile once before timing
    print(f"idle physics: {bare_physics(args.scene):,.0f} steps/s")
    objects = ("cup", "plate", "bowl")
    total = {"sim": 0.0, "wall": 0.0, "steps": 0.0, "physics": 0.0}
    for i in range(args.runs):
        obj = objects[i % 3]
        r = one_run(args.scene, obj, levels)
        for k in total:
            total[k] += r[k]
        print(
            f"run {i + 1} ({args.scene}, {obj}, speed {args.speed}): sim {r['sim']:.1f} s, "
            f"wall {r['wall']:.2f} s, real-time factor {r['sim'] / r['wall']:.1f}x, "
            f"{r['steps'] / r['wall']:,.0f} steps/s, completed={bool(r['completed'])}"
        )
    print(
        f"overall: real-time factor {total['sim'] / total['wall']:.1f}x (target >= 20x), "
        f"{total['steps'] / total['wall']:,.0f} physics steps/s in the loop; "
        f"MuJoCo stepping {100 * total['physics'] / total['wall']:.0f}% of the wall time, "
        f"controller/observer/policy {100 * (1 - total['physics'] / total['wall']):.0f}%"
    )


if __name__ == "__main__":
    main()
