"""Levels to physical values, and the safety envelope that clamps whatever is asked.

Pure python (no mujoco import): the policy executor imports it to publish the physical
values in force, the simulator and the stretch_sim node use it to move. Every physical
number comes from ``levels.yaml``; the envelope block there bounds them, so a wrong level
table, a bad policy or a missing message can only ever make the robot slower, farther and
more talkative, never faster or closer.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from stretch_pref.contracts.base import one_line_error
from stretch_pref.contracts.context import Parameter
from stretch_pref.errors import InputError

NotifyEvent = Literal["task_start", "task_end", "phase_start", "before_motion", "periodic"]

SPEED = "movement_speed"
STANDOFF = "standoff_distance"
NOTIFY = "notification_frequency"
PARAMETERS = (SPEED, NOTIFY, STANDOFF)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SpeedLevel(_Strict):
    base_speed_mps: float = Field(gt=0)
    base_turn_rate_rps: float = Field(gt=0)
    arm_speed_mps: float = Field(gt=0)
    lift_speed_mps: float = Field(gt=0)


class StandoffLevel(_Strict):
    standoff_m: float = Field(gt=0)


class NotifyLevel(_Strict):
    events: list[NotifyEvent] = Field(min_length=1)
    periodic_s: float | None = Field(default=None, gt=0)
    periodic_within_m: float = Field(default=0.0, ge=0)
    announce_pause_s: float = Field(default=0.0, ge=0, le=5)

    @model_validator(mode="after")
    def _periodic_needs_period(self) -> NotifyLevel:
        if "periodic" in self.events and self.periodic_s is None:
            raise ValueError("a level with periodic notifications needs periodic_s")
        return self


class EnvelopeConfig(_Strict):
    max_base_speed_mps: float = Field(gt=0)
    max_base_turn_rate_rps: float = Field(gt=0)
    max_arm_speed_mps: float = Field(gt=0)
    max_lift_speed_mps: float = Field(gt=0)
    near_user_m: float = Field(ge=0)
    near_user_base_speed_mps: float = Field(gt=0)
    near_user_margin_m: float = Field(default=0.0, ge=0, le=0.5)
    min_standoff_m: float = Field(gt=0)
    brake_decel_mps2: float = Field(gt=0)


class LevelsConfig(_Strict):
    """levels.yaml: per level the physical values, and the envelope that bounds them."""

    movement_speed: dict[str, SpeedLevel] = Field(min_length=1)
    standoff_distance: dict[str, StandoffLevel] = Field(min_length=1)
    notification_frequency: dict[str, NotifyLevel] = Field(min_length=1)
    envelope: EnvelopeConfig

    def levels_of(self, parameter: str) -> list[str]:
        return list(getattr(self, parameter).keys())


@dataclass(frozen=True)
class Limits:
    """What the robot may do right now: the levels in force turned into clamped numbers."""

    levels: Mapping[str, str]
    base_speed: float
    base_turn_rate: float
    arm_speed: float
    lift_speed: float
    standoff: float
    notify_events: frozenset[str]
    periodic_s: float | None
    periodic_within_m: float
    announce_pause_s: float

    def notifies(self, event: str) -> bool:
        return event in self.notify_events


@dataclass(frozen=True)
class Resolved:
    """Levels after the envelope: every parameter present and valid, and what was replaced."""

    levels: dict[str, str]
    replaced: dict[str, str]  # parameter -> why its safe level was used


@cache
def load_levels_config() -> LevelsConfig:
    """The shipped levels.yaml, validated."""
    text = resources.files(__package__).joinpath("levels.yaml").read_text(encoding="utf-8")
    return parse_levels_config(yaml.safe_load(text))


def parse_levels_config(raw: object) -> LevelsConfig:
    try:
        return LevelsConfig.model_validate(raw)
    except ValidationError as exc:
        raise InputError(one_line_error(exc, "levels config")) from None


class SafetyEnvelope:
    """Turns levels into physical limits and holds them inside the envelope.

    ``parameters`` gives each parameter's safe level (DESIGN.md: slowest speed, farthest
    standoff, most notifications), used for anything missing, unknown or invalid.
    """

    def __init__(
        self, config: LevelsConfig | None = None, parameters: list[Parameter] | None = None
    ) -> None:
        self.config = config or load_levels_config()
        if parameters is None:
            from stretch_pref.defaults import default_parameters

            parameters = default_parameters()
        by_name = {p.name: p for p in parameters}
        self._safe: dict[str, str] = {}
        for name in PARAMETERS:
            table = self.config.levels_of(name)
            param = by_name.get(name)
            safe = param.safe_level if param is not None else _safest(name, self.config)
            if safe not in table:
                raise InputError(
                    f"safe level {safe!r} of {name} has no physical value in levels.yaml"
                )
            self._safe[name] = safe

    @property
    def env(self) -> EnvelopeConfig:
        return self.config.envelope

    def safe_levels(self) -> dict[str, str]:
        return dict(self._safe)

    def resolve(self, levels: Mapping[str, object] | None) -> Resolved:
        """Every parameter at a valid level: missing or unknown values become the safe level."""
        out: dict[str, str] = {}
        replaced: dict[str, str] = {}
        given = levels or {}
        for name in PARAMETERS:
            value = given.get(name)
            table = self.config.levels_of(name)
            if isinstance(value, str) and value in table:
                out[name] = value
            else:
                out[name] = self._safe[name]
                replaced[name] = "missing" if value is None else f"invalid level {value!r}"
        return Resolved(out, replaced)

    def limits(self, levels: Mapping[str, object] | None) -> Limits:
        """The clamped physical limits for ``levels`` (resolved first)."""
        lv = self.resolve(levels).levels
        env = self.env
        speed = self.config.movement_speed[lv[SPEED]]
        notify = self.config.notification_frequency[lv[NOTIFY]]
        standoff = self.config.standoff_distance[lv[STANDOFF]].standoff_m
        return Limits(
            levels=lv,
            base_speed=min(speed.base_speed_mps, env.max_base_speed_mps),
            base_turn_rate=min(speed.base_turn_rate_rps, env.max_base_turn_rate_rps),
            arm_speed=min(speed.arm_speed_mps, env.max_arm_speed_mps),
            lift_speed=min(speed.lift_speed_mps, env.max_lift_speed_mps),
            standoff=max(standoff, env.min_standoff_m),
            notify_events=frozenset(notify.events),
            periodic_s=notify.periodic_s,
            periodic_within_m=notify.periodic_within_m,
            announce_pause_s=notify.announce_pause_s,
        )

    def physical_values(self, levels: Mapping[str, object] | None) -> dict[str, float]:
        """The numbers in force, as published in ActiveParameters.physical."""
        lim = self.limits(levels)
        return {
            "base_speed_mps": lim.base_speed,
            "base_turn_rate_rps": lim.base_turn_rate,
            "arm_speed_mps": lim.arm_speed,
            "lift_speed_mps": lim.lift_speed,
            "near_user_base_speed_mps": min(lim.base_speed, self.env.near_user_base_speed_mps),
            "near_user_m": self.env.near_user_m,
            "standoff_m": lim.standoff,
            "min_standoff_m": self.env.min_standoff_m,
            "notify_periodic_s": lim.periodic_s or 0.0,
            "notify_events": float(len(lim.notify_events)),
        }

    def base_speed_cap(self, limits: Limits, gap_m: float) -> float:
        """Largest base speed allowed at footprint gap ``gap_m`` from the user.

        Inside near_user_m the near-user speed; outside it a braking curve down to that
        speed at the boundary, so the base is already slow enough when it crosses it.
        """
        env = self.env
        near = min(limits.base_speed, env.near_user_base_speed_mps)
        room = max(gap_m - env.near_user_m - env.near_user_margin_m, 0.0)
        return min(limits.base_speed, math.sqrt(near * near + 2.0 * env.brake_decel_mps2 * room))

    def closing_speed_cap(self, gap_m: float) -> float:
        """Largest speed toward the user that can still brake before min_standoff_m."""
        room = max(gap_m - self.env.min_standoff_m, 0.0)
        return math.sqrt(2.0 * self.env.brake_decel_mps2 * room)

    def turn_rate_cap(self, limits: Limits, gap_m: float, footprint_radius_m: float) -> float:
        """Largest yaw rate: near the user the footprint's far corner obeys the near speed."""
        cap = limits.base_turn_rate
        if gap_m < self.env.near_user_m and footprint_radius_m > 0:
            cap = min(cap, self.env.near_user_base_speed_mps / footprint_radius_m)
        return cap


