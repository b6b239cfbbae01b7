"""The structural checker: every rule of its docstring, counted exactly once."""

from __future__ import annotations

from typing import Any

import pytest

from stretch_pref.contracts import PolicyDraft, Vocabulary
from stretch_pref.defaults import default_vocabulary
from stretch_pref.policy.checker import NotDeployable, check, to_policy_set
from tests.policy.trees import HIGH, LOW, MED, SLOW_NEAR_USER, decision, tree_with

VOCAB = default_vocabulary()


def counts(
    policy: dict[str, Any], parameter: str = "movement_speed"
) -> tuple[tuple[int, int, int], set[str]]:
    tree = check(policy, VOCAB).tree(parameter)
    assert tree is not None
    return (tree.c1.violations, tree.c2.violations, tree.c3.violations), {
        f.rule for f in tree.findings
    }


def test_a_valid_policy_is_perfect() -> None:
    score = check(SLOW_NEAR_USER, VOCAB)
    assert score.perfect and score.total == score.max == 45
    assert score.as_report()["trees"]["movement_speed"]["c2"] == {"violations": 0, "score": 5}


@pytest.mark.parametrize(
    ("root", "expected", "rule"),
    [
        (decision("robot_mood", "eq", True, LOW, MED), (1, 0, 0), "unknown_variable"),
        (
            decision("approaching_user and carrying_object", "eq", True, LOW, MED),
            (1, 0, 0),
            "unknown_variable",
        ),
        ({"op": "eq", "value": True, "yes": LOW, "no": MED}, (1, 0, 0), "missing_variable"),
        (
            {"variable": "approaching_user", "value": True, "yes": LOW, "no": MED},
            (1, 0, 0),
            "missing_op",
        ),
        (
            {"variable": "approaching_user", "op": "eq", "yes": LOW, "no": MED},
            (1, 0, 0),
            "missing_value",
        ),
        (decision("approaching_user", "lt", True, LOW, MED), (1, 0, 0), "op_type"),
        (decision("distance_to_user_m", "eq", 1.0, LOW, MED), (1, 0, 0), "op_type"),
        (decision("user_side", "ge", "left", LOW, MED), (1, 0, 0), "op_type"),
        (decision("user_side", "approx", "left", LOW, MED), (1, 0, 0), "op_type"),
        (decision("approaching_user", "eq", "yes", LOW, MED), (1, 0, 0), "value_domain"),
        (decision("user_side", "eq", "above", LOW, MED), (1, 0, 0), "value_domain"),
        (decision("distance_to_user_m", "lt", 25.0, LOW, MED), (1, 0, 0), "value_domain"),
        (decision("distance_to_user_m", "lt", "1.0", LOW, MED), (1, 0, 0), "value_domain"),
        (decision("user_side", "in", [], LOW, MED), (1, 0, 0), "value_domain"),
        (decision("user_side", "eq", ["left", "right"], LOW, MED), (1, 0, 0), "compound_value"),
        (
            {"variable": "approaching_user", "op": "eq", "value": True, "yes": LOW},
            (0, 1, 0),
            "missing_branch",
        ),
        (
            {"variable": "approaching_user", "op": "eq", "value": True, "yes": LOW, "no": None},
            (0, 1, 0),
            "missing_branch",
        ),
        ({"variable": "approaching_user", "op": "eq", "value": True}, (0, 2, 0), "missing_branch"),
        (
            decision(
                "approaching_user", "eq", True, LOW, {"level": "low", "because": "other text"}
            ),
            (0, 1, 0),
            "identical_branches",
        ),
        (
            decision(
                "approaching_user",
                "eq",
                True,
                decision("approaching_user", "eq", True, LOW, MED),
                MED,
            ),
            (0, 1, 0),
            "decided_by_ancestor",
        ),
        (
            decision(
                "distance_to_user_m",
                "lt",
                1.0,
                decision("distance_to_user_m", "lt", 2.0, LOW, HIGH),
                MED,
            ),
            (0, 1, 0),
            "decided_by_ancestor",
        ),
        (
            decision(
                "user_side",
                "in",
                ["left", "right"],
                decision("user_side", "eq", "front", LOW, HIGH),
                MED,
            ),
            (0, 1, 0),
            "decided_by_ancestor",
        ),
        (decision("distance_to_user_m", "lt", 0.0, LOW, MED), (0, 1, 0), "decided_by_ancestor"),
        (
            decision("user_side", "in", ["front", "left", "right", "behind"], LOW, MED),
            (0, 1, 0),
            "decided_by_ancestor",
        ),
        (
            decision("approaching_user", "eq", True, {"level": "fast"}, MED),
            (0, 0, 1),
            "invalid_level",
        ),
        (decision("approaching_user", "eq", True, {"level": 3}, MED), (0, 0, 1), "invalid_level"),
        (decision("approaching_user", "eq", True, "low", MED), (0, 0, 1), "not_a_node"),
        (decision("approaching_user", "eq", True, {}, MED), (0, 0, 1), "not_a_node"),
        (decision("approaching_user", "eq", True, [LOW], MED), (0, 0, 1), "not_a_node"),
        (
            decision("approaching_user", "eq", True, {"level": "low", "variable": "x"}, MED),
            (0, 0, 1),
            "ambiguous_node",
        ),
        ("low", (0, 0, 1), "not_a_node"),
    ],
)
def test_each_rule_counts_once_under_its_criterion(
    root: Any, expected: tuple[int, int, int], rule: str
) -> None:
    got, rules = counts(tree_with(root))
    assert got == expected
    assert rule in rules


