"""The default task, parameters and state vocabulary of DESIGN.md, shipped as YAML data.

They are what a context gets when it names none. Loaded once and copied on every call so a
caller can never mutate the shared defaults.
"""

from __future__ import annotations

from functools import cache
from importlib import resources
from typing import Any

import yaml

from stretch_pref.contracts.context import Parameter, StateVariable, Task, Vocabulary


@cache
def _load(name: str) -> Any:
    text = resources.files(__package__).joinpath(name).read_text(encoding="utf-8")
    return yaml.safe_load(text)


def default_task() -> Task:
    return Task.model_validate(_load("task.yaml"))


def default_parameters() -> list[Parameter]:
    return [Parameter.model_validate(p) for p in _load("parameters.yaml")]


def default_state_variables(task: Task | None = None) -> list[StateVariable]:
    """The default vocabulary, with task_phase's values taken from ``task`` (default task)."""
    phases = (task or default_task()).phase_ids
    out = []
    for raw in _load("state_variables.yaml"):
        var = StateVariable.model_validate(raw)
        if var.values_from_task:
            var = var.model_copy(update={"values": list(phases)})
        out.append(var)
    return out


def default_vocabulary() -> Vocabulary:
    return Vocabulary(parameters=default_parameters(), state_variables=default_state_variables())


__all__ = ["default_parameters", "default_state_variables", "default_task", "default_vocabulary"]
