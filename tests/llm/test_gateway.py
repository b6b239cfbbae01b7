"""The gateway through the real litellm path, with a fake provider at the network boundary."""

from __future__ import annotations

import asyncio
import json
from collections.abc import Callable

import pytest
from pydantic import BaseModel, ConfigDict

from stretch_pref.llm.errors import (
    LLMCallError,
    LLMConfigError,
    LLMRateLimited,
    LLMReplyInvalid,
    LLMTimeout,
    LLMUnavailable,
)
from stretch_pref.llm.fake import FakeCall, FakeProvider
from stretch_pref.llm.gateway import Gateway, ModelSpec, RetryPolicy, parse_reply
from stretch_pref.llm.lite import litellm
from stretch_pref.llm.protocol import encode_inputs
from stretch_pref.llm.providers import FunctionProvider, register_provider
from stretch_pref.llm.replay import call_key


class Reply(BaseModel):
    model_config = ConfigDict(extra="forbid")
    level: str
    count: int


SPEC = ModelSpec(model="fake/m", timeout_s=5.0)


def messages(candidate: int = 0, text: str = "hello") -> list[dict[str, str]]:
    inputs = {"step": "judge", "request_id": "r1", "candidate": candidate, "text": text}
    return [
        {"role": "system", "content": "You answer in JSON."},
        {"role": "user", "content": "Do it.\n" + encode_inputs(inputs)},
    ]


def gateway(**kwargs: object) -> tuple[Gateway, list[float]]:
    delays: list[float] = []

    async def sleep(s: float) -> None:
        delays.append(s)

    retry = kwargs.pop("retry", RetryPolicy(max_retries=3, max_reasks=2, backoff_s=0.5))
    return Gateway(retry=retry, sleep=sleep, jitter_seed=1, **kwargs), delays  # type: ignore[arg-type]


async def ask(gw: Gateway, candidate: int = 0, spec: ModelSpec = SPEC, **kw: object) -> Reply:
    return await gw.complete(
        spec, Reply, messages(candidate), request_id="r1", step="judge", candidate=candidate, **kw
    )  # type: ignore[arg-type]


def scripted(*replies: object) -> Callable[[FakeCall], object]:
    """A behaviour answering call k with replies[k] (the last one repeats)."""
    seen: list[int] = []

    def behaviour(call: FakeCall) -> object:
        seen.append(1)
        reply = replies[min(len(seen), len(replies)) - 1]
        if isinstance(reply, BaseException):
            raise reply
        return reply

    return behaviour


OK = {"level": "low", "count": 2}


def test_valid_reply_is_parsed_and_traced(fake: FakeProvider) -> None:
    fake.behaviour = scripted(OK)
    gw, _ = gateway()
    out = asyncio.run(ask(gw))
    assert out == Reply(level="low", count=2)
    [trace] = gw.traces
    assert trace.outcome == "ok" and trace.backend == "litellm" and trace.model == "fake/m"
    assert trace.step == "judge" and trace.candidate == 0 and trace.attempt == 1
    assert json.loads(trace.response) == OK
    assert trace.prompt_tokens > 0 and trace.completion_tokens > 0
    assert trace.key == call_key("judge", "fake/m", messages(0))
    assert gw.stats.calls == 1


def test_response_format_reaches_the_provider_as_json_schema(fake: FakeProvider) -> None:
    seen: dict[str, object] = {}

    class Spy(FakeProvider):
        async def acompletion(self, model, messages, *args, **kwargs):  # type: ignore[no-untyped-def,override]
            seen.update(kwargs["optional_params"])
            return await super().acompletion(model, messages, *args, **kwargs)

    register_provider("fake", Spy(scripted(OK)))
    asyncio.run(ask(gateway()[0]))
    schema = seen["response_format"]["json_schema"]["schema"]  # type: ignore[index]
    assert set(schema["required"]) == {"level", "count"}


@pytest.mark.parametrize(
    "bad",
    [
        "I'm sorry, but I can't help with that request.",  # refusal text
        '{"level": "low", "count": ',  # truncated
        "not json at all",
        '{"level": "low"}',  # wrong schema: missing field
        '{"level": "low", "count": "two"}',  # wrong type
        '{"level": "low", "count": 1, "extra": true}',  # unknown key
        "",  # empty
    ],
)
def test_malformed_reply_is_reasked_with_the_error(fake: FakeProvider, bad: str) -> None:
    fake.behaviour = scripted(bad, OK)
    gw, _ = gateway()
    assert asyncio.run(ask(gw)) == Reply(level="low", count=2)
    assert [t.outcome for t in gw.traces] == ["invalid", "ok"]
    reask = fake.stats.calls[1].messages
    assert reask[-2] == {"role": "assistant", "content": bad}
    assert reask[-1]["role"] == "user"
    assert "could not be used" in reask[-1]["content"]
    assert gw.traces[0].error and gw.traces[0].error in reask[-1]["content"]


