"""litellm custom providers: the offline reasoner (and the hook tests and the bench use).

``offline/otpf-rules`` is reached with ``litellm.acompletion(model="offline/otpf-rules")``
like any model, so the prompts, parsing, validation, tracing and selection run exactly as
with a real one. It is not an LLM: it decodes the step's inputs from the user prompt
(``decode_inputs``) and runs the deterministic algorithm of ``stretch_pref.llm.offline``.
Its traces say backend "offline", and it reports no tokens because it reads none.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

from stretch_pref.errors import InputError
from stretch_pref.llm.lite import CustomLLM, ModelResponse, Usage, litellm
from stretch_pref.llm.protocol import OPEN, decode_inputs

OFFLINE_PROVIDER = "offline"


def register_provider(name: str, handler: CustomLLM) -> None:
    """Make ``name/<anything>`` model strings reach ``handler`` (replacing an earlier one)."""
    litellm.custom_provider_map = [
        *(p for p in litellm.custom_provider_map if p["provider"] != name),
        {"provider": name, "custom_handler": handler},
    ]


def step_inputs(messages: list[dict[str, Any]]) -> dict[str, Any]:
    """The inputs of the latest user message that carries an ``<input_json>`` block.

    A re-ask appends a user message without one; the inputs are still the original ones.
    """
    for message in reversed(messages):
        content = message.get("content")
        if message.get("role") == "user" and isinstance(content, str) and OPEN in content:
            return decode_inputs(content)
    raise InputError("no user message carries an <input_json> block")


def fill_response(
    model_response: ModelResponse,
    content: str,
    *,
    prompt_tokens: int = 0,
    completion_tokens: int = 0,
) -> ModelResponse:
    """Put ``content`` into litellm's response object, with the given token counts."""
    model_response.choices[0].message.content = content  # type: ignore[union-attr]
    model_response.choices[0].finish_reason = "stop"
    model_response.usage = Usage(  # type: ignore[attr-defined]
        prompt_tokens=prompt_tokens,
        completion_tokens=completion_tokens,
        total_tokens=prompt_tokens + completion_tokens,
    )
    return model_response


class FunctionProvider(CustomLLM):
    """A custom provider answering with ``respond(inputs) -> dict`` over the decoded inputs.

    Errors of the algorithm become litellm.BadRequestError: not retried, and reported as a
    failed call of that candidate like any provider's 400.
    """

    def __init__(self, respond: Callable[[dict[str, Any]], dict[str, Any]], provider: str) -> None:
        super().__init__()
        self._respond = respond
        self._provider = provider

    def _answer(
        self, model: str, messages: list[dict[str, Any]], model_response: ModelResponse
    ) -> ModelResponse:
        try:
            reply = self._respond(step_inputs(messages))
            content = json.dumps(reply, ensure_ascii=False)
        except Exception as exc:
            raise litellm.BadRequestError(
                message=f"{self._provider} backend failed: {type(exc).__name__}: {exc}",
                model=model,
                llm_provider=self._provider,
            ) from None
        return fill_response(model_response, content)

    def completion(self, model: str, messages: list, *args: Any, **kwargs: Any) -> ModelResponse:  # type: ignore[override]
        return self._answer(model, messages, kwargs["model_response"])

    async def acompletion(
        self, model: str, messages: list, *args: Any, **kwargs: Any
    ) -> ModelResponse:  # type: ignore[override]
        return self._answer(model, messages, kwargs["model_response"])


def _offline_respond(inputs: dict[str, Any]) -> dict[str, Any]:
    from stretch_pref.llm.offline import (
        respond,  # imported on first use: another module's algorithm
    )

    return respond(inputs)


def register_offline() -> None:
    """Register ``offline/...`` (idempotent)."""
    register_provider(OFFLINE_PROVIDER, FunctionProvider(_offline_respond, OFFLINE_PROVIDER))
