"""feedback_intake: utterances in, one validated context C out per personalization request.

Parameters:
    profile_file (str, ""): YAML/JSON with ``user_id`` and ``background`` used for sessions
        that do not send their own.
    context_file (str, ""): a whole context file to publish once at start (file mode).
    n_candidates (int, 10): candidates a request asks for when its sender names none.
    idle_submit_s (double, 0.0): submit a session after this long without a message
        (for an ASR that never says it is done); 0 disables it.
Subscriptions:
    /pref/feedback (std_msgs/String, FeedbackMessage JSON, reliable stream).
Publishers:
    /pref/context (std_msgs/String, Context JSON with request_id, latched, depth 10).
    /pref/errors (std_msgs/String, ErrorReport JSON): every rejected message or context.
    /pref/status (std_msgs/String, NodeStatus JSON, latched).
"""

from __future__ import annotations

import sys

from pydantic import ValidationError
from rclpy.node import Node

from stretch_pref.contracts.base import one_line_error
from stretch_pref.contracts.context import Background, Context, FeedbackMessage
from stretch_pref.errors import InputError
from stretch_pref.fileio import load_context, read_structured
from stretch_pref.intake import IntakeSessions
from stretch_pref.nodes.common import (
    ErrorReporter,
    JsonPublisher,
    StatusPublisher,
    declare,
    in_range,
    json_subscription,
    run_node,
    startup_errors,
    wall_timer,
)


class FeedbackIntake(Node):
    """The intake node (see the module docstring for its interface)."""

    def __init__(self) -> None:
        super().__init__("feedback_intake")
        self.errors = ErrorReporter(self)
        self.status = StatusPublisher(self)
        profile_file = declare(
            self, "profile_file", "", "user_id and background for sessions that send none"
        )
        context_file = declare(self, "context_file", "", "a context file to publish once at start")
        n = declare(
            self, "n_candidates", 10, "candidates per request by default", in_range(1, 1000)
        )
        self.idle_s = declare(
            self,
            "idle_submit_s",
            0.0,
            "submit a session idle this long (0: never)",
            in_range(0.0, 3600.0),
        )
        for problem in startup_errors(self):
            self.errors.report("parameters", problem)
        self.sessions = IntakeSessions(n_candidates=int(n))
        if profile_file:
            self._load_profile(profile_file)
        self.context_pub = JsonPublisher(self, "/pref/context")
        json_subscription(self, "/pref/feedback", FeedbackMessage, self.on_feedback, self.errors)
        if self.idle_s > 0:
            wall_timer(self, min(1.0, self.idle_s / 2), self._submit_idle)
        if context_file:
            self._publish_file(context_file)
        self.status.announce("ready")

    def _load_profile(self, path: str) -> None:
        try:
            data = read_structured(path)
            if not isinstance(data, dict) or "user_id" not in data or "background" not in data:
                raise InputError(f"{path}: a profile needs user_id and background")
            self.sessions.default_user_id = str(data["user_id"])
            self.sessions.default_background = Background.model_validate(data["background"])
        except ValidationError as exc:
            self.errors.report(path, one_line_error(exc, "profile background"))
        except InputError as exc:
            self.errors.report(path, str(exc))

    def _publish_file(self, path: str) -> None:
        try:
            context = load_context(path)
        except InputError as exc:
            self.errors.report(path, str(exc))
            return
        if context.request_id is None or context.n_candidates is None:
            context = context.model_copy(
                update={
                    "request_id": context.request_id or _new_request_id(),
                    "n_candidates": context.n_candidates or self.sessions.n_candidates,
                }
            )
        self._publish(context)

    def on_feedback(self, msg: FeedbackMessage) -> None:
        try:
            context = self.sessions.add(msg)
        except InputError as exc:
            self.errors.report("/pref/feedback", str(exc), request_id=msg.request_id)
            return
        if context is not None:
            self._publish(context)

    def _submit_idle(self) -> None:
        for session in self.sessions.idle(self.idle_s):
            try:
                self._publish(self.sessions.submit(session))
            except InputError as exc:
                self.errors.report("/pref/feedback", str(exc))
                self.sessions.sessions.pop(session, None)

    def _publish(self, context: Context) -> None:
        self.context_pub.publish(context)
        words = sum(len(u.text.split()) for u in context.feedback)
        self.get_logger().info(
            f"context {context.request_id} for {context.user_id}: {len(context.feedback)} utterance(s), {words} words"
        )


def _new_request_id() -> str:
    import uuid

    return uuid.uuid4().hex[:16]


def main(args: list[str] | None = None) -> int:
    return run_node(FeedbackIntake, args)


if __name__ == "__main__":
    sys.exit(main())
