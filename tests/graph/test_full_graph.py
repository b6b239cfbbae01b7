"""The whole graph, every node its own process, on a private domain: personalize P01 with
the offline backend (N=10), run the meal task under the deployed policy, and meanwhile
sabotage it: malformed JSON on every JSON topic, and the policy_executor SIGKILLed mid-task
(graph.sh respawns it). Then read the recorder's bag back and check the whole chain.

One graph run serves every test here (it takes about a minute); each test checks one
aspect of what was recorded.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from stretch_pref.nodes.common import TOPICS
from tests.graph.harness import REPO, Graph, Probe, graph_env

pytestmark = [pytest.mark.ros, pytest.mark.slow]
DOMAIN = 95
CONTEXT = REPO / "examples" / "participants" / "P01_als_slow_near.yaml"
JSON_TOPICS = sorted(t for t, info in TOPICS.items() if info.msg_type == "std_msgs/msg/String")
#: Topics some node parses (and so must report a malformed message on).
CONSUMED = {
    "/pref/feedback",
    "/pref/context",
    "/pref/beliefs",
    "/pref/candidates",
    "/pref/policy",
    "/pref/cancel",
    "/pref/selection",
    "/stretch/task_state",
    "/stretch/interaction_params",
}
MALFORMED = ["{", "null", '{"request_id": 7}', "[1, 2]", "\u00ff" * 10]


@dataclass
class Run:
    outcome: dict[str, Any]
    bag: Path
    killed_at_wall: float = 0.0
    malformed_sent: dict[str, int] = field(default_factory=dict)
    errors: list[dict[str, Any]] = field(default_factory=list)
    supervisor_exit: int = -1
    logs: str = ""


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    tmp = tmp_path_factory.mktemp("full_graph")
    bag = tmp / "bag"
    graph = Graph(
        tmp / "run",
        DOMAIN,
        [
            "recorder",
            "stretch_sim",
            "policy_executor",
            "judge",
            "policy_mapping",
            "clinical_reasoning",
            "feedback_intake",
        ],
        params=[
            f"recorder.output:={bag}",
            "stretch_sim.start_on:=policy",
            "stretch_sim.real_time_factor:=0.0",
            f"policy_executor.state_dir:={tmp / 'executor'}",
            f"judge.state_dir:={tmp / 'judge'}",
        ],
        respawn=["policy_executor"],
        respawn_delay_s=4.0,  # a long enough outage to see the fallback
    )
    probe = None
    try:
        graph.wait_ready(timeout=180)
        probe = Probe(DOMAIN, ["/pref/errors", "/stretch/task_state"])
        send = subprocess.run(
            [
                sys.executable,
                "-m",
                "stretch_pref.nodes.send_context",
                str(CONTEXT),
                "--timeout",
                "180",
            ],
            env=graph_env(DOMAIN),
            capture_output=True,
            text=True,
            timeout=240,
        )
        assert send.returncode == 0, send.stdout + send.stderr + graph.logs()
        result = Run(outcome=json.loads(send.stdout.strip().splitlines()[-1]), bag=bag)
        # sabotage while the robot works: malformed JSON everywhere
        probe.spin_until(
            lambda: bool(_states(probe)) and _phase(probe) == "navigate_to_counter",
            60,
            "the task to start",
        )
        for topic in JSON_TOPICS:
            probe.wait_subscribers(topic, timeout=0.5) if topic in CONSUMED else None
            for bad in MALFORMED:
                probe.publish(topic, bad)
            result.malformed_sent[topic] = len(MALFORMED)
        # ... and the executor killed mid-task
        probe.spin_until(lambda: _phase(probe) == "transport_object", 120, "transport_object")
        os.kill(graph.pid("policy_executor"), signal.SIGKILL)
        result.killed_at_wall = time.time()
        probe.spin_until(lambda: _complete(probe), 300, "the task to complete")
        probe.spin_for(1.0)
        result.errors = [
            e for e in probe.json("/pref/errors") if isinstance(e, dict) and "source" in e
        ]
    finally:
        if probe is not None:
            probe.close()
        code = graph.stop()
    result.supervisor_exit = code
    result.logs = graph.logs()
    return result


def _states(probe: Probe) -> list[dict[str, Any]]:
    return [s for s in probe.json("/stretch/task_state") if isinstance(s, dict) and "state" in s][
        -5:
    ]


def _phase(probe: Probe) -> str | None:
    states = [s for s in _states(probe) if not s.get("measured", {}).get("waiting_to_start")]
    return states[-1]["state"]["task_phase"] if states else None


def _complete(probe: Probe) -> bool:
    states = _states(probe)
    return bool(states) and states[-1].get("measured", {}).get("task_complete", 0) >= 1


def _read_bag(path: Path) -> dict[str, list[tuple[int, Any]]]:
    """Every message, decoded with the rosbags library (as a team's own tooling would)."""
    from rosbags.highlevel import AnyReader

    out: dict[str, list[tuple[int, Any]]] = {}
    with AnyReader([path]) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, reader.deserialize(raw, conn.msgtype)))
    return out


