"""Levels to physical values, and the safety envelope that clamps whatever is asked."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest
import yaml

from stretch_pref.defaults import default_parameters
from stretch_pref.errors import InputError
from stretch_pref.sim.envelope import (
    SafetyEnvelope,
    load_levels_config,
    parse_levels_config,
    physical_values,
    safe_levels,
)


def test_the_design_values_of_every_level() -> None:
    for level, base, arm in (("low", 0.10, 0.04), ("medium", 0.20, 0.08), ("high", 0.30, 0.12)):
        v = physical_values({"movement_speed": level})
        assert (v["base_speed_mps"], v["arm_speed_mps"], v["lift_speed_mps"]) == (base, arm, arm)
    for level, gap in (("low", 0.35), ("medium", 0.60), ("high", 0.90)):
        assert physical_values({"standoff_distance": level})["standoff_m"] == gap
    v = physical_values({})
    assert v["near_user_base_speed_mps"] == 0.10  # the safe speed is below the near-user cap
    assert physical_values({"movement_speed": "high"})["near_user_base_speed_mps"] == 0.15
    assert v["near_user_m"] == 1.0 and v["min_standoff_m"] == 0.25


def test_notification_semantics() -> None:
    env = SafetyEnvelope()
    low = env.limits({"notification_frequency": "low"})
    medium = env.limits({"notification_frequency": "medium"})
    high = env.limits({"notification_frequency": "high"})
    assert low.notify_events == {"task_start", "task_end"}
    assert medium.notify_events == low.notify_events | {"phase_start"}
    assert high.notify_events == medium.notify_events | {"before_motion", "periodic"}
    assert high.periodic_s == 5.0 and high.periodic_within_m == 1.5
    assert low.periodic_s is None


def test_safe_levels_come_from_the_vocabulary() -> None:
    assert safe_levels() == {
        "movement_speed": "low",
        "notification_frequency": "high",
        "standoff_distance": "high",
    }
    assert {p.name: p.safe_level for p in default_parameters()} == safe_levels()


@pytest.mark.parametrize(
    "asked",
    [None, {}, {"movement_speed": "warp"}, {"movement_speed": 3}, {"standoff_distance": ""}],
)
def test_missing_or_invalid_levels_become_the_safe_level(asked: dict | None) -> None:
    env = SafetyEnvelope()
    resolved = env.resolve(asked)
    assert set(resolved.levels) == {"movement_speed", "notification_frequency", "standoff_distance"}
    for name, level in resolved.levels.items():
        if asked and name in asked and asked[name] in ("low", "medium", "high"):
            assert level == asked[name]
        else:
            assert level == safe_levels()[name] and name in resolved.replaced


def _config_with(**overrides: object) -> dict:
    raw = yaml.safe_load(yaml.safe_dump(load_levels_config().model_dump()))
    for path, value in overrides.items():
        section, level, key = path.split("__")
        raw[section][level][key] = value
    return raw


def test_the_envelope_clamps_a_level_table_that_asks_too_much() -> None:
    raw = _config_with(
        movement_speed__high__base_speed_mps=2.0,
        movement_speed__high__arm_speed_mps=1.0,
        standoff_distance__low__standoff_m=0.05,
    )
    env = SafetyEnvelope(parse_levels_config(raw))
    lim = env.limits({"movement_speed": "high", "standoff_distance": "low"})
    assert lim.base_speed == 0.30 and lim.arm_speed == 0.12
    assert lim.standoff == 0.25


def test_near_the_user_the_base_is_capped_and_brakes_before_the_line() -> None:
    env = SafetyEnvelope()
    high = env.limits({"movement_speed": "high"})
    assert env.base_speed_cap(high, 0.5) == 0.15
    assert env.base_speed_cap(high, 0.99) == 0.15
    assert env.base_speed_cap(high, 3.0) == 0.30
    # The braking curve: at most 0.15 m/s once within the margin, rising smoothly outside.
    caps = [env.base_speed_cap(high, 1.0 + d) for d in (0.0, 0.03, 0.04, 0.06, 0.2)]
    assert caps[0] == pytest.approx(0.15) and caps[1] == pytest.approx(0.15)
    assert caps == sorted(caps) and 0.15 < caps[2] < caps[3] < 0.30 and caps[-1] == 0.30
    low = env.limits({"movement_speed": "low"})
    assert env.base_speed_cap(low, 0.5) == 0.10  # never faster than the level either


def test_closing_speed_and_turning_near_the_user() -> None:
    env = SafetyEnvelope()
    assert env.closing_speed_cap(0.25) == 0.0
    assert env.closing_speed_cap(0.20) == 0.0
    assert env.closing_speed_cap(0.35) == pytest.approx(math.sqrt(2 * 0.5 * 0.10))
    high = env.limits({"movement_speed": "high"})
    assert env.turn_rate_cap(high, 3.0, 0.34) == 0.9
    assert env.turn_rate_cap(high, 0.5, 0.34) == pytest.approx(0.15 / 0.34)


def test_a_broken_levels_file_is_an_input_error() -> None:
    raw = _config_with(movement_speed__low__base_speed_mps=-1)
    with pytest.raises(InputError, match="levels config"):
        parse_levels_config(raw)


def test_the_envelope_imports_without_mujoco() -> None:
    code = (
        "import sys, stretch_pref.sim.envelope as e; e.physical_values({}); "
        "sys.exit(1 if 'mujoco' in sys.modules else 0)"
    )
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == 0
