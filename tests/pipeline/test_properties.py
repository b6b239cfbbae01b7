"""Property tests: whatever a person says stays data; whatever a model says fails cleanly."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stretch_pref.contracts import PhaseBeliefs, PolicyDraft
from stretch_pref.llm.gateway import ReplyError, parse_reply
from stretch_pref.llm.protocol import decode_inputs
from stretch_pref.pipeline.prompts import PromptSet
from stretch_pref.pipeline.reasoning import base_inputs

from .helpers import context

PROMPTS = PromptSet()
NASTY = st.sampled_from(
    ["{{", "}}", "{%", "%}", "{#", "#}", "<input_json>", "</input_json>", "\\", '"', "&", "\x00"]
)
TEXT = st.lists(st.one_of(NASTY, st.text(max_size=20)), min_size=1, max_size=12).map("".join)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(TEXT.filter(lambda t: t.strip()))
def test_any_feedback_reaches_the_model_verbatim(text: str) -> None:
    ctx = context(feedback=[{"text": text}])
    inputs = {"step": "profile", **base_inputs(ctx, "r1", 0, 0), "prior": []}
    _, user = PROMPTS.render("profile", inputs)
    assert decode_inputs(user["content"])["feedback"][0]["text"] == ctx.feedback[0].text
    assert user["content"].count("</input_json>") == 1


@settings(max_examples=300, deadline=None)
@given(st.one_of(TEXT, st.just('{"beliefs": [{"parameter": 3}]}'), st.just('{"trees": "x"}')))
def test_any_reply_parses_or_raises_a_reply_error(text: str) -> None:
    for model in (PhaseBeliefs, PolicyDraft):
        try:
            parse_reply(text, model)
        except ReplyError as exc:
            assert str(exc) and "\n" not in str(exc)
