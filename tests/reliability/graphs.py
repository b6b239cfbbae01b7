"""Graph helpers of the reliability suite, over tests/graph/harness.py.

``running_graph`` starts graph.sh on a domain of 100-119 and a probe that hears every JSON
topic, and on exit stops both by pid and checks that no node died along the way (graph.sh
exits 0 only if every node ran until it was told to stop). ``personalize`` sends a context
as feedback messages and waits for this request's outcome.
"""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from std_msgs.msg import String

from stretch_pref.contracts import Context
from stretch_pref.intake import messages_for_context
from stretch_pref.nodes.common import TOPICS, qos_of
from tests.graph.harness import Graph, Probe, _alive

JSON_TOPICS = [t.name for t in TOPICS.values() if t.payload]
PIPELINE = ["judge", "policy_mapping", "clinical_reasoning", "feedback_intake"]
HAS_SIM = importlib.util.find_spec("stretch_pref.nodes.stretch_sim") is not None


@dataclass
class Running:
    graph: Graph
    probe: Probe
    run_dir: Path

    def pid(self, node: str) -> int:
        """The node's pid; -1 while graph.sh is rewriting its pid file (a respawn)."""
        try:
            return self.graph.pid(node)
        except (OSError, ValueError):
            return -1

    def alive(self) -> dict[str, bool]:
        return {n: _alive(self.pid(n)) for n in self.graph.nodes}

    def log(self, node: str) -> str:
        path = self.run_dir / "logs" / f"{node}.log"
        return path.read_text(encoding="utf-8", errors="replace") if path.exists() else ""

    def errors(self, **match: Any) -> list[dict[str, Any]]:
        return [
            e
            for e in jsons(self.probe, "/pref/errors")
            if all(e.get(k) == v for k, v in match.items())
        ]


@contextlib.contextmanager
def running_graph(
    run_dir: Path,
    domain: int,
    nodes: Iterable[str],
    params: Iterable[str] = (),
    respawn: Iterable[str] = (),
    listen: Iterable[str] = JSON_TOPICS,
    timeout: float = 90.0,
) -> Iterator[Running]:
    assert 100 <= domain <= 119, "the reliability tests own ROS_DOMAIN_ID 100-119"
    graph = Graph(run_dir, domain, nodes, params=params, respawn=respawn)
    probe: Probe | None = None
    try:
        graph.wait_ready(timeout)
        probe = Probe(domain, listen)
        yield Running(graph, probe, run_dir)
    finally:
        if probe is not None:
            probe.close()
        code = graph.stop()
        assert code == 0 or respawn, f"graph.sh exited {code}: a node died\n{graph.logs()}"


def jsons(probe: Probe, topic: str) -> list[dict[str, Any]]:
    """The JSON objects received on ``topic``, skipping what is not one (fuzzed garbage)."""
    out = []
    for raw in probe.received[topic]:
        with contextlib.suppress(ValueError, RecursionError):
            data = json.loads(raw)
            if isinstance(data, dict):
                out.append(data)
    return out


def wait_for_nodes(probe: Probe, topic: str, nodes: Iterable[str], timeout: float = 20.0) -> Any:
    """The probe's publisher on ``topic``, once it is matched with every one of ``nodes``.

    (``Probe.wait_subscribers`` counts any subscription, the probe's own and the
    recorder's included, so a message sent then may still miss the node it is for.)
    """
    wanted = set(nodes)
    if topic not in probe._pubs:
        probe._pubs[topic] = probe.node.create_publisher(String, topic, qos_of(topic))
    pub = probe._pubs[topic]

    def matched() -> bool:
        infos = probe.node.get_subscriptions_info_by_topic(topic)
        names = {i.node_name for i in infos}
        return wanted <= names and pub.get_subscription_count() >= len(infos)

    probe.spin_until(matched, timeout, f"{sorted(wanted)} subscribed to {topic}")
    return pub


def send_context(probe: Probe, context: Context) -> None:
    wait_for_nodes(probe, "/pref/feedback", ["feedback_intake"])
    for msg in messages_for_context(context):
        probe.publish("/pref/feedback", msg.model_dump_json())


def outcome(probe: Probe, request_id: str) -> dict[str, Any] | None:
    """("deployed"|"review_required", payload) of a request, once it has one."""
    for topic, status in (("/pref/policy", "deployed"), ("/pref/review_required", "review")):
        for data in jsons(probe, topic):
            if data.get("request_id") == request_id:
                return {"status": status, **data}
    return None


def personalize(
    probe: Probe, context: Context, timeout: float = 90.0, send: bool = True
) -> dict[str, Any]:
    """Send ``context`` (it must carry a request_id) and wait for its outcome."""
    assert context.request_id
    if send:
        send_context(probe, context)
    probe.spin_until(
        lambda: outcome(probe, context.request_id or "") is not None,
        timeout,
        f"the outcome of {context.request_id}",
    )
    result = outcome(probe, context.request_id)
    assert result is not None
    return result


def context(
    request_id: str, text: str = "It came at me too fast near the end.", **extra: Any
) -> Context:
    """A small request (3 candidates unless ``extra`` says otherwise: the machine is shared)."""
    return Context.model_validate(
        {
            "request_id": request_id,
            "user_id": "P-rel",
            "background": {"diagnosis": "C5 spinal cord injury", "age": 52},
            "feedback": [{"text": text, "phase": "approach_user"}],
            "n_candidates": 3,
            **extra,
        }
    )


def pid_alive(pid: int) -> bool:
    return _alive(pid) and os.path.exists(f"/proc/{pid}")


__all__ = [
    "HAS_SIM",
    "JSON_TOPICS",
    "PIPELINE",
    "Running",
    "context",
    "jsons",
    "outcome",
    "personalize",
    "pid_alive",
    "running_graph",
    "send_context",
    "wait_for_nodes",
]