def _safest(parameter: str, config: LevelsConfig) -> str:
    """Safe level when no Parameter says: slowest speed, farthest standoff, most notices."""
    if parameter == SPEED:
        table = config.movement_speed
        return min(table, key=lambda k: table[k].base_speed_mps)
    if parameter == STANDOFF:
        table_s = config.standoff_distance
        return max(table_s, key=lambda k: table_s[k].standoff_m)
    table_n = config.notification_frequency
    return max(table_n, key=lambda k: len(table_n[k].events))


@cache
def default_envelope() -> SafetyEnvelope:
    """The envelope of the shipped levels.yaml and default parameters (shared, read-only)."""
    return SafetyEnvelope()


def physical_values(levels: Mapping[str, object] | None) -> dict[str, float]:
    """Physical values of ``levels`` under the default envelope."""
    return default_envelope().physical_values(levels)


def safe_levels() -> dict[str, str]:
    """The safe level of every parameter (speed low, standoff high, notification high)."""
    return default_envelope().safe_levels()


__all__ = [
    "NOTIFY",
    "PARAMETERS",
    "SPEED",
    "STANDOFF",
    "EnvelopeConfig",
    "LevelsConfig",
    "Limits",
    "Resolved",
    "SafetyEnvelope",
    "default_envelope",
    "load_levels_config",
    "parse_levels_config",
    "physical_values",
    "safe_levels",
]
