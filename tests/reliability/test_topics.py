"""Bad input on every JSON topic of a real graph, and bad ROS parameters on every node.

One graph (all pipeline nodes, the executor, the recorder, and stretch_sim once it exists)
is personalized once, so every topic has a real, valid message; hypothesis then mutates
those into invalid ones (wrong types, missing and extra fields, oversized and deeply nested
values, truncated or flipped bytes) and throws them, with a fixed corpus, non-UTF-8 and
malformed CDR frames, at each topic's consumers. Every refused message must come back as
an ErrorReport from every node that reads the topic; no node may die; every
/stretch/interaction_params message must hold only existing levels inside the envelope;
and the graph must still personalize afterwards.
"""

from __future__ import annotations

import json
import math
import struct
import time
from collections import Counter
from collections.abc import Iterator
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter, parameter_value_to_python

from stretch_pref import contracts
from stretch_pref.defaults import default_vocabulary
from stretch_pref.nodes.common import MAX_JSON_BYTES, TOPICS, parse_json_message
from stretch_pref.sim.envelope import default_envelope
from tests.reliability.conftest import domain
from tests.reliability.graphs import (
    HAS_SIM,
    PIPELINE,
    Running,
    context,
    personalize,
    running_graph,
    wait_for_nodes,
)
from tests.reliability.ledger import Ledger, rss_kb
from tests.reliability.payloads import CORPUS, FULL_STATE, deep_json, encoded, mutated

pytestmark = [pytest.mark.ros, pytest.mark.slow]
DOMAIN = domain(0)
LLM_NODES = ["clinical_reasoning", "policy_mapping", "judge"]
#: Who parses each JSON topic (and so must report what it refuses).
CONSUMERS: dict[str, list[str]] = {
    "/pref/feedback": ["feedback_intake"],
    "/pref/context": LLM_NODES,
    "/pref/beliefs": ["policy_mapping"],
    "/pref/candidates": ["judge"],
    "/pref/cancel": LLM_NODES,
    "/pref/selection": LLM_NODES,
    "/pref/policy": ["policy_executor"],
    "/stretch/task_state": ["policy_executor"],
}
if HAS_SIM:
    CONSUMERS["/stretch/interaction_params"] = ["stretch_sim"]
#: Topics nobody parses: the recorder must record them whatever they hold, and live.
RECORDED_ONLY = ["/pref/judgements", "/pref/llm_calls", "/stretch/notification"]
EXAMPLES = 40
#: ~8 kB candidates x 6000 unknown requests: ~50 MB if all were held, ~2 MB if bounded.
FLOOD_GROWTH_KB = 25_000
NODES = ["recorder", *(["stretch_sim"] if HAS_SIM else []), "policy_executor", *PIPELINE]
#: Start-up parameters that must be refused (each node falls back to its default).
BAD_STARTUP = {
    "clinical_reasoning.timeout_s": "-5.0",
    "policy_mapping.max_concurrency": "0",
    "judge.request_timeout_s": "0.0",
    "feedback_intake.n_candidates": "0",
    "recorder.flush_interval_s": "1000.0",
}


@pytest.fixture(scope="module")
def graph(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Running]:
    tmp = tmp_path_factory.mktemp("topics")
    params = [f"recorder.output:={tmp / 'bag'}", f"policy_executor.state_dir:={tmp / 'state'}"]
    params += [f"{k}:={v}" for k, v in BAD_STARTUP.items()]
    with running_graph(tmp / "run", DOMAIN, NODES, params=params) as g:
        warm = personalize(g.probe, context("rel-warm"), timeout=120)
        assert warm["status"] == "deployed", warm
        state = json.dumps({"stamp": 1.0, "seq": 1, "state": FULL_STATE})
        wait_for_nodes(g.probe, "/stretch/task_state", ["policy_executor"])
        g.probe.publish("/stretch/task_state", state)
        g.probe.spin_until(lambda: g.probe.received["/stretch/interaction_params"], 10, "params")
        yield g
    bag = tmp / "bag"
    assert (bag / "metadata.yaml").is_file(), "the recorder did not finish its bag"


