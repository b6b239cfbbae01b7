"""Processes killed, stalled and silenced at every stage, on one graph with a slow fake model.

The pipeline nodes, the executor and the recorder run under graph.sh with --respawn; the
model is a loopback OpenAI-compatible fake that takes a while per call, so each stage is
caught in the middle: reasoning, mapping and the (LLM) judge are SIGKILLed while their
calls are in flight, and every personalization still completes or ends flagged with a
reason. Then, with the simulator doing the task under the deployed policy:

- watchdog: the executor is stopped (SIGSTOP), parameters stop, and the simulator must fall
  to the safe levels within one control period (1/rate) after params_timeout_s;
- the executor is SIGKILLed: the robot is at the safe levels until the respawned executor
  answers again, from its saved deployment (same policy_id);
- the simulator stalls (SIGSTOP for a while) and carries on within the envelope;
- the recorder is SIGKILLed; its bag is made readable again by ``stretch-pref bag recover``.
"""

from __future__ import annotations

import itertools
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from tests.reliability.conftest import domain
from tests.reliability.fake_openai import Call, FakeOpenAI
from tests.reliability.graphs import (
    PIPELINE,
    Running,
    context,
    jsons,
    outcome,
    running_graph,
    send_context,
)
from tests.reliability.ledger import Ledger

pytestmark = [pytest.mark.ros, pytest.mark.slow]
DOMAIN = domain(2)
RATE, RTF, TIMEOUT_S = 10.0, 1.0, 2.0
CLI = [str(Path(sys.executable).with_name("stretch-pref"))]
LATENCY_S = 0.1


def slow(call: Call) -> Any:
    """A valid reply after a while, so there is always a call in flight to kill."""
    time.sleep(LATENCY_S)
    return None


@pytest.fixture(scope="module")
def graph(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Running, FakeOpenAI, Path]]:
    tmp = tmp_path_factory.mktemp("faults")
    with pytest.MonkeyPatch.context() as mp, FakeOpenAI(slow) as server:
        mp.setenv("OPENAI_API_KEY", "sk-test-faults-not-a-real-key")
        llm = ["model:=openai/fake-slow", f"api_base:={server.api_base}", "timeout_s:=10.0"]
        params = [
            f"{n}.{p}" for n in ("clinical_reasoning", "policy_mapping", "judge") for p in llm
        ]
        params += [
            "judge.judge_model:=openai/fake-judge",
            f"judge.judge_api_base:={server.api_base}",
            f"judge.state_dir:={tmp / 'judge'}",
            f"recorder.bag_dir:={tmp / 'bags'}",
            "recorder.flush_interval_s:=0.2",
            "stretch_sim.start_on:=policy",
            f"stretch_sim.real_time_factor:={RTF}",
            f"stretch_sim.params_timeout_s:={TIMEOUT_S}",
            f"stretch_sim.rate:={RATE}",
            f"policy_executor.state_dir:={tmp / 'state'}",
        ]
        nodes = ["recorder", "stretch_sim", "policy_executor", *PIPELINE]
        respawn = ["recorder", "policy_executor", "judge", "policy_mapping", "clinical_reasoning"]
        with running_graph(tmp / "run", DOMAIN, nodes, params=params, respawn=respawn) as g:
            yield g, server, tmp


def _kill_during(
    g: Running, server: FakeOpenAI, node: str, step: str, rid: str, ledger: Ledger
) -> dict[str, Any]:
    send_context(g.probe, context(rid, n_candidates=2))
    g.probe.spin_until(
        lambda: any(c.inputs.get("request_id") == rid for c in server.calls(step)),
        90,
        f"a {step} call of {rid}",
    )
    killed = g.pid(node)
    os.kill(killed, signal.SIGKILL)
    g.probe.spin_until(lambda: g.pid(node) not in (killed, -1), 20, f"{node} respawned")
    g.probe.spin_until(lambda: outcome(g.probe, rid) is not None, 150, f"the outcome of {rid}")
    result = outcome(g.probe, rid)
    assert result is not None
    assert result["status"] == "deployed" or result.get("reasons"), result
    ledger.fault(f"SIGKILL {node} mid-{step}")
    return result


@pytest.mark.parametrize(
    ("node", "step"),
    [("clinical_reasoning", "profile"), ("policy_mapping", "mapping"), ("judge", "judge")],
)
def test_a_stage_killed_mid_call_still_ends_the_request(
    graph: tuple[Running, FakeOpenAI, Path], node: str, step: str, ledger: Ledger
) -> None:
    g, server, _tmp = graph
    result = _kill_during(g, server, node, step, f"kill-{node}", ledger)
    assert result["status"] == "deployed", result  # the fake model is valid: it must complete
    policies = [p for p in jsons(g.probe, "/pref/policy") if p["request_id"] == f"kill-{node}"]
    assert len({p["policy_id"] for p in policies}) == 1, "a request deployed twice"


def _states(g: Running) -> list[dict[str, Any]]:
    return [s for s in jsons(g.probe, "/stretch/task_state") if "measured" in s]


def _wait_task_running(g: Running) -> None:
    """Start the task again (the earlier tests may have let it finish) and wait for motion."""
    from std_srvs.srv import Trigger

    client = g.probe.node.create_client(Trigger, "/home_the_robot")
    assert client.wait_for_service(timeout_sec=10)
    future = client.call_async(Trigger.Request())
    g.probe.spin_until(future.done, 10, "/home_the_robot")
    g.probe.spin_until(
        lambda: any(
            s["measured"].get("waiting_to_start", 0) == 0 and s["state"].get("base_moving")
            for s in _states(g)[-20:]
        ),
        60,
        "the task to run",
    )


