"""The pipeline input C = <B, T, P, F> and the state vocabulary trees may test.

A context may bring its own task, parameters and state variables (another robot task);
when it names none, the defaults shipped in ``stretch_pref/defaults`` are filled in, so
everything downstream reads them from the context and never from a global.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, StringConstraints, field_validator, model_validator

from stretch_pref.contracts.base import (
    Identifier,
    LongText,
    Model,
    OpenModel,
    RequestId,
    Scalar,
    ShortText,
)

#: Limits that keep a context bounded in memory and in prompt size.
MAX_UTTERANCES = 200
MAX_UTTERANCE_CHARS = 20_000
MAX_FEEDBACK_CHARS = 100_000

UtteranceText = Annotated[
    str, StringConstraints(strip_whitespace=True, min_length=1, max_length=MAX_UTTERANCE_CHARS)
]


class TaskPhase(Model):
    """One step t_i of the task, in order."""

    id: Identifier
    description: ShortText = ""


class Task(Model):
    """T: the ordered task phases."""

    id: Identifier = "task"
    description: ShortText = ""
    phases: list[TaskPhase] = Field(min_length=1, max_length=50)

    @field_validator("phases")
    @classmethod
    def _unique_phases(cls, phases: list[TaskPhase]) -> list[TaskPhase]:
        ids = [p.id for p in phases]
        dupes = sorted({i for i in ids if ids.count(i) > 1})
        if dupes:
            raise ValueError(f"duplicate phase ids: {', '.join(dupes)}")
        return phases

    @property
    def phase_ids(self) -> list[str]:
        return [p.id for p in self.phases]


class Parameter(Model):
    """One interaction parameter p_j: discrete levels ordered low to high."""

    name: Identifier
    description: ShortText = ""
    levels: list[Identifier] = Field(min_length=2, max_length=10)
    default: Identifier
    safe_level: Identifier = Field(
        description="The level used when nothing valid says otherwise (no policy, missing data)."
    )

    @model_validator(mode="after")
    def _levels_consistent(self) -> Parameter:
        if len(set(self.levels)) != len(self.levels):
            raise ValueError(f"parameter {self.name}: levels must be unique, got {self.levels}")
        for key in ("default", "safe_level"):
            value = getattr(self, key)
            if value not in self.levels:
                raise ValueError(
                    f"parameter {self.name}: {key} {value!r} is not one of {self.levels}"
                )
        return self


VariableType = Literal["bool", "enum", "float", "int"]


class StateVariable(Model):
    """One observable state variable: its type and domain decide which tests are valid."""

    name: Identifier
    type: VariableType
    values: list[Identifier] = Field(default_factory=list, max_length=100)
    values_from_task: bool = Field(
        default=False, description="enum whose values are the task's phase ids (task_phase)."
    )
    min: float | None = None
    max: float | None = None
    unit: str = ""
    description: ShortText = ""

    @model_validator(mode="after")
    def _domain_consistent(self) -> StateVariable:
        if self.type == "enum":
            if not self.values and not self.values_from_task:
                raise ValueError(f"state variable {self.name}: an enum needs values")
        elif self.values or self.values_from_task:
            raise ValueError(f"state variable {self.name}: only an enum has values")
        if self.type in ("float", "int"):
            if self.min is not None and self.max is not None and self.min > self.max:
                raise ValueError(f"state variable {self.name}: min > max")
        elif self.min is not None or self.max is not None:
            raise ValueError(f"state variable {self.name}: only a number has min/max")
        return self

    def accepts(self, value: object) -> bool:
        """Whether ``value`` lies in this variable's domain (type and range)."""
        if self.type == "bool":
            return isinstance(value, bool)
        if self.type == "enum":
            return isinstance(value, str) and value in self.values
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        if self.type == "int" and not float(value).is_integer():
            return False
        if value != value:  # NaN
            return False
        lo = float("-inf") if self.min is None else self.min
        hi = float("inf") if self.max is None else self.max
        return lo <= float(value) <= hi


class Background(OpenModel):
    """B: the user's background from the intake interview. Unknown keys are kept as notes."""

    diagnosis: Annotated[
        str, StringConstraints(strip_whitespace=True, min_length=1, max_length=2_000)
    ]
    age: int | None = Field(default=None, ge=0, le=130)
    mobility_aid: ShortText | None = None
    input_methods: list[ShortText] = Field(default_factory=list, max_length=20)
    notes: LongText = ""


class Utterance(Model):
    """One transcribed feedback utterance, optionally tagged with the phase being watched."""

    text: UtteranceText
    phase: Identifier | None = None
    utterance_id: Identifier | None = None
    source: Literal["speech", "text", "aac", "file", "topic", "cli"] | None = None


