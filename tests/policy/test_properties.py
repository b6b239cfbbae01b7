"""Property-based tests: random valid trees, injected faults, arbitrary states."""

from __future__ import annotations

import random

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stretch_pref.contracts import PolicySet
from stretch_pref.defaults import default_vocabulary
from stretch_pref.policy.checker import check, to_policy_set
from stretch_pref.policy.engine import CompiledPolicy
from stretch_pref.policy.generate import random_policy
from stretch_pref.policy.perturb import inject

VOCAB = default_vocabulary()
seeds = st.integers(min_value=0, max_value=2**32 - 1)
violations = st.integers(min_value=0, max_value=5)
FAST = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FAST
@given(seed=seeds, depth=st.integers(min_value=0, max_value=6))
def test_random_valid_trees_score_perfect(seed: int, depth: int) -> None:
    policy = random_policy(VOCAB, random.Random(seed), max_depth=depth)
    score = check(policy, VOCAB)
    assert score.perfect, [f.message for t in score.trees for f in t.findings]
    to_policy_set(policy, VOCAB)  # and perfect drafts always become deployable


@FAST
@given(
    seed=seeds,
    which=st.integers(min_value=0, max_value=2),
    k1=violations,
    k2=violations,
    k3=violations,
)
def test_injected_violations_lower_exactly_the_right_criterion(
    seed: int, which: int, k1: int, k2: int, k3: int
) -> None:
    rng = random.Random(seed)
    policy = random_policy(VOCAB, rng, max_depth=3)
    param = VOCAB.parameters[which]
    before = check(policy, VOCAB)
    policy["trees"][which]["root"] = inject(
        policy["trees"][which]["root"], param, VOCAB, {"c1": k1, "c2": k2, "c3": k3}, rng
    )
    after = check(policy, VOCAB)
    tree = after.tree(param.name)
    assert (tree.c1.violations, tree.c2.violations, tree.c3.violations) == (k1, k2, k3)
    assert after.total == before.total - sum(min(k, 4) for k in (k1, k2, k3))
    for other in after.trees:
        if other.parameter != param.name:
            assert other.total == 15


scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-5, max_value=30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(
        [
            "front",
            "left",
            "right",
            "behind",
            "plate",
            "cup",
            "none",
            "approach_user",
            "retreat",
            "?",
        ]
    ),
)
states = st.dictionaries(
    st.sampled_from([v.name for v in VOCAB.state_variables] + ["other"]), scalars, max_size=12
)


@FAST
@given(seed=seeds, state=states)
def test_evaluation_always_returns_a_valid_level(seed: int, state: dict) -> None:
    policy = PolicySet.model_validate(random_policy(VOCAB, random.Random(seed), max_depth=5))
    engine = CompiledPolicy(policy, VOCAB)
    for param in VOCAB.parameters:
        out = engine.evaluate(state)[param.name]
        assert out.level in param.levels
        if out.fallback is not None:
            assert out.level == param.safe_level