def test_persistent_bad_reply_ends_in_one_typed_error(fake: FakeProvider) -> None:
    fake.behaviour = scripted('{"level": "low"}')
    gw, _ = gateway(retry=RetryPolicy(max_reasks=2))
    with pytest.raises(LLMReplyInvalid) as info:
        asyncio.run(ask(gw))
    assert info.value.attempts == 3 and len(fake.stats.calls) == 3
    assert "count" in str(info.value) and "\n" not in str(info.value)
    assert not info.value.fatal


def test_fenced_or_wrapped_json_is_accepted() -> None:
    assert parse_reply('```json\n{"level": "a", "count": 1}\n```', Reply).count == 1
    assert parse_reply('Here it is: {"level": "a", "count": 1} done', Reply).level == "a"


def test_semantic_validation_failure_is_reasked(fake: FakeProvider) -> None:
    fake.behaviour = scripted({"level": "warp", "count": 1}, OK)

    def validate(r: Reply) -> None:
        if r.level not in ("low", "high"):
            raise ValueError(f"level {r.level!r} does not exist")

    gw, _ = gateway()
    assert asyncio.run(ask(gw, validate=validate)).level == "low"
    assert "'warp' does not exist" in fake.stats.calls[1].messages[-1]["content"]


def test_rate_limit_is_retried_with_backoff(fake: FakeProvider) -> None:
    limit = litellm.RateLimitError(message="slow down", llm_provider="fake", model="m")
    fake.behaviour = scripted(limit, limit, OK)
    gw, delays = gateway()
    assert asyncio.run(ask(gw)).count == 2
    assert [t.outcome for t in gw.traces] == ["rate_limited", "rate_limited", "ok"]
    assert len(delays) == 2 and delays[1] > delays[0] > 0


def test_rate_limit_forever_ends_in_rate_limited(fake: FakeProvider) -> None:
    fake.behaviour = scripted(litellm.RateLimitError(message="no", llm_provider="fake", model="m"))
    gw, delays = gateway(retry=RetryPolicy(max_retries=2))
    with pytest.raises(LLMRateLimited) as info:
        asyncio.run(ask(gw))
    assert info.value.attempts == 3 and len(delays) == 2
    assert isinstance(info.value, LLMUnavailable) and not info.value.fatal


@pytest.mark.parametrize(
    "error",
    [
        litellm.InternalServerError(message="boom", llm_provider="fake", model="m"),
        litellm.ServiceUnavailableError(message="down", llm_provider="fake", model="m"),
        litellm.APIConnectionError(message="reset", llm_provider="fake", model="m"),
    ],
)
def test_server_errors_are_retried(fake: FakeProvider, error: Exception) -> None:
    fake.behaviour = scripted(error, OK)
    gw, delays = gateway()
    assert asyncio.run(ask(gw)).count == 2 and len(delays) == 1


def test_timeout_is_retried_then_typed(fake: FakeProvider) -> None:
    fake.latency_s = 2.0
    gw, delays = gateway(retry=RetryPolicy(max_retries=1))
    with pytest.raises(LLMTimeout):
        asyncio.run(ask(gw, spec=ModelSpec(model="fake/m", timeout_s=0.05)))
    assert [t.outcome for t in gw.traces] == ["timeout", "timeout"] and len(delays) == 1


def test_provider_timeout_exception_is_a_timeout(fake: FakeProvider) -> None:
    fake.behaviour = scripted(litellm.Timeout(message="slow", model="m", llm_provider="fake"), OK)
    gw, _ = gateway()
    assert asyncio.run(ask(gw)).count == 2
    assert gw.traces[0].outcome == "timeout"


