"""What the three LLM nodes share: pipeline settings from ROS parameters, one gateway whose
traces go to /pref/llm_calls, an asyncio loop beside the rclpy executor, and per-request
bookkeeping (contexts by request_id, cancellation, decided requests).

Parameters (declared by every LLM node):
    model (str, ""): litellm model string for reasoning and mapping; "" = the built-in
        offline backend (a deterministic algorithm, not an LLM).
    judge_model (str, ""): the LLM judge's model; "" = the deterministic checker alone.
    api_base, judge_api_base (str, ""): OpenAI-compatible servers (vLLM, llama.cpp, Ollama).
    timeout_s (double, 120), max_concurrency (int, 16), max_retries (int, 3),
    max_reasks (int, 2), temperature (double, -1 = the model's default),
    seed (int, -1 = none), n_candidates (int, 10: when a context names none),
    prompts_dir (str, "" = the packaged prompts/).
API keys are never parameters: litellm reads them from the environment.
"""

from __future__ import annotations

import asyncio
import threading
import time
from collections import OrderedDict
from collections.abc import Coroutine
from concurrent.futures import Future
from typing import Any

from rclpy.node import Node

from stretch_pref.contracts import Cancel, Context, LLMCallTrace, SelectionResult
from stretch_pref.nodes.common import (
    ErrorReporter,
    JsonPublisher,
    StatusPublisher,
    declare,
    in_range,
    json_subscription,
    startup_errors,
    wall_timer,
)

#: Requests remembered (contexts, decisions); older ones are forgotten first.
MAX_REQUESTS = 256
#: Messages held per request whose context has not arrived (candidate indices go to 1000).
MAX_PENDING_PER_REQUEST = 1001
#: Contexts that arrive this soon after start (latched copies, after a restart) wait this
#: long, so the latched decisions about them can arrive first and old work is not redone.
STARTUP_GRACE_S = 1.5


def hold_for_later(pending: dict[str, list[Any]], request_id: str, item: Any) -> None:
    """Keep ``item`` until its request's context arrives: at most MAX_REQUESTS requests
    (the oldest dropped) and MAX_PENDING_PER_REQUEST items each, so a flood of messages for
    made-up request ids cannot grow a node's memory without bound."""
    items = pending.get(request_id)
    if items is None:
        while len(pending) >= MAX_REQUESTS:
            pending.pop(next(iter(pending)))
        items = pending[request_id] = []
    if len(items) < MAX_PENDING_PER_REQUEST:
        items.append(item)


