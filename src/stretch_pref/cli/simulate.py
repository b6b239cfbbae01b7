"""`stretch-pref simulate --policy POLICY --out RESULT.json [--render DIR]`: the whole task in
MuJoCo without ROS, the policy deciding the levels at every observation.

RESULT.json: "phases" (in task order: phase, duration_s, max_base_speed, max_arm_speed,
min_distance_to_user, notifications, levels with seconds in force), "completed",
"object_placed", "collisions", "sim_time_s", "wall_time_s", all measured from the physics.
Exit 0 when the task completed, 1 when it did not (RESULT.json says why it stopped short
only through its numbers; stderr names the reason), 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from stretch_pref.errors import InputError


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("simulate", help="run the meal-preparation task on the simulated Stretch 3")
    p.add_argument("--policy", required=True, help="policy set JSON/YAML or a personalize output")
    p.add_argument("--out", required=True, help="where to write RESULT.json")
    p.add_argument("--render", metavar="DIR", help="write a PNG snapshot at each phase start")
    p.add_argument(
        "--scene", default="front", help="front, left, right (approach side) or a scene file"
    )
    p.add_argument("--object", default="cup", choices=("cup", "plate", "bowl"))
    p.add_argument(
        "--observe-hz", type=float, default=10.0, help="task-state and policy rate (default 10)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # The GL backend is chosen when mujoco is first imported: offscreen EGL, on CPU too.
    os.environ.setdefault("MUJOCO_GL", "egl")
    from stretch_pref.fileio import load_policy_file_with_status
    from stretch_pref.policy.checker import NotDeployable
    from stretch_pref.policy.engine import CompiledPolicy
    from stretch_pref.sim.runner import run_task
    from stretch_pref.sim.scene import scene_config
    from stretch_pref.sim.task import TaskFailed

    if not 0.5 <= args.observe_hz <= 100.0:
        raise InputError(f"--observe-hz {args.observe_hz} is outside 0.5..100")
    out = Path(args.out)
    if out.is_dir():
        raise InputError(f"--out {out} is a directory")
    policy, vocab, status = load_policy_file_with_status(args.policy)
    try:
        compiled = CompiledPolicy(policy, vocab)
    except NotDeployable as exc:
        raise InputError(f"{args.policy}: {exc}") from None
    if status == "review_required":
        print("warning: this policy was flagged for human review, not deployed", file=sys.stderr)
    scene = scene_config(args.scene)
    try:
        result = run_task(
            compiled,
            scene,
            object_name=args.object,
            observe_hz=args.observe_hz,
            snapshots=bool(args.render),
        )
    except TaskFailed as exc:
        raise InputError(str(exc)) from None
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(result.to_json(), indent=2) + "\n", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot write {out}: {exc.strerror or exc}") from None
    code = 0 if result.completed else 1
    if result.failure:
        print(f"stretch-pref simulate: task stopped: {result.failure}", file=sys.stderr)
    if args.render:
        from stretch_pref.sim.render import RenderUnavailable, render_snapshots

        try:
            assert result.world is not None
            paths = render_snapshots(result.world, result.snapshots, args.render)
        except RenderUnavailable as exc:
            print(f"stretch-pref simulate: {exc}", file=sys.stderr)
            return 1
        except OSError as exc:
            raise InputError(f"cannot write to {args.render}: {exc.strerror or exc}") from None
        print(f"wrote {len(paths)} snapshots to {args.render}", file=sys.stderr)
    return code