@pytest.fixture(scope="module")
def recorded(run: Run) -> dict[str, list[tuple[int, Any]]]:
    return _read_bag(run.bag)


def _json(recorded: dict[str, list[tuple[int, Any]]], topic: str) -> list[dict[str, Any]]:
    """The recorded messages of ``topic`` that are valid payloads of its model (the
    sabotage's malformed ones were recorded as sent, and are skipped here)."""
    import stretch_pref.contracts as contracts

    model = getattr(contracts, TOPICS[topic].payload)
    out = []
    for _, msg in recorded.get(topic, []):
        try:
            out.append(model.model_validate_json(msg.data).model_dump(mode="json"))
        except ValueError:
            continue
    return out


def test_the_personalization_deployed_and_the_graph_stopped_cleanly(run: Run) -> None:
    assert run.outcome["status"] == "deployed" and run.outcome["score"] == run.outcome["max"] == 45
    assert run.supervisor_exit == 0, run.logs


def test_the_bag_holds_the_whole_chain(
    run: Run, recorded: dict[str, list[tuple[int, Any]]]
) -> None:
    rid = run.outcome["request_id"]
    contexts = [c for c in _json(recorded, "/pref/context") if c.get("request_id") == rid]
    assert len(contexts) == 1 and contexts[0]["user_id"] == "P01"
    beliefs = {
        b["candidate"] for b in _json(recorded, "/pref/beliefs") if b.get("request_id") == rid
    }
    candidates = {
        c["candidate"] for c in _json(recorded, "/pref/candidates") if c.get("request_id") == rid
    }
    judgements = [j for j in _json(recorded, "/pref/judgements") if j.get("request_id") == rid]
    selection = [s for s in _json(recorded, "/pref/selection") if s.get("request_id") == rid]
    assert 1 <= len(candidates) <= 10 and candidates <= beliefs
    assert judgements and all(j["checker"]["judge"] == "checker" for j in judgements)
    assert len(selection) == 1 and selection[0]["status"] == "deployed"
    assert selection[0]["early_stop"] or len(judgements) == 10
    deployed = [d for d in _json(recorded, "/pref/policy") if d.get("request_id") == rid]
    assert deployed and deployed[0]["policy_id"] == run.outcome["policy_id"]
    calls = [c for c in _json(recorded, "/pref/llm_calls") if c.get("request_id") == rid]
    assert len(calls) >= 15 and {c["backend"] for c in calls} == {"offline"}
    for topic in ("/stretch/task_state", "/stretch/interaction_params"):
        assert len(_json(recorded, topic)) > 100, topic
    said = _json(recorded, "/stretch/notification")
    assert {"task_start", "phase_start", "task_end"} <= {n["reason"] for n in said}
    joints = recorded["/stretch/joint_states"]
    assert len(joints) > 100 and "joint_lift" in list(joints[0][1].name)
    assert len(recorded["/odom"]) > 100 and recorded["/odom"][0][1].child_frame_id == "base_link"
    assert len(recorded["/clock"]) > 100


