"""Feedback intake: utterances (topic, file, command line) assembled into a validated context."""

from stretch_pref.intake.sessions import IntakeSessions, messages_for_context

__all__ = ["IntakeSessions", "messages_for_context"]