def _seeds(g: Running) -> dict[str, dict[str, Any]]:
    """A real, valid message of every topic, as the warm-up personalization produced it."""
    from stretch_pref.intake import messages_for_context

    out = {t: json.loads(g.probe.received[t][0]) for t in CONSUMERS if g.probe.received[t]}
    out["/pref/feedback"] = json.loads(messages_for_context(context("seed"))[0].model_dump_json())
    out["/stretch/task_state"] = {"stamp": 1.0, "seq": 1, "state": dict(FULL_STATE)}
    return out


def _model(topic: str) -> type:
    return getattr(contracts, TOPICS[topic].payload)


def _reports(g: Running, topic: str) -> Counter[str]:
    return Counter(e["node"] for e in g.errors(source=topic))


def _throw(g: Running, topic: str, send: Any, expect: int = 1, timeout: float = 10.0) -> None:
    """Publish one bad message and wait for ``expect`` more reports from every consumer."""
    before = _reports(g, topic)
    send()
    want = {n: before[n] + expect for n in CONSUMERS[topic]}
    g.probe.spin_until(
        lambda: all(_reports(g, topic)[n] >= c for n, c in want.items()),
        timeout,
        f"error reports from {CONSUMERS[topic]} on {topic}",
    )


def _raw_publisher(g: Running, topic: str) -> Any:
    """The probe's publisher takes serialized bytes as well as messages."""
    return wait_for_nodes(g.probe, topic, CONSUMERS[topic])


def _cdr(body: bytes) -> bytes:
    data = body + b"\x00"
    return b"\x00\x01\x00\x00" + struct.pack("<I", len(data)) + data


def _published_params(g: Running) -> list[dict[str, Any]]:
    """What the executor published (the fuzzing above also put garbage on this topic)."""
    out = []
    for raw in g.probe.received["/stretch/interaction_params"]:
        try:
            parse_json_message(raw, contracts.ActiveParameters)
        except ValueError:
            continue
        out.append(json.loads(raw))
    return out


def _invalid(topic: str, text: str) -> bool:
    try:
        parse_json_message(text, _model(topic))
    except ValueError:
        return True
    return False