#: The policy is asked at each observation (10 Hz here); a new level takes effect at the
#: next control step and the base then brakes (0.5 m/s^2 from the envelope's 0.15 m/s to
#: 0.10 m/s: 0.1 s). Half a second covers one observation period, braking and jitter.
REACTION_S = 0.5


def test_the_robot_followed_the_policy_slow_near_the_user(
    recorded: dict[str, list[tuple[int, Any]]],
) -> None:
    """P01's policy: movement_speed low within 1 m. Measured from the physics: within 1 m the
    base is never above the envelope's 0.15 m/s, and never above the slow 0.10 m/s once the
    policy's answer has had REACTION_S to take effect."""
    states = [
        s
        for s in _json(recorded, "/stretch/task_state")
        if not s["measured"].get("waiting_to_start")
    ]
    answers = {
        p["seq"]: p
        for p in _json(recorded, "/stretch/interaction_params")
        if p.get("source") == "policy"
    }
    near = [s for s in states if s["state"]["distance_to_user_m"] < 1.0]
    assert len(near) > 50
    assert max(abs(s["measured"]["base_speed_mps"]) for s in near) <= 0.15 + 0.005
    slow_since: float | None = None
    checked = 0
    for s in states:
        answer = answers.get(s["seq"])
        is_low = answer is not None and answer["levels"]["movement_speed"] == "low"
        if s["state"]["distance_to_user_m"] >= 1.0 or not (
            is_low or s["measured"].get("safe_fallback")
        ):
            slow_since = None
            continue
        slow_since = s["stamp"] if slow_since is None else slow_since
        if s["stamp"] - slow_since >= REACTION_S:
            checked += 1
            speed = abs(s["measured"]["base_speed_mps"])
            assert speed <= 0.10 + 0.005, (
                f"base at {speed:.3f} m/s, {s['stamp'] - slow_since:.2f} s into the slow zone"
            )
    assert checked > 30
    near_answered = [answers[s["seq"]] for s in near if s["seq"] in answers]
    assert near_answered and all(a["levels"]["movement_speed"] == "low" for a in near_answered)
    paths = [
        next(d for d in a["decisions"] if d["parameter"] == "movement_speed")["path"]
        for a in near_answered
    ]
    assert all(p and p[-1]["variable"] == "distance_to_user_m" for p in paths)


def test_malformed_json_on_every_topic_was_reported_and_the_task_finished(
    run: Run, recorded
) -> None:
    reported = {e["source"] for e in run.errors if e.get("kind") == "invalid_input"}
    assert reported >= CONSUMED, f"not reported: {sorted(CONSUMED - reported)}"
    assert set(run.malformed_sent) == set(JSON_TOPICS)
    final = _json(recorded, "/stretch/task_state")[-1]
    assert final["measured"]["task_complete"] == 1.0


def test_a_killed_executor_meant_safe_levels_then_the_deployed_policy_again(recorded) -> None:
    states = [
        s
        for s in _json(recorded, "/stretch/task_state")
        if not s["measured"].get("waiting_to_start")
    ]
    fallback = [
        s
        for s in states
        if s["measured"].get("safe_fallback", 0) >= 1
        and s["state"]["task_phase"] != "navigate_to_counter"
    ]
    assert fallback, "the simulator never fell back to the safe levels while the executor was down"
    outage_end = max(s["stamp"] for s in fallback)
    outage_start = min(s["stamp"] for s in fallback)
    settled = [s for s in states if outage_start + REACTION_S <= s["stamp"] <= outage_end]
    assert settled, "the outage was shorter than the reaction time"
    fastest = max(abs(s["measured"]["base_speed_mps"]) for s in settled)
    assert fastest <= 0.10 + 0.005, f"at {fastest:.3f} m/s while on the safe levels"
    resumed = [
        p
        for p in _json(recorded, "/stretch/interaction_params")
        if p.get("source") == "policy" and p["stamp"] > outage_end
    ]
    assert resumed, "the respawned executor did not resume the deployed policy"
    assert states[-1]["stamp"] > outage_end
