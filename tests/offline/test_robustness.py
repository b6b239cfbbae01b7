"""Garbage, hostile or random feedback never crashes and always maps to a perfect policy."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stretch_pref.contracts import Context
from stretch_pref.defaults import default_task
from stretch_pref.llm.offline import lexicon
from stretch_pref.policy.checker import check
from tests.offline.chain import run_chain
from tests.offline.helpers import context

PHASES = [p.id for p in default_task().phases]
CUE_WORDS = [
    *sorted(lexicon.CUE_WORDS)[:400],
    "too",
    "not",
    "but",
    "near",
    "me",
    "my",
    "left",
    "cup",
    ",",
    ".",
]

utterance = st.fixed_dictionaries(
    {
        "text": st.one_of(
            st.text(min_size=1, max_size=300).filter(lambda s: s.strip()),
            st.lists(st.sampled_from(CUE_WORDS), min_size=1, max_size=40).map(" ".join),
        ),
        "phase": st.one_of(st.none(), st.sampled_from(PHASES)),
    }
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(utterance, min_size=1, max_size=4))
def test_any_feedback_gives_a_perfect_policy(feedback: list[dict]) -> None:
    base = context("x").model_dump(mode="json", exclude={"feedback"})
    ctx = Context.model_validate({**base, "feedback": feedback})
    result = run_chain(ctx)
    score = check(result.draft, ctx.vocabulary())
    assert score.perfect, [f.rule for t in score.trees for f in t.findings]
    again = run_chain(ctx)
    assert again.raw_draft == result.raw_draft


def test_a_long_run_on_stays_fast_and_perfect() -> None:
    text = " ".join(
        ["it was way too fast and to close when it came toward me but fine in the kitchen"] * 120
    )
    ctx = context(text)
    assert check(run_chain(ctx).draft, ctx.vocabulary()).perfect
