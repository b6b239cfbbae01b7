"""The one exception type for bad input anywhere: files, topics, the command line."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input, with a one-line message that names the problem (CLI exit code 2)."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(message.split()))