class LLMNode(Node):
    """Base of clinical_reasoning, policy_mapping and judge."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.errors = ErrorReporter(self)
        self.status = StatusPublisher(self)
        self.trace_pub = JsonPublisher(self, "/pref/llm_calls")
        self.settings = self._settings_from_parameters()
        for problem in startup_errors(self):
            self.errors.report("parameters", problem)
        self.contexts: OrderedDict[str, Context] = OrderedDict()
        self.decided: OrderedDict[str, str] = OrderedDict()  # request_id -> why
        self._tasks: dict[str, set[Future[Any]]] = {}
        #: Guards request state touched by both the rclpy thread and the asyncio thread.
        self.lock = threading.RLock()
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(
            target=self._loop.run_forever, name=f"{name}-asyncio", daemon=True
        )
        self._thread.start()
        self.gateway = self._run_sync(self._make_gateway())
        self._started = time.monotonic()
        self._deferred: list[Context] = []
        self._grace_timer = wall_timer(self, STARTUP_GRACE_S, self._end_grace)
        json_subscription(self, "/pref/context", Context, self._on_context, self.errors)
        json_subscription(self, "/pref/cancel", Cancel, self._on_cancel, self.errors)
        json_subscription(self, "/pref/selection", SelectionResult, self._on_selection, self.errors)

    # --- configuration -------------------------------------------------------------------
    def _settings_from_parameters(self) -> Any:
        from stretch_pref.pipeline.settings import Settings

        def text(name: str, desc: str) -> str:
            return str(declare(self, name, "", desc))

        model = text("model", "litellm model for reasoning and mapping ('' = offline backend)")
        judge_model = text("judge_model", "litellm model of the LLM judge ('' = checker alone)")
        api_base = text("api_base", "OpenAI-compatible server for model")
        judge_api_base = text("judge_api_base", "OpenAI-compatible server for judge_model")
        prompts_dir = text("prompts_dir", "prompt templates directory ('' = packaged)")
        timeout_s = declare(
            self, "timeout_s", 120.0, "per-call timeout, seconds", in_range(0.1, 3600.0)
        )
        max_concurrency = declare(
            self, "max_concurrency", 16, "LLM calls in flight", in_range(1, 256)
        )
        max_retries = declare(
            self, "max_retries", 3, "retries on 429/5xx/timeouts", in_range(0, 20)
        )
        max_reasks = declare(
            self, "max_reasks", 2, "re-asks after an invalid reply", in_range(0, 10)
        )
        temperature = declare(
            self, "temperature", -1.0, "sampling temperature (-1 = default)", in_range(-1.0, 2.0)
        )
        seed = declare(self, "seed", -1, "base seed (-1 = none)", in_range(-1, 2**31 - 1))
        n = declare(
            self, "n_candidates", 10, "candidates when a context names none", in_range(1, 1000)
        )
        return Settings(
            model=model or None,
            judge_model=judge_model or None,
            api_base=api_base or None,
            judge_api_base=judge_api_base or None,
            prompts_dir=prompts_dir or None,
            timeout_s=float(timeout_s),
            max_concurrency=int(max_concurrency),
            max_retries=int(max_retries),
            max_reasks=int(max_reasks),
            temperature=None if temperature < 0 else float(temperature),
            seed=None if seed < 0 else int(seed),
            n_candidates=int(n),
        )

    async def _make_gateway(self) -> Any:
        from stretch_pref.pipeline.env import make_gateway

        return make_gateway(self.settings, on_trace=self._publish_trace)

    def _publish_trace(self, trace: LLMCallTrace) -> None:
        try:
            self.trace_pub.publish(trace)
        except Exception as exc:
            self.get_logger().error(f"could not publish an LLM trace: {exc}")

    def env_for(self, context: Context) -> Any:
        """The pipeline's RunEnv for one request (same code path as `stretch-pref personalize`)."""
        from stretch_pref.pipeline.env import make_env

        n = context.n_candidates or self.settings.n_candidates
        import dataclasses

        settings = dataclasses.replace(self.settings, n_candidates=n)
        return make_env(context, settings, self.gateway)

    # --- requests ------------------------------------------------------------------------
    def n_candidates(self, context: Context) -> int:
        return context.n_candidates or self.settings.n_candidates

    def _on_context(self, context: Context) -> None:
        if context.request_id is None:
            self.errors.report("/pref/context", "a context without request_id", kind="rejected")
            return
        if context.request_id in self.contexts:
            return  # a latched copy seen again
        if self._grace_timer is not None:
            self._deferred.append(context)
            return
        self.contexts[context.request_id] = context
        while len(self.contexts) > MAX_REQUESTS:
            self.contexts.popitem(last=False)
        self.on_context(context)

    def _end_grace(self) -> None:
        if self._grace_timer is not None:
            self._grace_timer.cancel()
            self.destroy_timer(self._grace_timer)
            self._grace_timer = None
        deferred, self._deferred = self._deferred, []
        for context in deferred:
            if context.request_id not in self.decided:
                self._on_context(context)

    def on_context(self, context: Context) -> None:
        """Override: a new request arrived."""

    def _on_cancel(self, cancel: Cancel) -> None:
        self.mark_decided(cancel.request_id, cancel.reason or "cancelled")

    def _on_selection(self, selection: SelectionResult) -> None:
        self.mark_decided(selection.request_id, selection.status)

    def mark_decided(self, request_id: str, why: str) -> None:
        with self.lock:
            if request_id in self.decided:
                return
            self.decided[request_id] = why
            while len(self.decided) > MAX_REQUESTS:
                self.decided.popitem(last=False)
            tasks = self._tasks.pop(request_id, set())
            self.on_decided(request_id)
        for task in tasks:
            task.cancel()

    def on_decided(self, request_id: str) -> None:
        """Override: the answer of a request is fixed; drop its pending work."""

    def submit(self, request_id: str, coro: Coroutine[Any, Any, Any]) -> Future[Any]:
        """Run ``coro`` on the node's asyncio loop; cancelled if the request is decided."""
        future = asyncio.run_coroutine_threadsafe(self._guarded(request_id, coro), self._loop)
        with self.lock:
            self._tasks.setdefault(request_id, set()).add(future)

        def forget(f: Future[Any]) -> None:
            with self.lock:
                self._tasks.get(request_id, set()).discard(f)

        future.add_done_callback(forget)
        return future

    async def _guarded(self, request_id: str, coro: Coroutine[Any, Any, Any]) -> Any:
        """Run one piece of work; an unexpected exception is reported, never lost silently."""
        try:
            return await coro
        except asyncio.CancelledError:
            raise
        except Exception as exc:
            self.errors.report(
                "pipeline", f"{type(exc).__name__}: {exc}", kind="internal", request_id=request_id
            )
            return None

    def _run_sync(self, coro: Coroutine[Any, Any, Any]) -> Any:
        return asyncio.run_coroutine_threadsafe(coro, self._loop).result(timeout=60)

    def close(self) -> None:
        """Cancel pending work and stop the loop (run_node calls it before destroy_node)."""
        for tasks in self._tasks.values():
            for task in tasks:
                task.cancel()
        self._loop.call_soon_threadsafe(self._loop.stop)
        self._thread.join(timeout=5)


__all__ = ["LLMNode", "hold_for_later"]
