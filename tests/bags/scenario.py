"""A real rclpy process that plays one whole run of the graph, for bag fixtures.

    python scenario.py [--policy POLICY | --context CONTEXT [-n N] [--result-out FILE]]
                       [--rate-hz 20] [--phase-s 0.8]

It stands in for the node graph while a recorder listens: a personalization (feedback,
context, beliefs, two candidates with their LLM calls, judgements, cancel, selection,
deployment, one rejected input), then the meal task: task states through the seven
phases at ``rate-hz``, each answered by interaction parameters from the deployed policy
through the real decision-tree engine, notifications, joint states, odometry and /clock.
Every payload is built from the contract models, so it is what the real nodes publish.
With ``--context`` the personalization is real: the pipeline runs in process on the
offline backend and its context, LLM calls, judgements, selection and deployment are
published (a bag that ``bag rerun`` reproduces); the task then runs that policy.
It prints one JSON line with what it published, per topic.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

import rclpy
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from stretch_pref.contracts import (
    ActiveParameters,
    Because,
    Belief,
    BeliefSet,
    Cancel,
    Candidate,
    CandidateSummary,
    ChatMessage,
    Context,
    Deployment,
    ErrorReport,
    Judgement,
    LLMCallTrace,
    Notification,
    PolicyDraft,
    SelectionResult,
    TaskState,
    Utterance,
)
from stretch_pref.defaults import default_vocabulary
from stretch_pref.fileio import load_policy_file
from stretch_pref.nodes.common import TOPICS, qos_of
from stretch_pref.policy.checker import check
from stretch_pref.policy.engine import CompiledPolicy

HERE = Path(__file__).resolve().parent
REQUEST = "req-sample-1"
SPEED = {"low": 0.10, "medium": 0.20, "high": 0.30}
STANDOFF = {"low": 0.35, "medium": 0.60, "high": 0.90}
FEEDBACK = [
    Utterance(text="It came at me too fast when it brought the cup.", phase="approach_user"),
    Utterance(text="I like to hear what it is going to do before it moves close.", source="text"),
]


class Scenario(Node):
    def __init__(self) -> None:
        super().__init__("scenario")
        self.counts: Counter[str] = Counter()
        types = {"/stretch/joint_states": JointState, "/odom": Odometry, "/clock": Clock}
        self.pubs = {
            t: self.create_publisher(types.get(t, String), t, qos_of(t))
            for t in TOPICS
            if t not in ("/pref/status",)
        }

    def send(self, topic: str, payload: object) -> None:
        dump = getattr(payload, "model_dump_json", None)
        self.pubs[topic].publish(String(data=dump()) if dump else payload)
        self.counts[topic] += 1

    def wait_matched(self, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while any(p.get_subscription_count() < 1 for p in self.pubs.values()):
            if time.monotonic() > deadline:
                raise SystemExit("scenario: no recorder matched")
            time.sleep(0.02)
        time.sleep(0.3)


def personalize_for_real(node: Scenario, context_path: Path, n: int, out: str) -> CompiledPolicy:
    """The real pipeline (offline backend) in process; publish what the graph would."""
    from stretch_pref.fileio import load_context
    from stretch_pref.pipeline.personalize import run_personalization
    from stretch_pref.pipeline.settings import Settings

    context = load_context(context_path).model_copy(update={"request_id": REQUEST})
    traces: list[LLMCallTrace] = []
    result = run_personalization(context, Settings(n_candidates=n, on_trace=traces.append))
    if result.policy is None:
        raise SystemExit(f"scenario: {context_path} was flagged for review; pick another")
    if out:
        Path(out).write_text(result.model_dump_json(indent=2) + "\n", encoding="utf-8")
    for utt in context.feedback:
        node.send("/pref/feedback", utt)
    node.send("/pref/context", context)
    for trace in traces:
        node.send("/pref/llm_calls", trace)
    for judgement in result.judgements:
        node.send("/pref/judgements", judgement)
    node.send("/pref/selection", result.selection)
    winner = next(j for j in result.judgements if j.candidate == result.selection.selected)
    node.send(
        "/pref/policy",
        Deployment(
            request_id=REQUEST,
            user_id=context.user_id,
            candidate=result.selection.selected,
            policy_id=result.policy_id,
            policy=result.policy,
            vocabulary=result.vocabulary,
            score=winner.final,
        ),
    )
    return CompiledPolicy(result.policy, result.vocabulary)


def personalize(node: Scenario, policy_path: Path) -> CompiledPolicy:
    policy, vocab = load_policy_file(policy_path)
    context = Context(
        request_id=REQUEST,
        user_id="P01",
        background={
            "diagnosis": "C5 spinal cord injury",
            "age": 47,
            "mobility_aid": "power wheelchair",
            "input_methods": ["speech"],
            "notes": "Startles at sudden movement near the face.",
        },
        feedback=FEEDBACK,
    )
    for utt in FEEDBACK:
        node.send("/pref/feedback", utt)
    node.send("/pref/context", context)
    flawed = {"trees": [dict(t.model_dump(mode="json")) for t in policy.trees]}
    flawed["trees"][2]["root"]["no"] = None  # a missing branch: one c2 violation
    drafts = [
        PolicyDraft.model_validate(flawed),
        PolicyDraft.model_validate(policy.model_dump(mode="json")),
    ]
    belief = Belief(
        parameter="movement_speed",
        default="medium",
        because=Because(
            text="Startles at sudden movement (Client Factors).",
            domains=["client_factors"],
            quotes=["It came at me too fast"],
        ),
    )
    for i, draft in enumerate(drafts):
        for step, tokens in (("profile", 900), ("belief", 700), ("mapping", 1200)):
            node.send(
                "/pref/llm_calls",
                LLMCallTrace(
                    request_id=REQUEST,
                    step=step,
                    candidate=i,
                    backend="offline",
                    model="offline",
                    messages=[
                        ChatMessage(role="user", content=f"{step} prompt with {FEEDBACK[0].text}")
                    ],
                    response="{}",
                    latency_s=0.05,
                    prompt_tokens=tokens,
                    completion_tokens=tokens // 3,
                    outcome="ok",
                    started_at=time.time(),
                ),
            )
        node.send("/pref/beliefs", BeliefSet(request_id=REQUEST, candidate=i, beliefs=[belief]))
        node.send("/pref/candidates", Candidate(request_id=REQUEST, candidate=i, policy=draft))
        score = check(draft, vocab)
        node.send(
            "/pref/judgements",
            Judgement(request_id=REQUEST, candidate=i, checker=score, final=score),
        )
    node.send(
        "/pref/errors",
        ErrorReport(
            node="feedback_intake",
            source="/pref/feedback",
            kind="invalid_input",
            message="Utterance: text: field required",
            stamp=time.time(),
        ),
    )
    compiled = CompiledPolicy(policy, vocab)
    node.send("/pref/cancel", Cancel(request_id=REQUEST, reason="candidate 1 is perfect"))
    node.send(
        "/pref/selection",
        SelectionResult(
            request_id=REQUEST,
            status="deployed",
            selected=1,
            score=compiled.score.total,
            max=compiled.score.max,
            n_requested=10,
            early_stop=True,
            candidates=[
                CandidateSummary(candidate=0, total=check(drafts[0], vocab).total),
                CandidateSummary(candidate=1, total=compiled.score.total, perfect=True),
            ],
        ),
    )
    node.send(
        "/pref/policy",
        Deployment(
            request_id=REQUEST,
            user_id="P01",
            candidate=1,
            policy_id=compiled.policy_id,
            policy=policy,
            vocabulary=vocab,
            score=compiled.score,
        ),
    )
    return compiled


PHASES = (
    # phase, distance from -> to (m), base moving, carrying from u, approaching
    ("navigate_to_counter", 2.6, 3.6, True, None, False),
    ("grasp_object", 3.6, 3.6, False, 0.5, False),
    ("transport_object", 3.6, 2.0, True, 0.0, False),
    ("approach_user", 2.0, 0.9, True, 0.0, True),
    ("place_object", 0.9, 0.9, False, -0.6, False),
    ("retreat", 0.9, 1.8, True, None, False),
    ("return_home", 1.8, 3.0, True, None, False),
)


def run_task(node: Scenario, policy: CompiledPolicy, rate_hz: float, phase_s: float) -> None:
    seq, sim_t, x = 0, 0.0, 0.0
    per_phase = max(2, round(rate_hz * phase_s))
    node.send(
        "/stretch/notification",
        Notification(stamp=0.0, text="Starting the meal task.", reason="task_start"),
    )
    next_t = time.monotonic()
    for phase, d0, d1, moving, carry, approaching in PHASES:
        for k in range(per_phase):
            u = k / (per_phase - 1)
            carrying = carry is not None and (u >= carry if carry >= 0 else u < -carry)
            dist = d0 + (d1 - d0) * u
            state = {
                "task_phase": phase,
                "carrying_object": carrying,
                "object_name": "cup" if carrying else "none",
                "approaching_user": approaching,
                "user_side": "front" if phase in ("approach_user", "place_object") else "right",
                "distance_to_user_m": round(dist, 3),
                "arm_extended": phase in ("grasp_object", "place_object"),
                "base_moving": moving,
                "in_user_view": dist < 2.5,
            }
            levels = policy.levels(state)
            speed = SPEED[levels["movement_speed"]] if moving else 0.0
            if dist < 1.0:
                speed = min(speed, 0.15)
            ts = TaskState(
                stamp=round(sim_t, 3),
                seq=seq,
                state=state,
                measured={"base_speed_mps": speed, "distance_to_user_m": round(dist, 3)},
            )
            node.send("/stretch/task_state", ts)
            decisions = list(policy.decide(state).values())
            node.send(
                "/stretch/interaction_params",
                ActiveParameters(
                    stamp=ts.stamp,
                    seq=seq,
                    source="policy",
                    policy_id=policy.policy_id,
                    request_id=REQUEST,
                    levels=levels,
                    decisions=decisions,
                    physical={
                        "base_speed_mps": SPEED[levels["movement_speed"]],
                        "standoff_m": STANDOFF[levels["standoff_distance"]],
                    },
                ),
            )
            if k == 0:
                node.send(
                    "/stretch/notification",
                    Notification(
                        stamp=ts.stamp,
                        text=f"Now: {phase.replace('_', ' ')}.",
                        phase=phase,
                        reason="phase_start",
                        level=levels["notification_frequency"],
                    ),
                )
            elif levels["notification_frequency"] == "high" and k == per_phase // 2:
                node.send(
                    "/stretch/notification",
                    Notification(
                        stamp=ts.stamp,
                        text="Moving closer now.",
                        phase=phase,
                        reason="before_motion",
                        level="high",
                    ),
                )
            x += speed / rate_hz
            js = JointState(
                name=["joint_lift", "wrist_extension"],
                position=[0.6, 0.3 if state["arm_extended"] else 0.0],
            )
            js.header.stamp.sec, js.header.stamp.nanosec = divmod(int(sim_t * 1e9), 1_000_000_000)
            node.send("/stretch/joint_states", js)
            odom = Odometry()
            odom.header.stamp = js.header.stamp
            odom.header.frame_id, odom.child_frame_id = "odom", "base_link"
            odom.pose.pose.position.x = x
            odom.twist.twist.linear.x = speed
            node.send("/odom", odom)
            clock = Clock()
            clock.clock = js.header.stamp
            node.send("/clock", clock)
            seq += 1
            sim_t += 1.0 / rate_hz
            next_t += 1.0 / rate_hz
            time.sleep(max(0.0, next_t - time.monotonic()))
    node.send(
        "/stretch/notification",
        Notification(stamp=round(sim_t, 3), text="Done.", reason="task_end"),
    )


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--policy", default=str(HERE / "data" / "policy_a.json"))
    ap.add_argument("--context", help="run the real pipeline on this context instead")
    ap.add_argument("-n", type=int, default=3, help="candidates, with --context")
    ap.add_argument("--result-out", default="", help="with --context: write the result here")
    ap.add_argument("--rate-hz", type=float, default=20.0)
    ap.add_argument("--phase-s", type=float, default=0.8)
    args = ap.parse_args()
    rclpy.init()
    node = Scenario()
    node.wait_matched()
    if args.context:
        compiled = personalize_for_real(node, Path(args.context), args.n, args.result_out)
    else:
        compiled = personalize(node, Path(args.policy))
    time.sleep(0.2)
    run_task(node, compiled, args.rate_hz, args.phase_s)
    for pub in node.pubs.values():
        pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
    print(
        json.dumps(
            {"published": dict(node.counts), "vocabulary": len(default_vocabulary().parameters)}
        ),
        flush=True,
    )
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