class Context(Model):
    """C = <B, T, P, F> plus the state vocabulary; the whole input of one personalization."""

    request_id: RequestId | None = None
    user_id: Annotated[str, StringConstraints(strip_whitespace=True, min_length=1, max_length=128)]
    background: Background
    task: Task | None = None
    parameters: list[Parameter] | None = Field(default=None, min_length=1, max_length=20)
    state_variables: list[StateVariable] | None = Field(default=None, min_length=1, max_length=100)
    feedback: list[Utterance] = Field(min_length=1, max_length=MAX_UTTERANCES)
    n_candidates: int | None = Field(
        default=None,
        ge=1,
        le=1000,
        description="Candidates this request asks for (None: the runner's default).",
    )

    @model_validator(mode="after")
    def _fill_defaults_and_check(self) -> Context:
        from stretch_pref.defaults import default_parameters, default_state_variables, default_task

        if self.task is None:
            self.__dict__["task"] = default_task()
        if self.parameters is None:
            self.__dict__["parameters"] = default_parameters()
        if self.state_variables is None:
            self.__dict__["state_variables"] = default_state_variables()
        phase_ids = self.task.phase_ids  # type: ignore[union-attr]
        resolved = [
            v.model_copy(update={"values": list(phase_ids)}) if v.values_from_task else v
            for v in self.state_variables  # type: ignore[union-attr]
        ]
        self.__dict__["state_variables"] = resolved
        _require_unique("parameter", [p.name for p in self.parameters])  # type: ignore[union-attr]
        _require_unique("state variable", [v.name for v in resolved])
        for i, utt in enumerate(self.feedback):
            if utt.phase is not None and utt.phase not in phase_ids:
                known = ", ".join(phase_ids)
                raise ValueError(f"feedback[{i}].phase {utt.phase!r} is not a task phase ({known})")
        total = sum(len(u.text) for u in self.feedback)
        if total > MAX_FEEDBACK_CHARS:
            raise ValueError(f"feedback totals {total} characters, more than {MAX_FEEDBACK_CHARS}")
        return self

    # Typed accessors: after validation these are never None.
    @property
    def phases(self) -> list[TaskPhase]:
        assert self.task is not None
        return self.task.phases

    @property
    def params(self) -> list[Parameter]:
        assert self.parameters is not None
        return self.parameters

    @property
    def variables(self) -> list[StateVariable]:
        assert self.state_variables is not None
        return self.state_variables

    def parameter(self, name: str) -> Parameter:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    def vocabulary(self) -> Vocabulary:
        return Vocabulary(parameters=self.params, state_variables=self.variables)


class FeedbackMessage(Model):
    """/pref/feedback: one utterance of a session (a person, an ASR or a UI speaking).

    The first message of a session brings user_id and background (or the intake node has
    them from its profile file); ``submit`` asks the intake to assemble and publish the
    context now. A message may carry only session data (no utterance) or only ``submit``.
    """

    session: Annotated[
        str, StringConstraints(strip_whitespace=True, min_length=1, max_length=128)
    ] = "default"
    request_id: RequestId | None = None
    user_id: (
        Annotated[str, StringConstraints(strip_whitespace=True, min_length=1, max_length=128)]
        | None
    ) = None
    background: Background | None = None
    task: Task | None = None
    parameters: list[Parameter] | None = Field(default=None, min_length=1, max_length=20)
    state_variables: list[StateVariable] | None = Field(default=None, min_length=1, max_length=100)
    utterance: Utterance | None = None
    n_candidates: int | None = Field(default=None, ge=1, le=1000)
    submit: bool = False


class Vocabulary(Model):
    """What a policy set is checked and evaluated against: parameters and state variables."""

    parameters: list[Parameter] = Field(min_length=1)
    state_variables: list[StateVariable] = Field(min_length=1)

    def parameter_map(self) -> dict[str, Parameter]:
        return {p.name: p for p in self.parameters}

    def variable_map(self) -> dict[str, StateVariable]:
        return {v.name: v for v in self.state_variables}


def _require_unique(what: str, names: list[str]) -> None:
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ValueError(f"duplicate {what} names: {', '.join(dupes)}")


__all__ = [
    "MAX_FEEDBACK_CHARS",
    "MAX_UTTERANCES",
    "MAX_UTTERANCE_CHARS",
    "Background",
    "Context",
    "FeedbackMessage",
    "Parameter",
    "Scalar",
    "StateVariable",
    "Task",
    "TaskPhase",
    "Utterance",
    "VariableType",
    "Vocabulary",
]