def test_watchdog_falls_to_safe_levels_within_one_control_period(
    graph: tuple[Running, FakeOpenAI, Path], ledger: Ledger
) -> None:
    g, _server, _tmp = graph
    _wait_task_running(g)
    pid = g.pid("policy_executor")
    os.kill(pid, signal.SIGSTOP)
    try:
        stopped_at = len(g.probe.received["/stretch/task_state"])
        g.probe.spin_for(0.3)
        last = max(p["stamp"] for p in jsons(g.probe, "/stretch/interaction_params"))
        deadline = last + TIMEOUT_S
        g.probe.spin_until(
            lambda: any(
                s["measured"].get("safe_fallback") == 1 and s["stamp"] > last
                for s in _states(g)[stopped_at:]
            ),
            30,
            "the safe fallback",
        )
    finally:
        os.kill(pid, signal.SIGCONT)
    after = [s for s in _states(g) if s["stamp"] > last]
    first = next(s for s in after if s["measured"].get("safe_fallback") == 1)
    early = [s for s in after if s["stamp"] < deadline and s["measured"].get("safe_fallback") == 1]
    assert not early, f"fell back before the timeout: {early[0]['stamp']} < {deadline}"
    period = 1.0 / RATE
    assert first["stamp"] <= deadline + period + 1e-6, (first["stamp"], deadline, period)
    g.probe.spin_until(
        lambda: _states(g)[-1]["measured"].get("safe_fallback") == 0, 30, "parameters again"
    )
    ledger.fault("interaction params stopped (watchdog)")
    ledger.latency(
        "watchdog: safe levels after the timeout (sim ms)", [1000 * (first["stamp"] - deadline)]
    )


def test_a_killed_executor_means_safe_levels_then_the_saved_policy(
    graph: tuple[Running, FakeOpenAI, Path], ledger: Ledger
) -> None:
    g, _server, tmp = graph
    saved = json.loads((tmp / "state" / "deployment.json").read_text())
    killed = g.pid("policy_executor")
    mark = len(g.probe.received["/stretch/task_state"])
    mark_params = len(g.probe.received["/stretch/interaction_params"])
    os.kill(killed, signal.SIGKILL)
    g.probe.spin_until(lambda: g.pid("policy_executor") not in (killed, -1), 20, "the respawn")

    def answering() -> bool:
        new = g.probe.received["/stretch/interaction_params"][mark_params:]
        return any(
            p.get("source") == "policy" and p.get("policy_id") == saved["policy_id"]
            for p in (json.loads(raw) for raw in new[-5:])
        )

    g.probe.spin_until(answering, 60, "the saved policy answering again")
    g.probe.spin_for(1.0)
    during = [json.loads(raw) for raw in g.probe.received["/stretch/task_state"][mark:]]
    stamps = sorted({p["stamp"] for p in jsons(g.probe, "/stretch/interaction_params")})
    stamps = [t for t in stamps if t >= during[0]["stamp"] - TIMEOUT_S]
    gap = max(b - a for a, b in itertools.pairwise(stamps))
    fell_back = any(s["measured"].get("safe_fallback") == 1 for s in during)
    # the respawn may beat the watchdog (no answer missing for params_timeout_s): then the
    # robot never had to leave the policy; otherwise it must have been at the safe levels
    assert fell_back or gap <= TIMEOUT_S + 1.0 / RATE, (gap, fell_back)
    _assert_envelope(during)
    ledger.fault("SIGKILL policy_executor mid-task")
    ledger.latency("executor respawn: longest gap between answers (ms)", [1000 * gap])


def test_a_stalled_simulator_carries_on_inside_the_envelope(
    graph: tuple[Running, FakeOpenAI, Path], ledger: Ledger
) -> None:
    g, _server, _tmp = graph
    pid = g.pid("stretch_sim")
    before = _states(g)[-1]["stamp"]
    os.kill(pid, signal.SIGSTOP)
    g.probe.spin_for(2.0)
    os.kill(pid, signal.SIGCONT)
    g.probe.spin_until(lambda: _states(g)[-1]["stamp"] > before + 3.0, 30, "the simulator again")
    assert g.pid("stretch_sim") == pid and all(g.alive().values())
    _assert_envelope(_states(g))
    ledger.fault("stretch_sim stalled 2 s (SIGSTOP)")


def test_a_killed_recorder_is_respawned_and_its_bag_recovered(
    graph: tuple[Running, FakeOpenAI, Path], ledger: Ledger
) -> None:
    g, _server, tmp = graph
    killed = g.pid("recorder")
    g.probe.spin_for(1.0)  # a few flushes
    os.kill(killed, signal.SIGKILL)
    g.probe.spin_until(lambda: g.pid("recorder") not in (killed, -1), 20, "the respawn")
    g.probe.spin_until(lambda: len(list((tmp / "bags").iterdir())) >= 2, 30, "a new bag")
    bags = sorted((tmp / "bags").iterdir())
    broken = bags[0]
    assert not (broken / "metadata.yaml").exists()
    proc = subprocess.run(
        [*CLI, "bag", "recover", str(broken), "--json"], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    from stretch_pref.bags.reader import Bag

    with Bag(broken) as bag:
        assert bag.message_count > 0 and "/stretch/task_state" in bag.topics
        recovered = bag.message_count
    ledger.fault("SIGKILL recorder")
    ledger.lost("recorder SIGKILLed: messages recovered from its bag", recovered, recovered)


def _assert_envelope(states: list[dict[str, Any]]) -> None:
    near = [s for s in states if s["state"].get("distance_to_user_m", 9) < 1.0]
    fast = [s for s in near if s["measured"]["base_speed_mps"] > 0.155]
    assert not fast, f"{len(fast)} states over 0.15 m/s within 1 m of the user"
    assert all(s["measured"]["base_speed_mps"] <= 0.305 for s in states)
