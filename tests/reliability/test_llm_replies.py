"""Every LLM reply, fuzzed at the litellm boundary, through a whole personalization.

A FakeProvider (a litellm CustomLLM: the real acompletion path, only the network replaced)
answers one step of every candidate with a hypothesis-drawn reply: the valid reply with
fields replaced, dropped or added (levels and variables that do not exist, wrong types,
huge and deeply nested values), arbitrary JSON, prose, truncated or byte-flipped text. The
other steps answer validly. Whatever comes back, the personalization must end deployed or
flagged for review (never an exception), and a deployed policy must be checker-perfect
with only the levels of the vocabulary.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stretch_pref.contracts import Context
from stretch_pref.defaults import default_vocabulary
from stretch_pref.llm.fake import FakeCall, FakeProvider, install_fake, valid_reply
from stretch_pref.llm.lite import litellm
from stretch_pref.pipeline.personalize import run_personalization
from stretch_pref.pipeline.settings import Settings
from stretch_pref.policy.checker import check
from tests.reliability.ledger import Ledger
from tests.reliability.payloads import json_values, mutated, weird_values

STEPS = ["profile", "belief", "mapping", "judge"]
VOCAB = default_vocabulary()
LEVELS = {p.name: set(p.levels) for p in VOCAB.parameters}
CONTEXT = Context.model_validate(
    {
        "request_id": "fuzz-replies",
        "user_id": "P-fuzz",
        "background": {"diagnosis": "ALS"},
        "feedback": [{"text": "Too fast near me.", "phase": "approach_user"}],
    }
)
SAMPLE_INPUTS: dict[str, dict[str, Any]] = {}


def _replies(step: str) -> st.SearchStrategy[Any]:
    seed = SAMPLE_INPUTS[step]
    valid = valid_reply(seed)
    return st.one_of(
        mutated(valid).map(json.dumps),
        json_values.map(json.dumps),
        weird_values.map(lambda v: v if isinstance(v, str) else json.dumps(v)),
        st.text(max_size=300),
        mutated(valid).map(lambda d: f"Sure! Here is the JSON:\n```json\n{json.dumps(d)}\n```"),
        mutated(valid).map(lambda d: json.dumps(d)[: max(1, len(json.dumps(d)) // 2)]),
    )


@pytest.fixture(scope="module")
def provider() -> Iterator[FakeProvider]:
    saved = list(litellm.custom_provider_map)
    fake = install_fake("fuzzreply")

    def record(call: FakeCall) -> None:
        SAMPLE_INPUTS.setdefault(call.step, call.inputs)

    fake.behaviour = record  # type: ignore[assignment]
    run_personalization(CONTEXT, _settings())  # the real inputs of every step, as seeds
    assert set(SAMPLE_INPUTS) == set(STEPS)
    yield fake
    litellm.custom_provider_map = saved


def _settings() -> Settings:
    return Settings(
        model="fuzzreply/m",
        judge_model="fuzzreply/judge",
        n_candidates=1,
        max_reasks=1,
        max_retries=0,
        backoff_s=0.0,
    )


def _assert_safe(result: Any) -> None:
    assert result.status in ("deployed", "review_required")
    if result.status == "deployed":
        assert result.policy is not None and check(result.policy, VOCAB).perfect
        for tree in result.policy.model_dump(mode="json")["trees"]:
            stack = [tree["root"]]
            while stack:
                node = stack.pop()
                if "level" in node:
                    assert node["level"] in LEVELS[tree["parameter"]]
                else:
                    stack += [node["yes"], node["no"]]
    else:
        assert result.selection.reasons or result.selection.candidates


@pytest.mark.parametrize("step", STEPS)
def test_any_reply_ends_deployed_and_perfect_or_flagged(
    provider: FakeProvider, step: str, ledger: Ledger
) -> None:
    tried = 0

    @settings(
        max_examples=20,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(reply=_replies(step))
    def one(reply: str) -> None:
        nonlocal tried

        def behaviour(call: FakeCall) -> Any:
            return reply if call.step == step else None

        provider.behaviour = behaviour
        _assert_safe(run_personalization(CONTEXT, _settings()))
        tried += 1

    one()
    ledger.inputs(f"LLM replies: {step} step (fake provider at the litellm boundary)", tried)
