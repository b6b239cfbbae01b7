"""The whole pipeline with a fake model at the network boundary (real litellm path)."""

from __future__ import annotations

import asyncio
from collections import Counter
from pathlib import Path

import pytest

from stretch_pref.errors import InputError
from stretch_pref.llm.errors import LLMConfigError, ReplayMissing
from stretch_pref.llm.fake import FakeCall, FakeProvider, valid_reply
from stretch_pref.llm.lite import litellm
from stretch_pref.llm.replay import ReplayStore, write_traces
from stretch_pref.pipeline.personalize import PersonalizationRun, personalize, run_personalization
from stretch_pref.pipeline.settings import Settings
from stretch_pref.policy.checker import check
from stretch_pref.policy.engine import CompiledPolicy

from .helpers import bad_level, context, mapping_with, two_faults, unknown_variable

STATE = {
    "task_phase": "approach_user",
    "carrying_object": True,
    "object_name": "plate",
    "approaching_user": True,
    "user_side": "front",
    "distance_to_user_m": 1.2,
    "arm_extended": False,
    "base_moving": True,
    "in_user_view": True,
}


def go(n: int = 10, **kw: object) -> PersonalizationRun:
    settings = Settings(model="fake/m", n_candidates=n, backoff_s=0.0, **kw)  # type: ignore[arg-type]
    return asyncio.run(personalize(context(), settings))


def test_deploys_a_checked_policy(fake: FakeProvider) -> None:
    run = go()
    r = run.result
    assert r.status == "deployed" and r.selection.selected == 0
    assert r.policy is not None and check(r.policy, r.vocabulary).perfect
    assert r.policy_id == r.policy.policy_id()
    levels = CompiledPolicy(r.policy, r.vocabulary).levels(STATE)
    assert levels["movement_speed"] == "low"  # the fake's exception for approaching_user
    assert levels["standoff_distance"] == "medium"
    assert r.clinical is not None and len(r.clinical.phases) == 7
    assert "through litellm" in r.generator and r.usage.calls == len(run.traces)


def test_reasoning_chain_feeds_each_phase_the_earlier_ones(fake: FakeProvider) -> None:
    go(n=1)
    calls = [c for c in fake.stats.calls if c.candidate == 0]
    assert [c.step for c in calls] == ["profile", "belief"] * 7 + ["mapping"]
    beliefs = [c for c in calls if c.step == "belief"]
    assert [b.inputs["phase"]["index"] for b in beliefs] == list(range(7))
    assert beliefs[0].inputs["prior_beliefs"] == [] and beliefs[0].inputs["prior"] == []
    # phase 0 inferred all three parameters: every later phase sees them as prior beliefs
    assert [b["parameter"] for b in beliefs[3].inputs["prior_beliefs"]] == [
        "movement_speed",
        "notification_frequency",
        "standoff_distance",
    ]
    assert [p["phase"] for p in beliefs[3].inputs["prior"]] == [
        "navigate_to_counter",
        "grasp_object",
        "transport_object",
    ]
    assert beliefs[2].inputs["profile"]["phase"] == "transport_object"
    mapping = calls[-1].inputs
    assert [b["parameter"] for b in mapping["beliefs"]] == [
        "movement_speed",
        "notification_frequency",
        "standoff_distance",
    ]


def test_merge_keeps_prior_beliefs_and_defaults_the_unmentioned(fake: FakeProvider) -> None:
    def behaviour(call: FakeCall) -> object:
        if call.step != "belief":
            return None
        ps = {p["name"]: p for p in call.inputs["parameters"]}
        quote = {"text": "it said so", "domains": ["client_factors"]}
        if call.inputs["phase"]["id"] == "grasp_object":
            return {
                "beliefs": [{"parameter": "movement_speed", "default": "high", "because": quote}]
            }
        if call.inputs["phase"]["id"] == "retreat":
            return {
                "beliefs": [
                    {
                        "parameter": "movement_speed",
                        "default": "low",
                        "because": quote,
                        "exceptions": [
                            {
                                "when": [{"variable": "base_moving", "op": "eq", "value": False}],
                                "then": "medium",
                            }
                        ],
                    }
                ]
            }
        assert ps  # other phases say nothing
        return {"beliefs": []}

    fake.behaviour = behaviour
    r = go(n=1).result
    beliefs = {b.parameter: b for b in r.clinical.beliefs}  # type: ignore[union-attr]
    assert (
        beliefs["movement_speed"].default == "low" and beliefs["movement_speed"].phase == "retreat"
    )
    assert beliefs["standoff_distance"].default == "medium"
    assert "default level medium stands" in beliefs["standoff_distance"].because.text


def test_candidates_run_concurrently(fake: FakeProvider) -> None:
    fake.latency_s = 0.02
    run = go(n=10, early_stop=False)
    assert fake.stats.peak == 10
    assert Counter(c.candidate for c in fake.stats.calls) == {i: 15 for i in range(10)}
    assert run.result.selection.early_stop is False and not run.cancelled


