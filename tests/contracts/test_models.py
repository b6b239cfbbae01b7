"""The payload models: defaults, strict validation, clear messages, schemas in sync."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from stretch_pref.contracts import (
    SCHEMA_MODELS,
    Context,
    CriterionScore,
    Leaf,
    PolicyDraft,
    PolicyScore,
    PolicySet,
    StateVariable,
    TaskState,
    one_line_error,
    score_for,
)
from stretch_pref.contracts.schemas import stale_schemas
from stretch_pref.defaults import default_parameters, default_state_variables, default_task

MINIMAL = {
    "user_id": "P01",
    "background": {"diagnosis": "ALS"},
    "feedback": [{"text": "It was too fast when it came toward me."}],
}


def test_minimal_context_gets_the_default_task_parameters_and_vocabulary() -> None:
    ctx = Context.model_validate(MINIMAL)
    assert [p.id for p in ctx.phases] == [
        "navigate_to_counter",
        "grasp_object",
        "transport_object",
        "approach_user",
        "place_object",
        "retreat",
        "return_home",
    ]
    assert [p.name for p in ctx.params] == [
        "movement_speed",
        "notification_frequency",
        "standoff_distance",
    ]
    assert all(p.levels == ["low", "medium", "high"] and p.default == "medium" for p in ctx.params)
    phase_var = next(v for v in ctx.variables if v.name == "task_phase")
    assert phase_var.values == [p.id for p in ctx.phases]
    assert {v.name for v in ctx.variables} >= {
        "carrying_object",
        "object_name",
        "approaching_user",
        "user_side",
        "distance_to_user_m",
        "arm_extended",
        "base_moving",
        "in_user_view",
    }


def test_background_keeps_free_form_keys_as_notes() -> None:
    ctx = Context.model_validate({**MINIMAL, "background": {"diagnosis": "C5 SCI", "pet": "a cat"}})
    assert ctx.background.model_extra == {"pet": "a cat"}


def test_a_context_may_bring_its_own_task_and_vocabulary() -> None:
    ctx = Context.model_validate(
        {
            **MINIMAL,
            "task": {"id": "laundry", "phases": [{"id": "fetch"}, {"id": "fold"}]},
            "parameters": [
                {
                    "name": "arm_speed",
                    "levels": ["slow", "fast"],
                    "default": "slow",
                    "safe_level": "slow",
                }
            ],
            "state_variables": [
                {"name": "task_phase", "type": "enum", "values_from_task": True},
                {"name": "holding", "type": "bool"},
            ],
            "feedback": [{"text": "folding was rushed", "phase": "fold"}],
        }
    )
    assert ctx.variables[0].values == ["fetch", "fold"]
    assert ctx.vocabulary().parameter_map()["arm_speed"].safe_level == "slow"


@pytest.mark.parametrize(
    ("patch", "needle"),
    [
        ({"feedback": []}, "feedback"),
        ({"feedback": [{"text": "   "}]}, "feedback.0.text"),
        ({"feedback": [{"text": "ok", "phase": "dancing"}]}, "'dancing' is not a task phase"),
        ({"user_id": ""}, "user_id"),
        ({"background": {}}, "background.diagnosis"),
        ({"surprise": 1}, "surprise"),
        ({"feedback": [{"text": "x" * 20_001}]}, "feedback.0.text"),
        (
            {
                "parameters": [
                    {"name": "speed", "levels": ["a", "b"], "default": "c", "safe_level": "a"}
                ]
            },
            "default 'c' is not one of",
        ),
    ],
)
def test_invalid_contexts_fail_with_a_message_naming_the_problem(patch: dict, needle: str) -> None:
    with pytest.raises(ValidationError) as info:
        Context.model_validate({**MINIMAL, **patch})
    line = one_line_error(info.value, "context")
    assert "\n" not in line
    assert needle in line


def test_total_feedback_is_bounded() -> None:
    many = [{"text": "y" * 19_000} for _ in range(6)]
    with pytest.raises(ValidationError, match="more than 100000"):
        Context.model_validate({**MINIMAL, "feedback": many})


def test_state_variable_domains() -> None:
    dist = StateVariable(name="d", type="float", min=0.0, max=20.0)
    assert dist.accepts(0.0) and dist.accepts(3) and not dist.accepts(20.5)
    assert not dist.accepts(True) and not dist.accepts("1.0") and not dist.accepts(float("nan"))
    flag = StateVariable(name="f", type="bool")
    assert flag.accepts(False) and not flag.accepts(0)
    side = StateVariable(name="s", type="enum", values=["left", "right"])
    assert side.accepts("left") and not side.accepts("up")
    with pytest.raises(ValidationError, match="needs values"):
        StateVariable(name="e", type="enum")
    with pytest.raises(ValidationError, match="only a number has min/max"):
        StateVariable(name="b", type="bool", min=0)


def test_policy_set_is_strict_but_a_draft_takes_any_tree_shape() -> None:
    broken = {"trees": [{"parameter": "movement_speed", "root": {"variable": "x", "yes": "low"}}]}
    with pytest.raises(ValidationError):
        PolicySet.model_validate(broken)
    assert PolicyDraft.model_validate(broken).trees[0].root == {"variable": "x", "yes": "low"}
    with pytest.raises(ValidationError, match="more than one tree"):
        PolicySet.model_validate(
            {
                "trees": [
                    {"parameter": "a", "root": {"level": "low"}},
                    {"parameter": "a", "root": {"level": "low"}},
                ]
            }
        )


def test_drafts_too_big_or_too_deep_are_refused() -> None:
    node: dict = {"level": "low"}
    for _ in range(70):
        node = {"variable": "v", "op": "eq", "value": True, "yes": node, "no": {"level": "low"}}
    with pytest.raises(ValidationError, match="nested deeper"):
        PolicyDraft.model_validate({"trees": [{"parameter": "p", "root": node}]})


def test_policy_id_is_a_content_hash() -> None:
    a = PolicySet.model_validate({"trees": [{"parameter": "p", "root": {"level": "low"}}]})
    b = PolicySet.model_validate({"trees": [{"parameter": "p", "root": {"level": "low"}}]})
    c = PolicySet.model_validate({"trees": [{"parameter": "p", "root": {"level": "high"}}]})
    assert a.policy_id() == b.policy_id() != c.policy_id()


@pytest.mark.parametrize(("violations", "score"), [(0, 5), (1, 4), (2, 3), (3, 2), (4, 1), (9, 1)])
def test_the_papers_rubric(violations: int, score: int) -> None:
    assert score_for(violations) == score
    assert CriterionScore.of(violations).score == score


def test_scores_must_add_up() -> None:
    with pytest.raises(ValidationError, match="does not match"):
        CriterionScore(violations=2, score=5)
    with pytest.raises(ValidationError, match="not the sum"):
        PolicyScore(judge="x", trees=[], total=3, max=0)


def test_task_state_refuses_non_scalar_values() -> None:
    with pytest.raises(ValidationError):
        TaskState.model_validate(
            {"stamp": 0.0, "seq": 0, "state": {"carrying_object": {"nested": 1}}}
        )
    with pytest.raises(ValidationError):
        Leaf.model_validate({"level": "low", "extra": 1})


def test_defaults_are_copies() -> None:
    default_parameters()[0].levels.append("warp")
    assert default_parameters()[0].levels == ["low", "medium", "high"]
    assert len(default_task().phases) == 7
    assert len(default_state_variables()) == 9


def test_every_model_has_a_schema_and_msg_schemas_is_up_to_date(repo) -> None:
    assert len(SCHEMA_MODELS) >= 20
    stale = stale_schemas(repo / "msg_schemas")
    assert stale == [], f"run `make schemas`: stale {stale}"
