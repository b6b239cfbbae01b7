"""The clinical reasoning trace: occupational profiles and preference beliefs (OTPF).

Kept in every output so a clinician can audit why a tree says what it says: each profile
entry and each belief quotes the feedback or background it rests on.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Annotated

from pydantic import Field, StringConstraints, model_validator

from stretch_pref.contracts.base import Identifier, LongText, Model, RequestId, Scalar, ShortText
from stretch_pref.contracts.policy import Op


class OTPFDomain(StrEnum):
    """The five domains of the Occupational Therapy Practice Framework (4th ed.)."""

    CLIENT_FACTORS = "client_factors"
    CONTEXTS = "contexts"
    PERFORMANCE_PATTERNS = "performance_patterns"
    PERFORMANCE_SKILLS = "performance_skills"
    OCCUPATIONS = "occupations"

    @property
    def title(self) -> str:  # type: ignore[override]
        return self.value.replace("_", " ").title()


Quote = Annotated[str, StringConstraints(strip_whitespace=True, min_length=1, max_length=2_000)]


class Evidence(Model):
    """A verbatim quote and where it comes from."""

    quote: Quote
    source: str = Field(default="feedback", pattern=r"^(feedback|background)(\[\d+\])?$")


class ProfileEntry(Model):
    """One classified finding: a domain, an optional OTPF subcategory, and its evidence."""

    domain: OTPFDomain
    subcategory: ShortText = ""
    finding: LongText
    evidence: list[Evidence] = Field(default_factory=list, max_length=20)


class OccupationalProfile(Model):
    """Step 1a for one phase t_i: B, t_i and F classified into OTPF domains."""

    phase: Identifier
    entries: list[ProfileEntry] = Field(default_factory=list, max_length=50)
    summary: LongText = ""


class Condition(Model):
    """One atomic test on an observable state variable, as a belief's IF states it."""

    variable: Identifier
    op: Op
    value: Scalar | list[Scalar]
    text: ShortText = ""


class IfThen(Model):
    """IF every condition holds THEN the parameter takes ``then`` (a conjunction)."""

    when: list[Condition] = Field(min_length=1, max_length=4)
    then: Identifier
    text: ShortText = ""


class Because(Model):
    """The clinical justification: narrative text, the OTPF domains it rests on, quotes."""

    text: LongText
    domains: list[OTPFDomain] = Field(min_length=1, max_length=5)
    quotes: list[Quote] = Field(default_factory=list, max_length=10)


class Belief(Model):
    """Step 1b: DEFAULT level, IF/THEN exceptions, BECAUSE, for one parameter."""

    parameter: Identifier
    default: Identifier
    exceptions: list[IfThen] = Field(default_factory=list, max_length=12)
    because: Because
    phase: Identifier | None = Field(default=None, description="The phase it was inferred in.")


class PhaseReasoning(Model):
    """The reasoning chain's output for one phase: its profile and the beliefs it inferred."""

    phase: Identifier
    profile: OccupationalProfile
    beliefs: list[Belief] = Field(default_factory=list, max_length=20)


class PhaseBeliefs(Model):
    """What the belief step returns for one phase: the updated belief per parameter.

    Parameters it leaves out keep their earlier belief (``pipeline`` merges by parameter).
    """

    beliefs: list[Belief] = Field(default_factory=list, max_length=20)


class BeliefSet(Model):
    """Clinical reasoning of candidate i: per-phase reasoning and the merged belief list."""

    request_id: RequestId
    candidate: int = Field(ge=0, le=1000)
    phases: list[PhaseReasoning] = Field(default_factory=list, max_length=50)
    beliefs: list[Belief] = Field(default_factory=list, max_length=50)
    backend: ShortText = ""
    model: ShortText = ""
    error: ShortText = Field(default="", description="Why this candidate's reasoning failed.")

    @model_validator(mode="after")
    def _beliefs_or_error(self) -> BeliefSet:
        if not self.beliefs and not self.error:
            raise ValueError("a belief set needs beliefs (or an error saying why it has none)")
        return self


__all__ = [
    "Because",
    "Belief",
    "BeliefSet",
    "Condition",
    "Evidence",
    "IfThen",
    "OTPFDomain",
    "OccupationalProfile",
    "PhaseBeliefs",
    "PhaseReasoning",
    "ProfileEntry",
    "Quote",
]
