"""The gateway against an OpenAI-compatible server on loopback (``api_base``): the real
litellm HTTP path, with the status codes a vLLM / llama.cpp / Ollama server sends."""

from __future__ import annotations

import asyncio
import json
import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import pytest

from stretch_pref.llm.errors import LLMRateLimited
from stretch_pref.llm.fake import valid_reply
from stretch_pref.llm.gateway import Gateway, ModelSpec, RetryPolicy
from stretch_pref.llm.protocol import decode_inputs
from stretch_pref.pipeline.personalize import personalize
from stretch_pref.pipeline.settings import Settings

from ..pipeline.helpers import context


class Server:
    """A minimal /v1/chat/completions: answers valid replies, or the scripted statuses."""

    def __init__(self) -> None:
        self.statuses: list[int] = []
        self.requests: list[dict[str, Any]] = []
        self.headers: list[dict[str, str]] = []
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args: object) -> None:
                pass

            def do_POST(self) -> None:
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                outer.requests.append(body)
                outer.headers.append(dict(self.headers))
                status = outer.statuses.pop(0) if outer.statuses else 200
                if status != 200:
                    payload = {
                        "error": {"message": f"status {status}", "type": "x", "code": status}
                    }
                    self._send(status, payload)
                    return
                inputs = decode_inputs(body["messages"][1]["content"])
                content = json.dumps(valid_reply(inputs))
                self._send(
                    200,
                    {
                        "id": "x",
                        "object": "chat.completion",
                        "created": 0,
                        "model": body["model"],
                        "choices": [
                            {
                                "index": 0,
                                "finish_reason": "stop",
                                "message": {"role": "assistant", "content": content},
                            }
                        ],
                        "usage": {"prompt_tokens": 11, "completion_tokens": 7, "total_tokens": 18},
                    },
                )

            def _send(self, status: int, payload: dict[str, Any]) -> None:
                data = json.dumps(payload).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def server(monkeypatch: pytest.MonkeyPatch) -> Iterator[Server]:
    monkeypatch.setenv("OPENAI_API_KEY", "sk-loopback-test-0123456789abcdef")
    s = Server()
    yield s
    s.close()


def judge_messages() -> list[dict[str, str]]:
    from stretch_pref.llm.protocol import encode_inputs

    vocab = context().vocabulary()
    inputs = {
        "step": "judge",
        "request_id": "r1",
        "candidate": 0,
        "policy": {"trees": []},
        "parameters": [p.model_dump(mode="json") for p in vocab.parameters],
        "state_variables": [],
    }
    return [
        {"role": "system", "content": "Judge."},
        {"role": "user", "content": encode_inputs(inputs)},
    ]


def judge_once(gw: Gateway, server: Server) -> Any:
    """One judge call through the real litellm path to the loopback server."""
    from stretch_pref.contracts import LLMJudgeReply

    spec = ModelSpec(model="openai/local-model", api_base=server.url, timeout_s=10)
    return asyncio.run(
        gw.complete(spec, LLMJudgeReply, judge_messages(), request_id="r1", step="judge")
    )


def test_a_local_server_is_reached_through_api_base(server: Server) -> None:
    gw = Gateway(retry=RetryPolicy(backoff_s=0.01))
    reply = judge_once(gw, server)
    assert [t.parameter for t in reply.trees] == [p.name for p in context().params]
    [request] = server.requests
    assert request["model"] == "local-model"
    assert request["response_format"]["type"] == "json_schema"
    [trace] = gw.traces
    assert (trace.prompt_tokens, trace.completion_tokens) == (11, 7)
    assert "sk-loopback" not in trace.model_dump_json()


def test_http_429_and_503_are_retried(server: Server) -> None:
    server.statuses = [429, 503]
    gw = Gateway(retry=RetryPolicy(backoff_s=0.01))
    judge_once(gw, server)
    assert [t.outcome for t in gw.traces] == ["rate_limited", "error", "ok"]
    assert len(server.requests) == 3


def test_persistent_429_ends_in_one_typed_error(server: Server) -> None:
    server.statuses = [429] * 10
    gw = Gateway(retry=RetryPolicy(max_retries=2, backoff_s=0.01))
    with pytest.raises(LLMRateLimited):
        judge_once(gw, server)
    assert len(server.requests) == 3


def test_a_whole_personalization_against_the_server(server: Server) -> None:
    settings = Settings(model="openai/local-model", api_base=server.url, n_candidates=2)
    result = asyncio.run(personalize(context(), settings)).result
    assert result.status == "deployed" and result.usage.backends == ["litellm"]
    assert len(server.requests) >= 15
    assert {r["response_format"]["json_schema"]["name"] for r in server.requests} == {
        "OccupationalProfileWire",
        "PhaseBeliefsWire",
        "PolicyWire",
    }