def test_early_stop_cancels_candidates_that_cannot_matter(fake: FakeProvider) -> None:
    fake.latency_s = 0.01
    run = go(n=10, candidate_window=2)
    r = run.result
    assert r.status == "deployed" and r.selection.selected == 0 and r.selection.early_stop
    called = {c.candidate for c in fake.stats.calls}
    assert called < set(range(10)) and 0 in called
    assert run.cancelled and min(run.cancelled) >= 1
    # The window held the later ones back; 2 may start if 1 finished (perfect) before 0.
    assert {0, 1} <= called <= {0, 1, 2}
    assert set(range(3, 10)) <= set(run.cancelled)
    assert run.calls_saved >= 15 * 7 and r.usage.calls <= 150 - run.calls_saved


def test_early_stop_waits_for_earlier_candidates(fake: FakeProvider) -> None:
    """Candidate 2 perfect and fast cannot win while 0 and 1 are unscored: 1 is the answer."""

    def behaviour(call: FakeCall) -> object:
        if call.step == "mapping" and call.candidate == 0:
            reply = valid_reply(call.inputs)
            bad_level(reply)
            return reply
        return None

    fake.behaviour = behaviour
    fake.latency_s = 0.005
    early = go(n=6, candidate_window=6).result
    fake.stats.calls.clear()
    full = go(n=6, early_stop=False).result
    assert early.selection.selected == full.selection.selected == 1
    assert early.policy == full.policy


@pytest.mark.parametrize("fault", [bad_level, unknown_variable])
def test_a_faulty_tree_is_never_deployed(fake: FakeProvider, fault: object) -> None:
    fake.behaviour = mapping_with(fault, range(10))  # type: ignore[arg-type]
    r = go(n=3).result
    assert r.status == "review_required" and r.policy is None and r.policy_id == ""
    assert r.best_draft is not None and r.selection.selected == 0  # ties: the earliest
    rule = "invalid_level" if fault is bad_level else "unknown_variable"
    assert any(rule in reason for reason in r.selection.reasons)
    assert all(not j.perfect for j in r.judgements)


def test_ties_and_argmax_pick_the_earliest_best(fake: FakeProvider) -> None:
    # candidates 0 and 2 have two faults, 1 and 3 one fault: the best is 1 (earliest of 1, 3)
    double = mapping_with(two_faults, [0, 2])
    single = mapping_with(bad_level, [1, 3])
    fake.behaviour = lambda call: double(call) or single(call)
    r = go(n=4).result
    assert r.status == "review_required" and r.selection.selected == 1
    totals = [c.total for c in r.selection.candidates]
    assert totals[1] == totals[3] > totals[0] == totals[2]
    assert r.clinical is not None and r.clinical.candidate == 1


def test_a_faulty_early_candidate_loses_to_a_perfect_later_one(fake: FakeProvider) -> None:
    fake.behaviour = mapping_with(unknown_variable, [0, 1])
    r = go(n=5).result
    assert r.status == "deployed" and r.selection.selected == 2


def test_a_belief_with_a_level_that_does_not_exist_is_reasked(fake: FakeProvider) -> None:
    def behaviour(call: FakeCall) -> object:
        if call.step == "belief" and call.attempt == 1 and call.inputs["phase"]["index"] == 0:
            reply = valid_reply(call.inputs)
            reply["beliefs"][0]["default"] = "warp9"
            reply["beliefs"][1]["exceptions"] = [
                {"when": [{"variable": "moon_phase", "op": "eq", "value": "full"}], "then": "low"}
            ]
            return reply
        return None

    fake.behaviour = behaviour
    run = go(n=2)
    assert run.result.status == "deployed"
    reasks = [c for c in fake.stats.calls if c.attempt == 2]
    assert len(reasks) == 2  # one per candidate
    error = reasks[0].messages[-1]["content"]
    assert "'warp9' is not a level" in error and "moon_phase" in error


def test_persistently_malformed_replies_end_in_review_not_deployment(fake: FakeProvider) -> None:
    fake.behaviour = lambda call: "Sorry, I cannot comply." if call.step == "mapping" else None
    r = go(n=3).result
    assert r.status == "review_required" and r.policy is None and r.best_draft is None
    assert r.selection.selected is None
    assert any("not JSON" in reason for reason in r.selection.reasons)
    assert all(c.error for c in r.selection.candidates)


def test_rate_limits_on_one_candidate_do_not_stop_the_others(fake: FakeProvider) -> None:
    def behaviour(call: FakeCall) -> object:
        if call.candidate == 0:
            raise litellm.RateLimitError(message="quota", llm_provider="fake", model="m")
        return None

    fake.behaviour = behaviour
    r = go(n=3, max_retries=1).result
    assert r.status == "deployed" and r.selection.selected == 1
    assert "rate" in r.selection.candidates[0].error.lower()


def test_timeouts_everywhere_end_in_review(fake: FakeProvider) -> None:
    fake.latency_s = 1.0
    r = go(n=2, timeout_s=0.02, max_retries=1).result
    assert r.status == "review_required" and r.policy is None
    assert all("timeout" in c.error.lower() for c in r.selection.candidates)


