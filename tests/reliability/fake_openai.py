"""An OpenAI-compatible chat server on loopback: the adversary at the network boundary.

Nodes and the command line reach it as ``openai/<name>`` with ``api_base`` pointing here,
so the whole real path runs (litellm, httpx, its retries and exception mapping) and only
the model is fake. A ``behaviour(call)`` decides each reply: a dict (sent as the message's
JSON content), a str (sent as is), None (a valid reply built from the decoded inputs), or
an ``Action`` (HTTP status, a stall, a connection cut mid-body, a non-JSON body). Every
request's headers are kept, so a test can check what credentials reached the "provider",
and a behaviour can echo them back to see whether they leak further.
"""

from __future__ import annotations

import contextlib
import json
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

from stretch_pref.llm.fake import valid_reply
from stretch_pref.llm.protocol import decode_inputs


@dataclass
class Call:
    """One request as the server saw it."""

    step: str
    candidate: int | None
    phase: str | None
    attempt: int
    inputs: dict[str, Any]
    messages: list[dict[str, Any]]
    headers: dict[str, str]
    body: dict[str, Any]


@dataclass(frozen=True)
class Action:
    """A transport-level misbehaviour instead of a normal reply.

    kind: "status" (HTTP ``status`` with an OpenAI error body, ``retry_after`` header),
    "stall" (sleep ``seconds`` before a valid reply: the client times out first),
    "cut" (promise a long body, send part of it, close the socket: dies mid-stream),
    "garbage" (200 with a body that is not JSON at all), "empty" (200, no choices).
    """

    kind: str
    status: int = 500
    seconds: float = 0.0
    retry_after: float | None = None


Behaviour = Callable[[Call], Any]


@dataclass
class Stats:
    calls: list[Call] = field(default_factory=list)
    actions: dict[str, int] = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def count(self, kind: str) -> None:
        with self.lock:
            self.actions[kind] = self.actions.get(kind, 0) + 1


def _inputs(messages: list[dict[str, Any]]) -> dict[str, Any]:
    for m in reversed(messages):
        content = m.get("content")
        if m.get("role") == "user" and isinstance(content, str) and "<input_json>" in content:
            return decode_inputs(content)
    return {"step": "unknown"}


class FakeOpenAI:
    """A threaded chat-completions server on 127.0.0.1 (an ephemeral port)."""

    def __init__(self, behaviour: Behaviour | None = None) -> None:
        self.behaviour = behaviour
        self.stats = Stats()
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, *args: Any) -> None:  # quiet
                return

            def do_GET(self) -> None:
                self._json(200, {"object": "list", "data": [{"id": "fake", "object": "model"}]})

            def do_POST(self) -> None:
                length = int(self.headers.get("content-length") or 0)
                raw = self.rfile.read(length)
                try:
                    body = json.loads(raw or b"{}")
                except ValueError:
                    self._json(400, {"error": {"message": "bad json", "type": "invalid_request"}})
                    return
                messages = body.get("messages") or []
                inputs = _inputs(messages)
                phase = inputs.get("phase")
                call = Call(
                    step=str(inputs.get("step")),
                    candidate=inputs.get("candidate"),
                    phase=phase.get("id") if isinstance(phase, dict) else None,
                    attempt=1 + sum(1 for m in messages if m.get("role") == "assistant"),
                    inputs=inputs,
                    messages=messages,
                    headers={k.lower(): v for k, v in self.headers.items()},
                    body=body,
                )
                with server.stats.lock:
                    server.stats.calls.append(call)
                try:
                    reply = server.behaviour(call) if server.behaviour else None
                except Exception as exc:  # a broken behaviour is a 500, not a hung client
                    reply = Action("status", status=500)
                    self.log_error("behaviour failed: %s", exc)
                if isinstance(reply, Action):
                    server.stats.count(reply.kind)
                    self._act(reply, inputs, body)
                    return
                if reply is None:
                    reply = valid_reply(inputs) if inputs.get("step") != "unknown" else {}
                content = reply if isinstance(reply, str) else json.dumps(reply)
                self._json(200, _completion(content, body.get("model", "fake")))

            def _act(self, action: Action, inputs: dict[str, Any], body: dict[str, Any]) -> None:
                if action.kind == "status":
                    headers = {}
                    if action.retry_after is not None:
                        headers["retry-after"] = str(action.retry_after)
                    err = {"message": f"fake status {action.status}", "type": "fake_error"}
                    self._json(action.status, {"error": err}, headers)
                elif action.kind == "stall":
                    time.sleep(action.seconds)
                    with_reply = valid_reply(inputs) if inputs.get("step") != "unknown" else {}
                    with contextlib.suppress(OSError):  # the client gave up long ago
                        self._json(200, _completion(json.dumps(with_reply), "fake"))
                elif action.kind == "cut":
                    data = json.dumps(_completion(json.dumps(valid_reply(inputs)), "fake")).encode()
                    self.send_response(200)
                    self.send_header("content-type", "application/json")
                    self.send_header("content-length", str(len(data) + 10_000))
                    self.end_headers()
                    self.wfile.write(data[: len(data) // 2])
                    self.wfile.flush()
                    self.connection.shutdown(socket.SHUT_RDWR)
                    self.close_connection = True
                elif action.kind == "garbage":
                    data = b"\x00\xff<html>502 upstream \xfe garbage"
                    self.send_response(200)
                    self.send_header("content-type", "application/json")
                    self.send_header("content-length", str(len(data)))
                    self.end_headers()
                    self.wfile.write(data)
                elif action.kind == "empty":
                    self._json(200, {"id": "x", "object": "chat.completion", "choices": []})
                else:
                    raise ValueError(f"unknown action {action.kind}")

            def _json(
                self, status: int, payload: dict[str, Any], headers: dict[str, str] | None = None
            ) -> None:
                data = json.dumps(payload).encode()
                self.send_response(status)
                self.send_header("content-type", "application/json")
                self.send_header("content-length", str(len(data)))
                for k, v in (headers or {}).items():
                    self.send_header(k, v)
                self.end_headers()
                self.wfile.write(data)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.port = self.httpd.server_address[1]
        self._thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    @property
    def api_base(self) -> str:
        return f"http://127.0.0.1:{self.port}/v1"

    def __enter__(self) -> FakeOpenAI:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()

    def calls(self, step: str | None = None) -> list[Call]:
        with self.stats.lock:
            return [c for c in self.stats.calls if step is None or c.step == step]


def _completion(content: str, model: str) -> dict[str, Any]:
    return {
        "id": "chatcmpl-fake",
        "object": "chat.completion",
        "created": int(time.time()),
        "model": model,
        "choices": [
            {
                "index": 0,
                "message": {"role": "assistant", "content": content},
                "finish_reason": "stop",
            }
        ],
        "usage": {
            "prompt_tokens": 10,
            "completion_tokens": max(1, len(content) // 4),
            "total_tokens": 10 + max(1, len(content) // 4),
        },
    }


__all__ = ["Action", "Call", "FakeOpenAI"]