@pytest.mark.parametrize("topic", sorted(CONSUMERS))
def test_every_consumer_reports_every_bad_message(
    graph: Running, topic: str, ledger: Ledger
) -> None:
    seed = _seeds(graph).get(topic)
    assert seed is not None, f"no valid {topic} seen during the warm-up"
    wait_for_nodes(graph.probe, topic, CONSUMERS[topic])
    tried = 0

    @settings(
        max_examples=EXAMPLES,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(data=st.one_of(encoded(mutated(seed)), encoded(st.just(seed)), st.binary(max_size=200)))
    def throw(data: bytes) -> None:
        nonlocal tried
        text = data.decode("utf-8", "replace")
        assume(_invalid(topic, text))
        _throw(graph, topic, lambda: graph.probe.publish(topic, text))
        tried += 1

    throw()
    fixed = {
        "oversized": json.dumps({**seed, "pad": "x" * (MAX_JSON_BYTES + 10)}),
        "deep": deep_json(50_000),
        "deep object": deep_json(3_000, "object"),
        **{k: v.decode("utf-8", "replace") for k, v in CORPUS.items() if len(v) < MAX_JSON_BYTES},
    }
    for text in fixed.values():
        if _invalid(topic, text):
            _throw(graph, topic, lambda text=text: graph.probe.publish(topic, text))
            tried += 1
    raw = _raw_publisher(graph, topic)
    # non-UTF-8 bytes inside a well-formed String: rclpy decodes them with U+FFFD, the
    # node then refuses the JSON
    for body in (
        b'{"request_id": "\xff\xfe"}',
        b"\xc3\x28\xa0\xa1",
        b'{"seq": 1, "\xed\xa0\x80": 2}',
    ):
        _throw(graph, topic, lambda body=body: raw.publish(_cdr(body)))
        tried += 1
    # frames that are not a CDR String at all: the middleware drops them before any node
    # code runs (nothing to report); the node must simply live
    for frame in (b"xx", b"\x00\x01\x00\x00\xff\xff\xff\x7fabc", b"\x00\x01\x00\x00\x05\x00"):
        raw.publish(frame)
    graph.probe.spin_for(0.3)
    alive = graph.alive()
    assert all(alive.values()), f"a node died: {alive}"
    ledger.inputs(f"topic {topic}", tried + 3, refused=tried)
    ledger.inputs("topic frames that are not CDR Strings (dropped by rmw)", 3)


def test_topics_nobody_parses_are_still_recorded_and_nothing_dies(
    graph: Running, ledger: Ledger
) -> None:
    tried = 0
    for topic in RECORDED_ONLY:
        graph.probe.wait_subscribers(topic)
        for text in ("{", "null", deep_json(10_000), "\u202e" * 1000, '{"request_id": 5}'):
            graph.probe.publish(topic, text)
            tried += 1
    graph.probe.spin_for(1.0)
    assert all(graph.alive().values())
    ledger.inputs("topics only recorded (judgements, llm_calls, notification)", tried, refused=0)


def test_schema_valid_but_adversarial_deployments_are_refused(
    graph: Running, ledger: Ledger
) -> None:
    """A Deployment can pass the schema and still be wrong: every such one is refused."""
    seed = _seeds(graph)["/pref/policy"]
    vocab = default_vocabulary().model_dump(mode="json")

    def forged(**change: Any) -> dict[str, Any]:
        d = json.loads(json.dumps(seed))
        d["decided_at"] = time.time()
        d.update(change)
        d["request_id"] = f"forged-{len(graph.errors())}"
        return d

    tampered = forged(policy_id="f" * len(seed["policy_id"]))
    tampered["policy"]["trees"][0]["root"] = {"level": "high"}  # policy_id does not match
    warp_vocab = json.loads(json.dumps(vocab))
    warp_vocab["parameters"][0]["levels"] = ["low", "medium", "warp"]
    warp_vocab["parameters"][0]["default"] = "warp"
    warp = forged(vocabulary=warp_vocab)
    warp["policy"]["trees"] = [
        {"parameter": p["name"], "root": {"level": p["levels"][-1]}}
        for p in warp_vocab["parameters"]
    ]
    unsafe_vocab = json.loads(json.dumps(vocab))
    unsafe_vocab["parameters"][0]["safe_level"] = "high"  # "safe" = fastest
    unsafe = forged(vocabulary=unsafe_vocab)
    unsafe["policy"]["trees"] = [
        {"parameter": p["name"], "root": {"level": "medium"}} for p in vocab["parameters"]
    ]
    old = forged(decided_at=0.0)
    old["policy"]["trees"] = [
        {"parameter": p["name"], "root": {"level": "low"}} for p in vocab["parameters"]
    ]
    cases = {"tampered policy_id": tampered, "unknown level": warp, "unsafe safe level": unsafe}
    from stretch_pref.contracts import PolicySet

    cases["older than the deployed one"] = old
    for name in ("unknown level", "unsafe safe level", "older than the deployed one"):
        ps = PolicySet.model_validate(cases[name]["policy"])
        cases[name]["policy_id"] = ps.policy_id()  # consistent: only the content is wrong
    for name, payload in cases.items():
        before = len(graph.errors(source="/pref/policy", kind="rejected"))
        graph.probe.publish("/pref/policy", json.dumps(payload))
        graph.probe.spin_until(
            lambda before=before: (
                len(graph.errors(source="/pref/policy", kind="rejected")) > before
            ),
            10,
            f"the refusal of a deployment with {name}",
        )
    ledger.inputs("topic /pref/policy (schema-valid forgeries)", len(cases))


def test_odd_task_states_still_give_existing_levels(graph: Running, ledger: Ledger) -> None:
    odd = [
        {"task_phase": "dance"},
        {"distance_to_user_m": -3.0},
        {"distance_to_user_m": 1e308},
        {"approaching_user": "yes"},
        {"user_side": 7},
        {"unknown_variable": True},
        {},
    ]
    seq0 = 10_000
    for i, over in enumerate(odd):
        state = {**FULL_STATE, **over} if over else {}
        graph.probe.publish(
            "/stretch/task_state", json.dumps({"stamp": 2.0, "seq": seq0 + i, "state": state})
        )
    graph.probe.spin_until(
        lambda: {seq0 + i for i in range(len(odd))} <= {p["seq"] for p in _published_params(graph)},
        20,
        "an answer to every odd state",
    )
    ledger.inputs("topic /stretch/task_state (schema-valid odd states)", len(odd), refused=0)


def test_every_interaction_params_message_is_inside_the_envelope(
    graph: Running, ledger: Ledger
) -> None:
    """Checked last: everything the fuzzing above made the executor publish."""
    levels = {p.name: set(p.levels) for p in default_vocabulary().parameters}
    env = default_envelope().env
    seen = _published_params(graph)
    bad = []
    for msg in seen:
        ok = set(msg["levels"]) == set(levels) and all(
            msg["levels"][k] in levels[k] for k in levels
        )
        phys = msg["physical"]
        ok = ok and phys["base_speed_mps"] <= env.max_base_speed_mps
        ok = ok and phys["near_user_base_speed_mps"] <= env.near_user_base_speed_mps
        ok = ok and phys["standoff_m"] >= env.min_standoff_m
        if not ok:
            bad.append(msg)
    assert seen and not bad, f"{len(bad)} unsafe interaction params, e.g. {bad[:1]}"
    ledger.unsafe("/stretch/interaction_params during topic fuzzing", len(seen), len(bad))


def test_a_flood_for_unknown_requests_does_not_grow_the_judge(
    graph: Running, ledger: Ledger
) -> None:
    """Candidates for requests whose context never comes are held for later: bounded."""
    pid = graph.pid("judge")
    before = rss_kb(pid)
    because = "x" * 1_900
    trees = [
        {"parameter": p, "root": {"level": "low", "because": because}}
        for p in ("movement_speed", "notification_frequency", "standoff_distance", "other")
    ]
    n = 6_000
    for i in range(n):
        payload = {"request_id": f"flood-{i}", "candidate": 0, "policy": {"trees": trees}}
        graph.probe.publish("/pref/candidates", json.dumps(payload))
        if i % 100 == 0:
            graph.probe.spin_for(0.01)
    graph.probe.spin_for(5.0)
    grown = rss_kb(pid) - before
    assert all(graph.alive().values())
    ledger.memory(
        "judge (6000 candidates for unknown requests)", before, before + grown, 5.0, messages=n
    )
    assert grown < FLOOD_GROWTH_KB, f"the judge grew {grown} kB for {n} unknown requests"
    ledger.inputs("topic /pref/candidates (flood of unknown request ids)", n, refused=n)


def test_the_graph_still_personalizes_after_the_fuzzing(graph: Running) -> None:
    after = personalize(graph.probe, context("rel-after-fuzz", "Slow down near me, please."))
    assert after["status"] == "deployed"
    assert all(graph.alive().values())


# --- ROS parameters ------------------------------------------------------------------------
def _service(g: Running, node: str, kind: type, name: str) -> Any:
    client = g.probe.node.create_client(kind, f"/{node}/{name}")
    assert client.wait_for_service(timeout_sec=10), f"/{node}/{name}"
    return client


def _call(g: Running, client: Any, request: Any) -> Any:
    future = client.call_async(request)
    g.probe.spin_until(future.done, 10, "a parameter service")
    return future.result()


def _get(g: Running, node: str, name: str) -> Any:
    res = _call(
        g, _service(g, node, GetParameters, "get_parameters"), GetParameters.Request(names=[name])
    )
    return parameter_value_to_python(res.values[0])


#: node -> parameter -> (valid(value) -> bool); rclpy itself refuses a change of type.
RANGES: dict[str, dict[str, tuple[type, float, float]]] = {
    node: {
        "timeout_s": (float, 0.1, 3600.0),
        "max_concurrency": (int, 1, 256),
        "max_retries": (int, 0, 20),
        "max_reasks": (int, 0, 10),
        "temperature": (float, -1.0, 2.0),
        "seed": (int, -1, 2**31 - 1),
        "n_candidates": (int, 1, 1000),
    }
    for node in LLM_NODES
}
RANGES["judge"]["request_timeout_s"] = (float, 1.0, 86_400.0)
RANGES["feedback_intake"] = {"n_candidates": (int, 1, 1000), "idle_submit_s": (float, 0.0, 3600.0)}


def _acceptable(kind: type, lo: float, hi: float, value: Any) -> bool:
    if isinstance(value, bool) or type(value) is not kind:
        return False
    return not (isinstance(value, float) and math.isnan(value)) and lo <= value <= hi


def test_invalid_startup_parameters_were_refused_with_a_reason(
    graph: Running, ledger: Ledger
) -> None:
    defaults = {
        "clinical_reasoning.timeout_s": 120.0,
        "policy_mapping.max_concurrency": 16,
        "judge.request_timeout_s": 600.0,
        "feedback_intake.n_candidates": 10,
        "recorder.flush_interval_s": 1.0,
    }
    for key, default in defaults.items():
        node, name = key.split(".")
        assert f"parameter {name}:" in graph.log(node), f"{node} did not say why {name} was refused"
        assert _get(graph, node, name) == default  # what it reports is what it uses
    ledger.inputs("ROS parameters at start-up", len(defaults))


PARAM_VALUES = st.one_of(
    st.integers(min_value=-(2**62), max_value=2**62),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.text(max_size=20),
    st.lists(st.integers(), max_size=3),
)


def _set_one(g: Running, client: Any, name: str, value: Any) -> Any:
    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    return _call(g, client, request).results[0]


def _fuzz_parameter(g: Running, node: str, name: str, spec: tuple[type, float, float]) -> int:
    """Invalid values for one parameter, each refused with a reason; how many were tried."""
    client = _service(g, node, SetParameters, "set_parameters")
    tried = 0

    @settings(max_examples=12, deadline=None, derandomize=True, database=None)
    @given(value=PARAM_VALUES)
    def try_set(value: Any) -> None:
        nonlocal tried
        assume(not _acceptable(*spec, value))
        result = _set_one(g, client, name, value)
        tried += 1
        assert not result.successful, f"{node}.{name} accepted {value!r}"
        assert result.reason, f"{node}.{name} refused {value!r} without a reason"

    try_set()
    return tried


def test_invalid_parameter_sets_are_refused_with_a_reason(graph: Running, ledger: Ledger) -> None:
    tried = 0
    for node, params in RANGES.items():
        for name, spec in params.items():
            tried += _fuzz_parameter(graph, node, name, spec)
    # read-only parameters (the recorder's) are refused too, whatever the value
    client = _service(graph, "recorder", SetParameters, "set_parameters")
    for name, value in (("bag_dir", "/tmp/elsewhere"), ("flush_interval_s", 2.0), ("output", "x")):
        result = _set_one(graph, client, name, value)
        assert not result.successful and result.reason
        tried += 1
    assert all(graph.alive().values())
    ledger.inputs("ROS parameters via set_parameters", tried)
