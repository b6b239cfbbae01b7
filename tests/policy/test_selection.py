"""Selection: argmax, earliest tie, human review, and an early stop that cannot change it."""

from __future__ import annotations

import itertools

from hypothesis import given
from hypothesis import strategies as st

from stretch_pref.contracts import Judgement
from stretch_pref.defaults import default_vocabulary
from stretch_pref.policy.checker import check
from stretch_pref.policy.selection import combine, early_winner, select
from tests.policy.trees import LOW, MED, SLOW_NEAR_USER, decision, tree_with

VOCAB = default_vocabulary()
PERFECT = check(SLOW_NEAR_USER, VOCAB)
ONE_OFF = check(tree_with(decision("robot_mood", "eq", True, LOW, MED)), VOCAB)  # 44
TWO_OFF = check(tree_with(decision("robot_mood", "eq", True, {"level": "x"}, MED)), VOCAB)  # 43


def judged(i: int, score) -> Judgement:
    return Judgement(request_id="r", candidate=i, checker=score, final=score)


def test_argmax_with_the_earliest_tie() -> None:
    result = select("r", [judged(0, TWO_OFF), judged(1, PERFECT), judged(2, PERFECT)], 3)
    assert (result.status, result.selected, result.score) == ("deployed", 1, 45)


def test_no_perfect_candidate_flags_review_with_the_best_and_reasons() -> None:
    result = select("r", [judged(0, TWO_OFF), judged(1, ONE_OFF), judged(2, ONE_OFF), None], 4)
    assert result.status == "review_required"
    assert result.selected == 1 and result.score == 44
    assert any("unknown_variable" in r for r in result.reasons)
    assert result.candidates[3].error == "not produced"


def test_nothing_produced_is_review_too() -> None:
    result = select("r", [None, None], 2, errors={0: "timeout", 1: "invalid reply"})
    assert result.status == "review_required" and result.selected is None
    assert "candidate 0: timeout" in result.reasons


def test_the_llm_judge_can_only_lower_the_score() -> None:
    lowered = combine(PERFECT, ONE_OFF)
    assert lowered.total == 44
    raised = combine(ONE_OFF, PERFECT)
    assert raised.total == 44  # the checker's fault stands
    assert combine(PERFECT, None) is PERFECT


def test_early_winner_waits_for_every_earlier_candidate() -> None:
    assert early_winner({2: True}, 5) is None
    assert early_winner({2: True, 0: False}, 5) is None
    assert early_winner({2: True, 0: False, 1: False}, 5) == 2
    assert early_winner({0: True}, 5) == 0
    assert early_winner({0: False, 1: False}, 2) is None


@given(perfect=st.lists(st.booleans(), min_size=1, max_size=8), order_seed=st.integers(0, 10_000))
def test_stopping_early_gives_the_full_runs_answer_in_any_arrival_order(
    perfect: list[bool], order_seed: int
) -> None:
    n = len(perfect)
    full = select("r", [judged(i, PERFECT if p else ONE_OFF) for i, p in enumerate(perfect)], n)
    order = list(range(n))
    permutations = list(itertools.islice(itertools.permutations(order), 50))
    arrival = permutations[order_seed % len(permutations)]
    seen: dict[int, bool] = {}
    for i in arrival:
        seen[i] = perfect[i]
        winner = early_winner(seen, n)
        if winner is not None:
            assert full.status == "deployed" and full.selected == winner
            return
    assert full.status == "review_required" or full.selected == min(
        i for i, p in enumerate(perfect) if p
    )
