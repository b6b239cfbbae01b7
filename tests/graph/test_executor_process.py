"""The policy_executor and feedback_intake as real processes under graph.sh."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest

from stretch_pref.contracts import PolicySet
from stretch_pref.defaults import default_vocabulary
from stretch_pref.policy.checker import check
from tests.graph.harness import Graph, Probe
from tests.policy.trees import FULL_STATE, LOW, MED, SLOW_NEAR_USER, decision, tree_with

pytestmark = pytest.mark.ros
DOMAIN = 91
VOCAB = default_vocabulary()


def deployment_json(policy: dict, request_id: str = "r1") -> str:
    ps = PolicySet.model_validate(policy)
    return json.dumps(
        {
            "request_id": request_id,
            "candidate": 0,
            "policy_id": ps.policy_id(),
            "policy": ps.model_dump(mode="json"),
            "vocabulary": VOCAB.model_dump(mode="json"),
            "score": check(ps, VOCAB).model_dump(mode="json"),
        }
    )


def state_json(seq: int, **over) -> str:
    return json.dumps({"stamp": seq * 0.1, "seq": seq, "state": {**FULL_STATE, **over}})


@pytest.fixture
def graph(tmp_path: Path):
    g = Graph(
        tmp_path / "run",
        DOMAIN,
        ["policy_executor", "feedback_intake"],
        params=[f"policy_executor.state_dir:={tmp_path / 'state'}"],
        respawn=["policy_executor"],
    )
    g.wait_ready()
    probe = Probe(DOMAIN, ["/stretch/interaction_params", "/pref/errors", "/pref/context"])
    yield g, probe
    probe.close()
    assert g.stop() == 0, g.logs()


def params_for(probe: Probe, seq: int) -> dict:
    probe.spin_until(
        lambda: any(p["seq"] == seq for p in probe.json("/stretch/interaction_params")),
        10,
        f"params for seq {seq}",
    )
    return next(p for p in probe.json("/stretch/interaction_params") if p["seq"] == seq)


def test_safe_levels_then_the_deployed_policy_then_a_refusal(graph) -> None:
    _g, probe = graph
    probe.wait_subscribers("/stretch/task_state")
    probe.publish("/stretch/task_state", state_json(1))
    first = params_for(probe, 1)
    assert first["source"] == "safe_fallback"
    assert first["levels"] == {
        "movement_speed": "low",
        "notification_frequency": "high",
        "standoff_distance": "high",
    }
    probe.publish("/pref/policy", deployment_json(SLOW_NEAR_USER))
    probe.spin_for(0.5)
    probe.publish("/stretch/task_state", state_json(2, user_side="front", distance_to_user_m=3.0))
    second = params_for(probe, 2)
    assert second["source"] == "policy" and second["levels"]["movement_speed"] == "medium"
    assert second["levels"]["standoff_distance"] == "medium"
    probe.publish(
        "/pref/policy",
        deployment_json(tree_with(decision("robot_mood", "eq", True, LOW, MED)), "r2"),
    )
    probe.spin_until(
        lambda: any("refused" in e["message"] for e in probe.json("/pref/errors")), 10, "a refusal"
    )
    probe.publish("/stretch/task_state", state_json(3, user_side="front", distance_to_user_m=3.0))
    assert params_for(probe, 3)["policy_id"] == second["policy_id"]


def test_malformed_json_is_reported_and_the_nodes_keep_running(graph) -> None:
    g, probe = graph
    for topic in ("/stretch/task_state", "/pref/policy", "/pref/feedback"):
        probe.wait_subscribers(topic)
        for bad in (
            "{",
            '{"seq": "x"}',
            "null",
            "[]",
            '{"stamp": 0, "seq": 0, "state": {"a": [1]}}',
        ):
            probe.publish(topic, bad)
    probe.spin_until(lambda: len(probe.json("/pref/errors")) >= 15, 15, "15 error reports")
    sources = {e["source"] for e in probe.json("/pref/errors")}
    assert sources == {"/stretch/task_state", "/pref/policy", "/pref/feedback"}
    probe.publish("/stretch/task_state", state_json(9))
    assert params_for(probe, 9)["source"] == "safe_fallback"
    assert all(os.path.exists(f"/proc/{g.pid(n)}") for n in g.nodes)


def test_feedback_messages_become_a_validated_context(graph) -> None:
    from stretch_pref.contracts import Context
    from stretch_pref.intake import messages_for_context

    _g, probe = graph
    ctx = Context.model_validate(
        {
            "request_id": "req-7",
            "user_id": "P07",
            "background": {"diagnosis": "stroke"},
            "feedback": [{"text": "a bit fast near me"}],
        }
    )
    probe.wait_subscribers("/pref/feedback")
    for msg in messages_for_context(ctx):
        probe.publish("/pref/feedback", msg.model_dump_json())
    probe.spin_until(lambda: probe.json("/pref/context"), 10, "a context")
    out = Context.model_validate(probe.json("/pref/context")[0])
    assert (
        out.request_id == "req-7"
        and out.feedback[0].text == "a bit fast near me"
        and out.n_candidates == 10
    )
    # an utterance for a phase that does not exist is refused, nothing is published
    bad = json.dumps(
        {
            "session": "s2",
            "request_id": "req-8",
            "user_id": "P08",
            "background": {"diagnosis": "MS"},
            "utterance": {"text": "hm", "phase": "dance"},
            "submit": True,
        }
    )
    probe.publish("/pref/feedback", bad)
    probe.spin_until(
        lambda: any(e.get("request_id") == "req-8" for e in probe.json("/pref/errors")),
        10,
        "the refusal",
    )
    assert len(probe.json("/pref/context")) == 1


def test_a_killed_executor_is_respawned_into_the_saved_deployment(graph, tmp_path: Path) -> None:
    g, probe = graph
    probe.wait_subscribers("/pref/policy")
    probe.publish("/pref/policy", deployment_json(SLOW_NEAR_USER))
    probe.spin_until(
        lambda: (tmp_path / "state" / "deployment.json").exists(), 10, "the saved deployment"
    )
    killed = g.pid("policy_executor")
    os.kill(killed, signal.SIGKILL)
    probe.spin_until(lambda: g.pid("policy_executor") != killed, 10, "the respawn")
    seq = 100

    def resumed() -> bool:
        nonlocal seq
        seq += 1
        probe.publish("/stretch/task_state", state_json(seq))
        probe.spin_for(0.1)
        return any(
            p["source"] == "policy" and p["seq"] > 100
            for p in probe.json("/stretch/interaction_params")
        )

    probe.spin_until(resumed, 20, "the respawned executor to answer from the saved policy")
    assert g.pid("policy_executor") != killed