def test_bad_credentials_stop_the_run(fake: FakeProvider) -> None:
    def behaviour(call: FakeCall) -> object:
        raise litellm.AuthenticationError(message="bad key", llm_provider="fake", model="m")

    fake.behaviour = behaviour
    with pytest.raises(LLMConfigError):
        go(n=3)


def test_llm_judge_can_lower_but_never_raise(fake: FakeProvider) -> None:
    def behaviour(call: FakeCall) -> object:
        if call.step == "judge":
            reply = valid_reply(call.inputs)
            if call.candidate == 0:  # the LLM judge finds a c2 violation in candidate 0
                reply["trees"][1]["c2"] = {"violations": 1, "rationale": "branches look alike"}
            return reply
        return mapping_with(unknown_variable, [1])(call)

    fake.behaviour = behaviour
    run = go(n=3, judge_model="fake/judge")
    r = run.result
    j = {x.candidate: x for x in r.judgements}
    assert j[0].checker.perfect and not j[0].final.perfect and j[0].llm is not None
    # candidate 1: the LLM judge says 0 violations, the checker finds one: still faulted
    assert j[1].llm is not None and j[1].llm.perfect and not j[1].final.perfect
    assert r.status == "deployed" and r.selection.selected == 2
    assert {t.model for t in run.traces if t.step == "judge"} == {"fake/judge"}
    assert "judged by fake/judge" in r.generator


def test_a_failed_llm_judge_makes_the_candidate_undeployable(fake: FakeProvider) -> None:
    fake.behaviour = lambda call: "no" if call.step == "judge" and call.candidate == 0 else None
    r = go(n=2, judge_model="fake/judge", max_reasks=1).result
    assert r.selection.selected == 1
    assert "LLM judge failed" in r.selection.candidates[0].error


def test_replay_gives_the_identical_policy_and_no_calls(fake: FakeProvider, tmp_path: Path) -> None:
    fake.latency_s = 0.002
    recorded = go(n=4, judge_model="fake/judge")
    path = tmp_path / "trace.jsonl"
    write_traces(path, recorded.traces)
    fake.stats.calls.clear()
    fake.behaviour = lambda call: pytest.fail("replay made a new call")
    settings = Settings(n_candidates=4, replay=path)  # models come from the trace
    replayed = asyncio.run(personalize(context(), settings))
    assert not fake.stats.calls
    assert replayed.result.policy == recorded.result.policy
    assert replayed.result.policy_id == recorded.result.policy_id
    assert replayed.result.request_id == recorded.result.request_id
    assert "replay" in replayed.result.generator
    assert {t.outcome for t in replayed.traces} == {"replayed"}


def test_replay_of_another_context_is_an_error(fake: FakeProvider, tmp_path: Path) -> None:
    recorded = go(n=2)
    path = tmp_path / "trace.jsonl"
    write_traces(path, recorded.traces)
    other = context(feedback=[{"text": "Please slow down near me."}])
    with pytest.raises(ReplayMissing):
        asyncio.run(
            personalize(other, Settings(n_candidates=2, replay=ReplayStore.from_file(path)))
        )


def test_traces_reach_the_callback(fake: FakeProvider) -> None:
    seen: list[object] = []
    run = go(n=2, on_trace=seen.append, early_stop=False)
    assert seen == run.traces and len(seen) == 30


def test_progress_events_cover_phases_mapping_and_judge(fake: FakeProvider) -> None:
    events: list[object] = []
    go(n=1, on_event=events.append)
    kinds = Counter(e.kind for e in events)  # type: ignore[attr-defined]
    assert kinds == {"phase": 7, "mapping": 1, "judge": 1, "candidate": 1}


def test_settings_are_checked(fake: FakeProvider) -> None:
    with pytest.raises(InputError, match="candidates"):
        go(n=0)
    with pytest.raises(InputError, match="not a model litellm can route"):
        asyncio.run(personalize(context(), Settings(model="nosuchprovider/x")))


def test_sync_entry_point(fake: FakeProvider) -> None:
    r = run_personalization(context(), Settings(model="fake/m", n_candidates=2))
    assert r.status == "deployed"


def test_the_context_can_ask_for_its_number_of_candidates(fake: FakeProvider) -> None:
    ctx = context(n_candidates=3)
    run = asyncio.run(personalize(ctx, Settings(model="fake/m", early_stop=False)))
    assert run.result.selection.n_requested == 3
    assert {c.candidate for c in fake.stats.calls} == {0, 1, 2}
    explicit = asyncio.run(personalize(ctx, Settings(model="fake/m", n_candidates=2)))
    assert explicit.result.selection.n_requested == 2


def test_a_window_moves_on_past_faulty_candidates(fake: FakeProvider) -> None:
    fake.behaviour = mapping_with(bad_level, [0, 1, 2])
    fake.latency_s = 0.002
    run = go(n=10, candidate_window=2)
    r = run.result
    assert r.status == "deployed" and r.selection.selected == 3
    called = {c.candidate for c in fake.stats.calls}
    assert {0, 1, 2, 3} <= called and called <= {0, 1, 2, 3, 4}
    assert set(range(5, 10)) <= set(run.cancelled)
