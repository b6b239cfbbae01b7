"""Reading the files the command line takes: contexts, policies, states.

Every failure is an InputError with one line naming the file and the problem: not found,
too big, not UTF-8, not JSON/YAML, nested too deep, or not the model it should be.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from stretch_pref.contracts.base import one_line_error
from stretch_pref.contracts.context import Context, Vocabulary
from stretch_pref.contracts.policy import PolicyDraft, PolicySet
from stretch_pref.contracts.result import PersonalizationResult
from stretch_pref.defaults import default_vocabulary
from stretch_pref.errors import InputError

#: Largest input file read (a context with the maximum feedback fits easily).
MAX_FILE_BYTES = 2_000_000
#: Deepest JSON/YAML nesting accepted.
MAX_NESTING = 100
#: Most values (containers and scalars) a parsed file may hold. A 2 MB file cannot hold
#: more; YAML aliases can (a few hundred bytes expanding to billions: "billion laughs").
MAX_VALUES = 2_000_000


def read_structured(path: str | Path, *, max_bytes: int = MAX_FILE_BYTES) -> Any:
    """Parse a JSON or YAML file (by content: JSON first) into plain Python values."""
    p = Path(path)
    try:
        size = p.stat().st_size
    except OSError as exc:
        raise InputError(f"{p}: cannot read: {exc.strerror or exc}") from exc
    if not p.is_file():
        raise InputError(f"{p}: not a file")
    if size > max_bytes:
        raise InputError(f"{p}: {size} bytes, more than the {max_bytes} accepted")
    raw = p.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{p}: not UTF-8 text (byte {exc.start})") from exc
    return parse_structured(text, where=str(p))


def parse_structured(text: str, *, where: str = "input") -> Any:
    if not text.strip():
        raise InputError(f"{where}: empty")
    if "\x00" in text:
        raise InputError(f"{where}: contains NUL bytes")
    looks_json = text.lstrip().startswith(("{", "["))
    if looks_json:
        try:
            data = json.loads(text)
        except RecursionError as exc:
            raise InputError(f"{where}: nested deeper than {MAX_NESTING}") from exc
        except json.JSONDecodeError as exc:
            json_error = f"{where}: invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}"
            try:  # YAML flow style also starts with a brace
                data = yaml.safe_load(text)
            except (yaml.YAMLError, RecursionError):
                raise InputError(json_error) from exc
    else:
        try:
            data = yaml.safe_load(text)
        except RecursionError as exc:
            raise InputError(f"{where}: nested deeper than {MAX_NESTING}") from exc
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            at = f" at line {mark.line + 1} column {mark.column + 1}" if mark else ""
            problem = getattr(exc, "problem", None) or type(exc).__name__
            raise InputError(f"{where}: invalid YAML{at}: {problem}") from exc
    try:
        depth = nesting(data)
    except ValueError as exc:
        raise InputError(f"{where}: {exc}") from None
    if depth > MAX_NESTING:
        raise InputError(f"{where}: nested deeper than {MAX_NESTING}")
    return data


def nesting(value: Any, max_values: int = MAX_VALUES) -> int:
    """Deepest nesting of dicts and lists, without recursion.

    ValueError once more than ``max_values`` values are seen (YAML aliases expand shared
    lists and maps every time they are referenced: a tiny file can hold billions).
    """
    deepest, stack, seen = 0, [(value, 1)], 0
    while stack:
        v, d = stack.pop()
        seen += 1
        if seen > max_values:
            raise ValueError(f"more than {max_values} values (YAML aliases that expand?)")
        if isinstance(v, dict):
            deepest = max(deepest, d)
            stack.extend((x, d + 1) for x in v.values())
        elif isinstance(v, list):
            deepest = max(deepest, d)
            stack.extend((x, d + 1) for x in v)
    return deepest


def load_context(path: str | Path) -> Context:
    data = read_structured(path)
    if not isinstance(data, dict):
        raise InputError(f"{path}: a context must be an object, got {type(data).__name__}")
    if not data.get("feedback"):
        raise InputError(f"{path}: the context has no feedback")
    try:
        return Context.model_validate(data)
    except ValidationError as exc:
        raise InputError(f"{path}: {one_line_error(exc, 'context')}") from exc


def policy_from_data(data: Any, *, where: str = "policy") -> tuple[PolicySet, Vocabulary, str]:
    """A PolicySet and its vocabulary from a bare {"trees": [...]} or a personalize output.

    Returns (policy, vocabulary, status) where status is "bare", "deployed" or
    "review_required" (a flagged result's best draft, if it is well-formed).
    """
    if not isinstance(data, dict):
        raise InputError(f"{where}: a policy must be an object, got {type(data).__name__}")
    if "trees" in data and "status" not in data:
        try:
            return PolicySet.model_validate({"trees": data["trees"]}), default_vocabulary(), "bare"
        except ValidationError as exc:
            raise InputError(f"{where}: {one_line_error(exc, 'policy set')}") from exc
    if "status" in data:
        try:
            result = PersonalizationResult.model_validate(data)
        except ValidationError as exc:
            raise InputError(f"{where}: {one_line_error(exc, 'personalization result')}") from exc
        if result.policy is not None:
            return result.policy, result.vocabulary, result.status
        if result.best_draft is None:
            raise InputError(f"{where}: flagged for review and holds no policy")
        try:
            policy = PolicySet.model_validate(result.best_draft.model_dump(mode="json"))
        except ValidationError as exc:
            why = one_line_error(exc, "policy set")
            raise InputError(
                f"{where}: flagged for review; its best draft is malformed: {why}"
            ) from exc
        return policy, result.vocabulary, result.status
    raise InputError(
        f"{where}: neither a policy set (no 'trees') nor a personalize result (no 'status')"
    )


def load_policy_file(path: str | Path) -> tuple[PolicySet, Vocabulary]:
    policy, vocab, _ = load_policy_file_with_status(path)
    return policy, vocab


def load_policy_file_with_status(path: str | Path) -> tuple[PolicySet, Vocabulary, str]:
    return policy_from_data(read_structured(path), where=str(path))


def draft_from_data(data: Any, *, where: str = "policy") -> tuple[PolicyDraft, Vocabulary]:
    """A draft (any tree shape, for the checker) from a bare policy set or a personalize output."""
    if not isinstance(data, dict):
        raise InputError(f"{where}: a policy must be an object, got {type(data).__name__}")
    vocab = default_vocabulary()
    if "status" in data:
        raw_vocab = data.get("vocabulary")
        try:
            vocab = Vocabulary.model_validate(raw_vocab)
        except ValidationError as exc:
            raise InputError(f"{where}: {one_line_error(exc, 'vocabulary')}") from exc
        data = data.get("policy") or data.get("best_draft")
        if not isinstance(data, dict):
            raise InputError(f"{where}: the personalize result holds no policy")
    if "trees" not in data:
        raise InputError(f"{where}: no 'trees' list")
    try:
        return PolicyDraft.model_validate(data), vocab
    except ValidationError as exc:
        raise InputError(f"{where}: {one_line_error(exc, 'policy set')}") from exc


def load_draft_file(path: str | Path) -> tuple[PolicyDraft, Vocabulary]:
    return draft_from_data(read_structured(path), where=str(path))


def load_state(path: str | Path) -> dict[str, Any]:
    """A task state: a bare {variable: value} object or a TaskState with a 'state' key."""
    data = read_structured(path)
    if isinstance(data, dict) and isinstance(data.get("state"), dict) and "seq" in data:
        data = data["state"]
    if not isinstance(data, dict):
        raise InputError(f"{path}: a state must be an object of variable: value")
    bad = [k for k, v in data.items() if not isinstance(v, bool | int | float | str)]
    if bad:
        raise InputError(f"{path}: state variable {bad[0]!r} is not a scalar")
    return data


__all__ = [
    "MAX_FILE_BYTES",
    "draft_from_data",
    "load_context",
    "load_draft_file",
    "load_policy_file",
    "load_policy_file_with_status",
    "load_state",
    "parse_structured",
    "policy_from_data",
    "read_structured",
]