def test_bad_credentials_are_fatal_and_keys_never_leak(
    fake: FakeProvider, monkeypatch: pytest.MonkeyPatch
) -> None:
    planted = "sk-planted-9f8e7d6c5b4a39281726354"
    monkeypatch.setenv("OPENAI_API_KEY", planted)
    monkeypatch.setenv("MY_SERVICE_TOKEN", "tok-planted-abcdef123456")
    fake.behaviour = scripted(
        litellm.AuthenticationError(
            message=f"Incorrect API key provided: {planted}; token tok-planted-abcdef123456",
            llm_provider="fake",
            model="m",
        )
    )
    gw, delays = gateway()
    with pytest.raises(LLMConfigError) as info:
        asyncio.run(ask(gw))
    assert info.value.fatal and not delays and len(fake.stats.calls) == 1
    dumped = str(info.value) + "".join(t.model_dump_json() for t in gw.traces)
    assert "Incorrect API key" in dumped
    assert planted not in dumped and "tok-planted-abcdef123456" not in dumped
    assert "[REDACTED]" in dumped


def test_a_key_in_a_reply_or_prompt_is_redacted_in_the_trace(
    fake: FakeProvider, monkeypatch: pytest.MonkeyPatch
) -> None:
    planted = "AIzaPlantedKey0123456789abcdefXYZ"
    monkeypatch.setenv("GEMINI_API_KEY", planted)
    fake.behaviour = scripted(f"my key is {planted}", OK)
    gw, _ = gateway()
    asyncio.run(
        gw.complete(
            SPEC,
            Reply,
            [{"role": "user", "content": f"use {planted}\n" + encode_inputs({"step": "judge"})}],
            request_id="r1",
            step="judge",
        )
    )
    text = "".join(t.model_dump_json() for t in gw.traces)
    assert planted not in text and text.count("[REDACTED]") >= 3


def test_concurrency_limit_bounds_calls_in_flight(fake: FakeProvider) -> None:
    fake.behaviour = scripted(OK)
    fake.latency_s = 0.03
    gw, _ = gateway(max_concurrency=3)

    async def many() -> None:
        await asyncio.gather(*(ask(gw, candidate=i) for i in range(12)))

    asyncio.run(many())
    assert fake.stats.peak == 3 and gw.limiter.peak == 3 and len(fake.stats.calls) == 12


def test_waiting_calls_are_served_lowest_candidate_first(fake: FakeProvider) -> None:
    fake.behaviour = scripted(OK)
    fake.latency_s = 0.01
    gw, _ = gateway(max_concurrency=1)

    async def many() -> None:
        await asyncio.gather(*(ask(gw, candidate=i) for i in (5, 3, 9, 1, 7)))

    asyncio.run(many())
    order = [c.candidate for c in fake.stats.calls]
    assert order[0] == 5 and order[1:] == [1, 3, 7, 9]


def test_trace_callback_sees_every_attempt(fake: FakeProvider) -> None:
    fake.behaviour = scripted("nope", OK)
    seen = []
    gw, _ = gateway(on_trace=seen.append)
    asyncio.run(ask(gw))
    assert [t.outcome for t in seen] == ["invalid", "ok"] and seen == gw.traces


def test_a_failing_trace_sink_does_not_fail_the_call(fake: FakeProvider) -> None:
    fake.behaviour = scripted(OK)

    def sink(_: object) -> None:
        raise RuntimeError("bus down")

    gw, _ = gateway(on_trace=sink)
    assert asyncio.run(ask(gw)).count == 2


def test_function_provider_errors_are_one_failed_call() -> None:
    def respond(inputs: dict) -> dict:
        raise KeyError("no rule")

    register_provider("algo", FunctionProvider(respond, "algo"))
    gw, delays = gateway()
    with pytest.raises(LLMCallError) as info:
        asyncio.run(ask(gw, spec=ModelSpec(model="algo/x")))
    assert "no rule" in str(info.value) and not delays and not info.value.fatal


def test_function_provider_answers_from_decoded_inputs() -> None:
    register_provider("algo", FunctionProvider(lambda i: {"level": i["text"], "count": 7}, "algo"))
    gw, _ = gateway()
    out = asyncio.run(ask(gw, spec=ModelSpec(model="algo/x")))
    assert out == Reply(level="hello", count=7)


def test_a_long_lived_gateway_keeps_only_the_newest_traces(fake: FakeProvider) -> None:
    fake.behaviour = scripted(OK)
    gw, _ = gateway(max_kept_traces=10)

    async def many() -> None:
        for i in range(25):
            await ask(gw, candidate=i)

    asyncio.run(many())
    assert 9 <= len(gw.traces) <= 10 and gw.traces[-1].candidate == 24
