"""The policy executor's logic, without ROS: accept a deployment, answer every task state.

A deployment is accepted only if its trees pass the structural checker perfectly against
the vocabulary it names and its policy_id is the hash of its trees; anything else is
refused and the previous deployment (or the safe levels) stays in force. The accepted
deployment is written to disk atomically so a restarted executor resumes it.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from pydantic import ValidationError

from stretch_pref.contracts.base import one_line_error
from stretch_pref.contracts.context import Vocabulary
from stretch_pref.contracts.runtime import ActiveParameters, Deployment, TaskState
from stretch_pref.defaults import default_vocabulary
from stretch_pref.errors import InputError
from stretch_pref.policy.checker import NotDeployable
from stretch_pref.policy.engine import CompiledPolicy, safe_levels, to_decision
from stretch_pref.sim.envelope import default_envelope, physical_values


class ExecutorCore:
    """Holds the deployed policy and turns task states into active parameters."""

    def __init__(self, store: Path | None = None, vocabulary: Vocabulary | None = None) -> None:
        self.store = store
        self.vocabulary = vocabulary or default_vocabulary()
        self.deployment: Deployment | None = None
        self._compiled: CompiledPolicy | None = None

    @property
    def policy_id(self) -> str:
        return self.deployment.policy_id if self.deployment else ""

    def deploy(self, deployment: Deployment) -> CompiledPolicy:
        """Check and install a deployment; NotDeployable (and nothing changes) if it fails."""
        if self.deployment is not None and deployment.decided_at < self.deployment.decided_at:
            raise NotDeployable(
                f"request {deployment.request_id} was decided before the deployed {self.deployment.request_id}"
            )
        actual = deployment.policy.policy_id()
        if deployment.policy_id != actual:
            raise NotDeployable(
                f"policy_id {deployment.policy_id} does not match its trees ({actual})"
            )
        _robot_can_run(deployment.vocabulary)
        compiled = CompiledPolicy(deployment.policy, deployment.vocabulary, require_perfect=True)
        self.deployment, self._compiled = deployment, compiled
        self.vocabulary = deployment.vocabulary
        if self.store is not None:
            _atomic_write(self.store, deployment.model_dump_json(indent=1))
        return compiled

    def restore(self) -> Deployment | None:
        """Resume the deployment saved by an earlier run, if the file is there and valid."""
        if self.store is None or not self.store.is_file():
            return None
        try:
            deployment = Deployment.model_validate_json(self.store.read_bytes())
        except ValidationError as exc:
            raise InputError(f"{self.store}: {one_line_error(exc, 'saved deployment')}") from exc
        except OSError as exc:
            raise InputError(f"{self.store}: cannot read: {exc}") from exc
        store, self.store = self.store, None  # do not rewrite what we just read
        try:
            self.deploy(deployment)
        finally:
            self.store = store
        return deployment

    def answer(self, state: TaskState) -> ActiveParameters:
        """The levels for one task state: the deployed trees, or the safe levels without one."""
        if self._compiled is None or self.deployment is None:
            levels = safe_levels(self.vocabulary)
            return ActiveParameters(
                stamp=state.stamp,
                seq=state.seq,
                source="safe_fallback",
                levels=levels,
                physical=physical_values(levels),
                reason="no policy deployed",
            )
        outcomes = self._compiled.evaluate(state.state)
        levels = {name: out.level for name, out in outcomes.items()}
        fallbacks = [out.fallback for out in outcomes.values() if out.fallback]
        return ActiveParameters(
            stamp=state.stamp,
            seq=state.seq,
            source="policy",
            policy_id=self.deployment.policy_id,
            request_id=self.deployment.request_id,
            levels=levels,
            decisions=[to_decision(name, out) for name, out in outcomes.items()],
            physical=physical_values(levels),
            reason="; ".join(fallbacks)[:2_000],
        )


def _robot_can_run(vocabulary: Vocabulary) -> None:
    """NotDeployable unless every level of a parameter the robot knows has a physical value
    and its safe level is the robot's own: a deployment carries its vocabulary, and a forged
    one (levels "warp", or "high" as the "safe" speed) must not reach the robot."""
    envelope = default_envelope()
    robot_safe = envelope.safe_levels()
    for param in vocabulary.parameters:
        if param.name not in robot_safe:
            continue
        unknown = [lv for lv in param.levels if lv not in envelope.config.levels_of(param.name)]
        if unknown:
            raise NotDeployable(f"{param.name} level(s) {unknown} have no physical value here")
        if param.safe_level != robot_safe[param.name]:
            raise NotDeployable(
                f"{param.name} safe level {param.safe_level!r} is not the robot's "
                f"{robot_safe[param.name]!r}"
            )


def _atomic_write(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def describe(deployment: Deployment) -> str:
    return json.dumps(
        {
            "request_id": deployment.request_id,
            "policy_id": deployment.policy_id,
            "candidate": deployment.candidate,
        }
    )


__all__ = ["ExecutorCore"]