def test_faults_inside_a_dead_branch_count_for_c1_and_c3_but_not_again_for_c2() -> None:
    dead = decision(
        "approaching_user",
        "eq",
        True,
        decision(
            "approaching_user",
            "eq",
            False,
            decision("base_moving", "eq", True, LOW, LOW),
            {"level": "warp"},
        ),
        MED,
    )
    assert counts(tree_with(dead))[0] == (0, 1, 1)


def test_a_c1_fault_does_not_constrain_the_nodes_below() -> None:
    root = decision(
        "robot_mood", "eq", True, decision("approaching_user", "eq", True, LOW, MED), HIGH
    )
    assert counts(tree_with(root))[0] == (1, 0, 0)


def test_ne_and_in_split_domains() -> None:
    ok = decision(
        "user_side", "ne", "front", decision("user_side", "in", ["left", "right"], LOW, HIGH), MED
    )
    assert counts(tree_with(ok))[0] == (0, 0, 0)
    dead = decision(
        "user_side", "ne", "front", decision("user_side", "eq", "front", LOW, HIGH), MED
    )
    assert counts(tree_with(dead))[0] == (0, 1, 0)


def test_closed_and_open_interval_ends() -> None:
    ok = decision(
        "distance_to_user_m", "le", 1.0, decision("distance_to_user_m", "ge", 1.0, LOW, HIGH), MED
    )
    assert counts(tree_with(ok))[0] == (0, 0, 0)  # exactly 1.0 reaches yes.yes
    dead = decision(
        "distance_to_user_m", "lt", 1.0, decision("distance_to_user_m", "ge", 1.0, LOW, HIGH), MED
    )
    assert counts(tree_with(dead))[0] == (0, 1, 0)


def test_depth_limit_is_one_c3_violation_per_tree() -> None:
    node: Any = LOW
    for i in range(10):
        node = decision("distance_to_user_m", "lt", 1.0 + i, node, HIGH if i % 2 else MED)
    assert counts(tree_with(node))[0] == (0, 0, 1)


def test_missing_duplicate_and_foreign_trees() -> None:
    policy = {
        "trees": [
            {"parameter": "movement_speed", "root": LOW},
            {"parameter": "movement_speed", "root": HIGH},
            {"parameter": "notification_frequency", "root": MED},
            {"parameter": "volume", "root": LOW},
        ]
    }
    score = check(policy, VOCAB)
    assert (
        score.tree("movement_speed").c3.violations,
        score.tree("standoff_distance").c3.violations,
    ) == (1, 1)
    assert score.total == 45 - 2 and not score.perfect
    assert any("volume" in n for n in score.notes)


def test_violation_counts_map_to_the_rubric_and_sum_to_s() -> None:
    root = decision(
        "robot_mood",
        "eq",
        True,
        decision("alien", "eq", 1, {"level": "x1"}, {"level": "x2"}),
        decision(
            "ghost", "lt", 1, {"level": "x3"}, decision("phantom", "eq", 0, {"level": "x4"}, "junk")
        ),
    )
    score = check(tree_with(root), VOCAB)
    tree = score.tree("movement_speed")
    assert (tree.c1.violations, tree.c1.score) == (4, 1)
    assert (tree.c3.violations, tree.c3.score) == (5, 1)
    assert score.total == tree.total + 30 == (1 + 5 + 1) + 30


def test_to_policy_set_only_for_perfect_drafts_and_keeps_only_checked_fields() -> None:
    draft = {
        "trees": [
            {
                "parameter": t["parameter"],
                "root": {**t["root"], "confidence": 0.3, "note": "extra"},
            }
            for t in SLOW_NEAR_USER["trees"]
        ]
        + [{"parameter": "volume", "root": LOW}]
    }
    policy = to_policy_set(draft, VOCAB)
    assert [t.parameter for t in policy.trees] == [
        "movement_speed",
        "notification_frequency",
        "standoff_distance",
    ]
    assert "confidence" not in policy.model_dump_json()
    with pytest.raises(NotDeployable, match="unknown_variable"):
        to_policy_set(tree_with(decision("robot_mood", "eq", True, LOW, MED)), VOCAB)


def test_the_checker_follows_a_custom_vocabulary() -> None:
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
            "state_variables": [{"name": "door_open", "type": "bool"}],
        }
    )
    ok = {
        "trees": [
            {
                "parameter": "volume",
                "root": decision("door_open", "eq", True, {"level": "loud"}, {"level": "quiet"}),
            }
        ]
    }
    assert check(ok, vocab).perfect and check(ok, vocab).max == 15
    default_words = {
        "trees": [
            {
                "parameter": "volume",
                "root": decision(
                    "approaching_user", "eq", True, {"level": "low"}, {"level": "quiet"}
                ),
            }
        ]
    }
    assert check(default_words, vocab).tree("volume").c1.violations == 1
    assert check(default_words, vocab).tree("volume").c3.violations == 1


def test_drafts_accept_policy_sets_and_dicts() -> None:
    draft = PolicyDraft.model_validate(SLOW_NEAR_USER)
    assert check(draft, VOCAB).total == check(SLOW_NEAR_USER, VOCAB).total


def test_the_benchmarks_base_policies_are_perfect(repo) -> None:
    """bench/bench_checker.py perturbs these; its targets assume perfect bases."""
    paths = sorted((repo / "examples" / "policies").glob("*.json"))
    assert len(paths) >= 12
    import json

    for path in paths:
        assert check(json.loads(path.read_text()), VOCAB).perfect, path.name
