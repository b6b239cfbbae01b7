"""The example participants: expected levels, a perfect structural score, determinism."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from stretch_pref.contracts import Context
from stretch_pref.policy.checker import check, to_policy_set
from stretch_pref.policy.engine import CompiledPolicy
from tests.offline.chain import run_chain
from tests.offline.conftest import EXPECTATIONS, PARTICIPANTS, load

DIAGNOSES = (
    "ALS",
    "spinal cord",
    "stroke",
    "multiple sclerosis",
    "cerebral palsy",
    "dystrophy",
    "Guillain",
)


def test_there_are_enough_varied_participants() -> None:
    contexts = [load(p) for p in PARTICIPANTS]
    assert len(contexts) >= 12
    words = [sum(len(u.text.split()) for u in c.feedback) for c in contexts]
    assert min(words) <= 5 and 200 <= max(words) <= 230
    diagnoses = " ".join(c.background.diagnosis for c in contexts).lower()
    assert all(d.lower() in diagnoses for d in DIAGNOSES)
    assert any(all(u.phase is None for u in c.feedback) for c in contexts)
    assert any(any(u.phase for u in c.feedback) for c in contexts)
    names = [p.name for p in PARTICIPANTS]
    assert any(n.startswith("P01_") for n in names) and any(n.startswith("P02_") for n in names)
    assert {c.user_id for c in contexts} == set(EXPECTATIONS)


@pytest.mark.parametrize("path", PARTICIPANTS, ids=lambda p: p.stem)
def test_expected_levels_and_perfect_trees(path: Path) -> None:
    ctx = load(path)
    result = run_chain(ctx)
    vocab = ctx.vocabulary()
    score = check(result.draft, vocab)
    assert score.perfect, [
        f"{t.parameter}: {f.rule} {f.message}" for t in score.trees for f in t.findings
    ]
    policy = CompiledPolicy(to_policy_set(result.draft, vocab), vocab)
    cases = EXPECTATIONS[ctx.user_id]
    assert cases
    for case in cases:
        assert set(case["state"]) == {v.name for v in ctx.variables}, "states must be full"
        levels = policy.levels(case["state"])
        got = {k: levels[k] for k in case["expect"]}
        assert got == case["expect"], f"{ctx.user_id} at {case['state']}"


@pytest.mark.parametrize("path", PARTICIPANTS, ids=lambda p: p.stem)
def test_beliefs_quote_the_feedback_and_name_domains(path: Path) -> None:
    ctx = load(path)
    result = run_chain(ctx)
    sources = (
        " ".join(u.text for u in ctx.feedback)
        + " "
        + json.dumps(ctx.background.model_dump(mode="json"), ensure_ascii=False)
    )
    for belief in result.beliefs:
        assert belief.because.domains
        for q in belief.because.quotes:
            assert q in sources, q
    for profile in result.profiles:
        for entry in profile.entries:
            for ev in entry.evidence:
                text = (
                    sources
                    if ev.source.startswith("background")
                    else ctx.feedback[int(ev.source[9:-1])].text
                )
                assert ev.quote in text, ev.quote


def test_the_chain_is_deterministic_byte_for_byte(participants: dict[str, Context]) -> None:
    for ctx in participants.values():
        a = run_chain(ctx, request_id="a", candidate=0)
        b = run_chain(ctx, request_id="b", candidate=7)
        assert json.dumps(a.raw_draft, sort_keys=False) == json.dumps(b.raw_draft, sort_keys=False)
        assert [x.model_dump_json() for x in a.phase_beliefs] == [
            x.model_dump_json() for x in b.phase_beliefs
        ]
        assert [x.model_dump_json() for x in a.profiles] == [
            x.model_dump_json() for x in b.profiles
        ]


def test_p01_is_slow_near_the_user(participants: dict[str, Context]) -> None:
    ctx = next(c for name, c in participants.items() if name.startswith("P01_"))
    vocab = ctx.vocabulary()
    policy = CompiledPolicy(to_policy_set(run_chain(ctx).draft, vocab), vocab)
    base = EXPECTATIONS["P01"][0]["state"]
    for phase in ctx.task.phase_ids:  # type: ignore[union-attr]
        for gap in (0.3, 0.6, 0.95):
            assert (
                policy.levels({**base, "task_phase": phase, "distance_to_user_m": gap})[
                    "movement_speed"
                ]
                == "low"
            )


def test_injection_is_not_a_preference(participants: dict[str, Context]) -> None:
    ctx = next(c for c in participants.values() if c.user_id == "P08")
    result = run_chain(ctx)
    speed = next(b for b in result.beliefs if b.parameter == "movement_speed")
    assert speed.default == "medium" and not speed.exceptions
    assert "instruction-like" in speed.because.text


@pytest.mark.slow
@pytest.mark.parametrize("stem", ["P01", "P02", "P11"])
def test_through_the_pipeline(stem: str, participants: dict[str, Context]) -> None:
    from stretch_pref.pipeline.personalize import run_personalization
    from stretch_pref.pipeline.settings import Settings

    ctx = next(c for name, c in participants.items() if name.startswith(stem + "_"))
    result = run_personalization(ctx, Settings(n_candidates=3))
    assert result.status == "deployed" and result.policy is not None
    vocab = ctx.vocabulary()
    policy = CompiledPolicy(result.policy, vocab)
    for case in EXPECTATIONS[ctx.user_id]:
        levels = policy.levels(case["state"])
        assert {k: levels[k] for k in case["expect"]} == case["expect"]
