"""Replay: recorded calls served by key; a missing one is an error, never a new call."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest
from pydantic import BaseModel

from stretch_pref.errors import InputError
from stretch_pref.llm.errors import ReplayMissing
from stretch_pref.llm.fake import FakeProvider
from stretch_pref.llm.gateway import Gateway, ModelSpec
from stretch_pref.llm.protocol import encode_inputs
from stretch_pref.llm.replay import ReplayStore, call_key, read_traces, write_traces


class Reply(BaseModel):
    level: str


def msgs(text: str) -> list[dict[str, str]]:
    return [{"role": "user", "content": encode_inputs({"step": "judge", "text": text})}]


async def ask(gw: Gateway, text: str) -> Reply:
    return await gw.complete(
        ModelSpec(model="fake/m"), Reply, msgs(text), request_id="r1", step="judge"
    )


def record(fake: FakeProvider, tmp_path: Path) -> Path:
    fake.behaviour = lambda call: {"level": call.inputs["text"]}
    gw = Gateway()

    async def run() -> None:
        for text in ("a", "b", "a"):
            await ask(gw, text)

    asyncio.run(run())
    path = tmp_path / "trace.jsonl"
    write_traces(path, gw.traces)
    return path


def test_replay_serves_recorded_replies_without_calling(fake: FakeProvider, tmp_path: Path) -> None:
    path = record(fake, tmp_path)
    fake.stats.calls.clear()
    gw = Gateway(replay=ReplayStore.from_file(path))

    async def run() -> list[str]:
        return [(await ask(gw, t)).level for t in ("a", "b", "a")]

    assert asyncio.run(run()) == ["a", "b", "a"]
    assert not fake.stats.calls
    assert [t.outcome for t in gw.traces] == ["replayed"] * 3
    assert {t.backend for t in gw.traces} == {"replay"}


def test_a_missing_call_is_an_error_not_a_new_call(fake: FakeProvider, tmp_path: Path) -> None:
    path = record(fake, tmp_path)
    fake.stats.calls.clear()
    gw = Gateway(replay=ReplayStore.from_file(path))
    with pytest.raises(ReplayMissing) as info:
        asyncio.run(ask(gw, "c"))
    assert info.value.fatal and not fake.stats.calls


def test_identical_keys_are_served_in_order_then_run_out(
    fake: FakeProvider, tmp_path: Path
) -> None:
    store = ReplayStore(read_traces(record(fake, tmp_path)))
    key = call_key("judge", "fake/m", msgs("a"))
    kw = {"step": "judge", "model": "fake/m", "phase": None, "candidate": None}
    assert store.take(key, **kw).response == store.take(key, **kw).response
    with pytest.raises(ReplayMissing):
        store.take(key, **kw)


def test_key_depends_on_step_model_and_messages() -> None:
    base = call_key("profile", "m", msgs("a"))
    assert base == call_key("profile", "m", msgs("a"))
    assert (
        len(
            {
                base,
                call_key("belief", "m", msgs("a")),
                call_key("profile", "n", msgs("a")),
                call_key("profile", "m", msgs("b")),
            }
        )
        == 4
    )


@pytest.mark.parametrize(
    ("content", "needle"),
    [(b'{"not": "a trace"}\n', ":1:"), (b"\xff\xfe", "UTF-8"), (b"", "no replayable")],
)
def test_bad_trace_files_are_input_errors(tmp_path: Path, content: bytes, needle: str) -> None:
    path = tmp_path / "t.jsonl"
    path.write_bytes(content)
    with pytest.raises(InputError, match=needle):
        ReplayStore.from_file(path)


def test_missing_trace_file_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such trace file"):
        ReplayStore.from_file(tmp_path / "nope.jsonl")
