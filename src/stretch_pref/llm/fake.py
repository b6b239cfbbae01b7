"""A scripted stand-in for a model at the network boundary, for tests and benchmarks.

``FakeProvider`` is a litellm CustomLLM: the real litellm path runs (``acompletion`` with
``response_format``, exception mapping), only the network is replaced. By default it
answers every step with a valid, simple reply built from the decoded inputs
(``valid_reply``); a ``behaviour`` function can return other text, a dict, or raise
(litellm.RateLimitError, litellm.Timeout, ...) per call. It can sleep a fixed latency,
and it counts calls and the peak number in flight.
"""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from stretch_pref.llm.lite import CustomLLM, ModelResponse
from stretch_pref.llm.providers import fill_response, register_provider, step_inputs


@dataclass
class FakeCall:
    step: str
    candidate: int | None
    phase: str | None
    attempt: int
    inputs: dict[str, Any]
    messages: list[dict[str, Any]]
    model: str
    started: float


Behaviour = Callable[[FakeCall], Any]


def _leaf(level: str, because: str = "") -> dict[str, Any]:
    return {"level": level, "because": because} if because else {"level": level}


def _question(cond: dict[str, Any]) -> str:
    return cond.get("text") or f"Is {cond['variable']} {cond['op']} {cond['value']}?"


def belief_tree(belief: dict[str, Any]) -> dict[str, Any]:
    """A belief's DEFAULT / IF-THEN as a tree: each exception a chain of atomic decisions."""
    because = belief.get("because", {}).get("text", "")
    node: dict[str, Any] = _leaf(belief["default"], because)
    for exc in reversed(belief.get("exceptions", [])):
        yes: dict[str, Any] = _leaf(exc["then"], exc.get("text", "") or because)
        for cond in reversed(exc["when"]):
            yes = {
                "question": _question(cond),
                "variable": cond["variable"],
                "op": cond["op"],
                "value": cond["value"],
                "yes": yes,
                "no": node,
            }
        node = yes
    return node


def valid_reply(inputs: dict[str, Any]) -> dict[str, Any]:
    """A well-formed reply for any step (simple, not clever: a test double)."""
    step = inputs["step"]
    if step == "profile":
        fb = inputs["feedback"][0]
        return {
            "phase": inputs["phase"]["id"],
            "entries": [
                {
                    "domain": "client_factors",
                    "subcategory": "values and beliefs",
                    "finding": "The person commented on the robot's behaviour.",
                    "evidence": [{"quote": fb["text"][:200], "source": f"feedback[{fb['index']}]"}],
                }
            ],
            "summary": f"Profile for {inputs['phase']['id']}.",
        }
    if step == "belief":
        if inputs["phase"]["index"] != 0:
            return {"beliefs": []}
        variables = {v["name"]: v for v in inputs["state_variables"]}
        beliefs = []
        for k, p in enumerate(inputs["parameters"]):
            exceptions = []
            if k == 0 and variables.get("approaching_user", {}).get("type") == "bool":
                low = p["levels"][0] if p["levels"][0] != p["default"] else p["levels"][-1]
                exceptions.append(
                    {
                        "when": [{"variable": "approaching_user", "op": "eq", "value": True}],
                        "then": low,
                    }
                )
            beliefs.append(
                {
                    "parameter": p["name"],
                    "default": p["default"],
                    "exceptions": exceptions,
                    "because": {
                        "text": "The person said so.",
                        "domains": ["client_factors"],
                        "quotes": [inputs["feedback"][0]["text"][:200]],
                    },
                }
            )
        return {"beliefs": beliefs}
    if step == "mapping":
        return {
            "trees": [
                {"parameter": b["parameter"], "root": belief_tree(b)} for b in inputs["beliefs"]
            ]
        }
    if step == "judge":
        zero = {"violations": 0, "rationale": "none found"}
        return {
            "trees": [
                {"parameter": p["name"], "c1": zero, "c2": zero, "c3": zero}
                for p in inputs["parameters"]
            ]
        }
    raise ValueError(f"unknown step {step!r}")


@dataclass
class FakeStats:
    calls: list[FakeCall] = field(default_factory=list)
    in_flight: int = 0
    peak: int = 0


class FakeProvider(CustomLLM):
    """Answers ``<name>/<model>`` calls after ``latency_s`` with ``behaviour(call)``.

    ``behaviour`` returns a dict (sent as JSON), a str (sent as is) or None (the default
    valid reply), or raises an exception (litellm maps it like a provider's error).
    """

    def __init__(self, behaviour: Behaviour | None = None, *, latency_s: float = 0.0) -> None:
        super().__init__()
        self.behaviour = behaviour
        self.latency_s = latency_s
        self.stats = FakeStats()

    def _call(self, model: str, messages: list[dict[str, Any]]) -> FakeCall:
        inputs = step_inputs(messages)
        attempt = 1 + sum(1 for m in messages if m.get("role") == "assistant")
        phase = inputs.get("phase", {}).get("id") if isinstance(inputs.get("phase"), dict) else None
        call = FakeCall(
            inputs["step"],
            inputs.get("candidate"),
            phase,
            attempt,
            inputs,
            messages,
            model,
            time.time(),
        )
        self.stats.calls.append(call)
        return call

    def _content(self, call: FakeCall) -> str:
        reply = self.behaviour(call) if self.behaviour is not None else None
        if reply is None:
            reply = valid_reply(call.inputs)
        return reply if isinstance(reply, str) else json.dumps(reply)

    async def acompletion(
        self, model: str, messages: list, *args: Any, **kwargs: Any
    ) -> ModelResponse:  # type: ignore[override]
        call = self._call(model, messages)
        self.stats.in_flight += 1
        self.stats.peak = max(self.stats.peak, self.stats.in_flight)
        try:
            if self.latency_s:
                await asyncio.sleep(self.latency_s)
            content = self._content(call)
        finally:
            self.stats.in_flight -= 1
        prompt_tokens = sum(len(str(m.get("content", ""))) for m in messages) // 4
        return fill_response(
            kwargs["model_response"],
            content,
            prompt_tokens=prompt_tokens,
            completion_tokens=len(content) // 4,
        )

    def completion(self, model: str, messages: list, *args: Any, **kwargs: Any) -> ModelResponse:  # type: ignore[override]
        call = self._call(model, messages)
        if self.latency_s:
            time.sleep(self.latency_s)
        content = self._content(call)
        return fill_response(kwargs["model_response"], content)


def install_fake(
    name: str = "fake", behaviour: Behaviour | None = None, *, latency_s: float = 0.0
) -> FakeProvider:
    """Register a FakeProvider as ``name/...`` and return it."""
    provider = FakeProvider(behaviour, latency_s=latency_s)
    register_provider(name, provider)
    return provider
