"""Assembling contexts from feedback messages, one session at a time.

A session collects a user's background and utterances until it is submitted (a message
with ``submit``, or the caller's idle timeout); then the context is validated as a whole
and the session is cleared. Nothing invalid leaves: a bad message or an invalid context is
an InputError and the session keeps what it had before the message.
"""

from __future__ import annotations

import time
import uuid
from collections import OrderedDict
from dataclasses import dataclass, field

from pydantic import ValidationError

from stretch_pref.contracts.base import one_line_error
from stretch_pref.contracts.context import (
    MAX_UTTERANCES,
    Background,
    Context,
    FeedbackMessage,
    Parameter,
    StateVariable,
    Task,
    Utterance,
)
from stretch_pref.errors import InputError

#: Most sessions held at once (the oldest is dropped beyond it).
MAX_SESSIONS = 64


@dataclass
class _Session:
    user_id: str | None = None
    background: Background | None = None
    task: Task | None = None
    parameters: list[Parameter] | None = None
    state_variables: list[StateVariable] | None = None
    request_id: str | None = None
    n_candidates: int | None = None
    utterances: list[Utterance] = field(default_factory=list)
    updated: float = field(default_factory=time.monotonic)


@dataclass
class IntakeSessions:
    """Sessions keyed by name; ``default_*`` come from the node's profile file, if any."""

    default_user_id: str | None = None
    default_background: Background | None = None
    n_candidates: int | None = None
    sessions: dict[str, _Session] = field(default_factory=dict)
    #: Request ids already submitted: /pref/feedback is kept by its publishers, so a
    #: restarted intake hears old messages again and must not submit them twice.
    submitted: OrderedDict[str, None] = field(default_factory=OrderedDict)

    def add(self, msg: FeedbackMessage) -> Context | None:
        """Take one message; the assembled context if it asked to submit, else None."""
        if msg.request_id is not None and msg.request_id in self.submitted:
            return None
        s = self.sessions.get(msg.session)
        if s is None:
            if len(self.sessions) >= MAX_SESSIONS:
                oldest = min(self.sessions, key=lambda k: self.sessions[k].updated)
                del self.sessions[oldest]
            s = self.sessions[msg.session] = _Session()
        for name in (
            "user_id",
            "background",
            "task",
            "parameters",
            "state_variables",
            "request_id",
            "n_candidates",
        ):
            value = getattr(msg, name)
            if value is not None:
                setattr(s, name, value)
        if msg.utterance is not None:
            if len(s.utterances) >= MAX_UTTERANCES:
                raise InputError(f"session {msg.session}: more than {MAX_UTTERANCES} utterances")
            s.utterances.append(msg.utterance)
        s.updated = time.monotonic()
        return self.submit(msg.session) if msg.submit else None

    def submit(self, session: str) -> Context:
        """Validate the session's context and clear the session; InputError if invalid."""
        s = self.sessions.get(session)
        if s is None or not s.utterances:
            raise InputError(f"session {session}: no feedback to submit")
        user_id = s.user_id or self.default_user_id
        background = s.background or self.default_background
        if user_id is None or background is None:
            raise InputError(
                f"session {session}: no user_id/background (send them or set profile_file)"
            )
        raw = {
            "request_id": s.request_id or uuid.uuid4().hex[:16],
            "user_id": user_id,
            "background": background.model_dump(mode="json"),
            "task": s.task.model_dump(mode="json") if s.task else None,
            "parameters": [p.model_dump(mode="json") for p in s.parameters]
            if s.parameters
            else None,
            "state_variables": [v.model_dump(mode="json") for v in s.state_variables]
            if s.state_variables
            else None,
            "feedback": [u.model_dump(mode="json", exclude_none=True) for u in s.utterances],
            "n_candidates": s.n_candidates or self.n_candidates,
        }
        try:
            context = Context.model_validate(raw)
        except ValidationError as exc:
            raise InputError(f"session {session}: {one_line_error(exc, 'context')}") from exc
        del self.sessions[session]
        self.submitted[context.request_id or ""] = None
        while len(self.submitted) > 1024:
            self.submitted.popitem(last=False)
        return context

    def idle(self, older_than_s: float) -> list[str]:
        """Sessions with feedback and no message for ``older_than_s`` seconds."""
        now = time.monotonic()
        return [
            k for k, s in self.sessions.items() if s.utterances and now - s.updated >= older_than_s
        ]


def messages_for_context(context: Context, *, session: str | None = None) -> list[FeedbackMessage]:
    """A context as the feedback messages that rebuild it (what the send client publishes)."""
    session = session or (context.request_id or uuid.uuid4().hex[:16])
    head = FeedbackMessage(
        session=session,
        request_id=context.request_id,
        user_id=context.user_id,
        background=context.background,
        task=context.task,
        parameters=context.parameters,
        state_variables=context.state_variables,
        n_candidates=context.n_candidates,
    )
    rid = context.request_id
    utterances = [
        FeedbackMessage(session=session, request_id=rid, utterance=u) for u in context.feedback
    ]
    return [head, *utterances, FeedbackMessage(session=session, request_id=rid, submit=True)]
