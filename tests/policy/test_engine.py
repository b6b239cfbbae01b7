"""The decision-tree engine: levels, paths, and the safe fallback."""

from __future__ import annotations

import pytest

from stretch_pref.contracts import PolicySet
from stretch_pref.defaults import default_vocabulary
from stretch_pref.policy.checker import NotDeployable
from stretch_pref.policy.engine import CompiledPolicy, safe_levels
from tests.policy.trees import FULL_STATE, HIGH, LOW, MED, SLOW_NEAR_USER, decision, tree_with

VOCAB = default_vocabulary()


def compiled(policy: dict) -> CompiledPolicy:
    return CompiledPolicy(PolicySet.model_validate(policy), VOCAB)


def test_levels_and_the_path_of_questions_taken() -> None:
    policy = compiled(SLOW_NEAR_USER)
    out = policy.evaluate(FULL_STATE)
    assert {k: v.level for k, v in out.items()} == {
        "movement_speed": "low",
        "notification_frequency": "medium",
        "standoff_distance": "high",
    }
    speed = out["movement_speed"]
    assert [(s.variable, s.observed, s.answer) for s in speed.path] == [
        ("approaching_user", False, False),
        ("distance_to_user_m", 0.8, True),
    ]
    assert speed.fallback is None
    far = {**FULL_STATE, "distance_to_user_m": 3.0, "user_side": "front", "in_user_view": False}
    assert policy.levels(far) == {
        "movement_speed": "medium",
        "notification_frequency": "high",
        "standoff_distance": "medium",
    }


def test_a_state_lacking_a_variable_falls_to_the_safe_level_and_says_so() -> None:
    policy = compiled(SLOW_NEAR_USER)
    state = {k: v for k, v in FULL_STATE.items() if k not in ("in_user_view", "user_side")}
    out = policy.evaluate(state)
    assert out["notification_frequency"].level == "high"  # the safe level
    assert "lacks in_user_view" in (out["notification_frequency"].fallback or "")
    assert out["standoff_distance"].level == "high"
    assert out["movement_speed"].fallback is None


@pytest.mark.parametrize("bad", [None, "yes", 1, [True]])
def test_a_state_value_outside_the_domain_falls_to_the_safe_level(bad: object) -> None:
    out = compiled(SLOW_NEAR_USER).evaluate({**FULL_STATE, "approaching_user": bad})
    assert out["movement_speed"].level == "low"
    assert "invalid approaching_user" in (out["movement_speed"].fallback or "")


def test_a_parameter_without_a_tree_gets_its_safe_level() -> None:
    policy = PolicySet.model_validate({"trees": [{"parameter": "movement_speed", "root": HIGH}]})
    engine = CompiledPolicy(policy, VOCAB, require_perfect=False)
    out = engine.evaluate(FULL_STATE)
    assert out["notification_frequency"].level == "high" and "no tree" in (
        out["notification_frequency"].fallback or ""
    )
    assert out["standoff_distance"].level == "high"
    assert out["movement_speed"].level == "high"


def test_the_executor_contract_refuses_a_faulty_policy() -> None:
    faulty = tree_with(decision("robot_mood", "eq", True, LOW, MED))
    with pytest.raises(NotDeployable, match="unknown_variable"):
        compiled(faulty)
    relaxed = CompiledPolicy(PolicySet.model_validate(faulty), VOCAB, require_perfect=False)
    out = relaxed.evaluate(FULL_STATE)["movement_speed"]
    assert out.level == "low" and "lacks robot_mood" in (out.fallback or "")


def test_decide_gives_contract_models() -> None:
    decisions = compiled(SLOW_NEAR_USER).decide(FULL_STATE)
    speed = decisions["movement_speed"]
    assert speed.level == "low" and speed.path[1].variable == "distance_to_user_m"
    assert speed.model_dump(mode="json")["path"][0]["answer"] is False


def test_safe_levels() -> None:
    assert safe_levels(VOCAB) == {
        "movement_speed": "low",
        "notification_frequency": "high",
        "standoff_distance": "high",
    }


def test_ints_and_in_on_custom_vocabularies() -> None:
    from stretch_pref.contracts import Vocabulary

    vocab = Vocabulary.model_validate(
        {
            "parameters": [
                {
                    "name": "volume",
                    "levels": ["quiet", "loud"],
                    "default": "quiet",
                    "safe_level": "loud",
                }
            ],
            "state_variables": [{"name": "people", "type": "int", "min": 0, "max": 10}],
        }
    )
    policy = PolicySet.model_validate(
        {
            "trees": [
                {
                    "parameter": "volume",
                    "root": decision("people", "in", [2, 3], {"level": "loud"}, {"level": "quiet"}),
                }
            ]
        }
    )
    engine = CompiledPolicy(policy, vocab)
    assert engine.levels({"people": 3}) == {"volume": "loud"}
    assert engine.levels({"people": 0}) == {"volume": "quiet"}
    assert engine.levels({"people": 2.5})["volume"] == "loud"  # not an int: safe level
