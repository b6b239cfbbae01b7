"""The offline backend: a deterministic OTPF reasoner over feedback text. It is not an LLM.

``respond(inputs)`` answers one step of docs/llm_steps.md from the decoded
``<input_json>`` block: "profile" -> OccupationalProfile, "belief" -> PhaseBeliefs,
"mapping" -> PolicyDraft, each validated against the contracts models. "judge" has no
offline answer (the structural checker judges when no judge model is configured).
Same inputs give the same output, byte for byte: no clocks, no randomness, no set order.

Modules: ``text`` (normalisation, slips, fuzzy matching), ``lexicon`` (word lists),
``patterns`` (phrase matcher), ``semantics`` (what the context's parameters and variables
mean), ``cues`` (intents), ``scope`` (phases, sides, objects, nearness), ``guard``
(instruction-like text), ``otpf`` (domain cues), ``analysis`` (the whole feedback),
``profile``, ``beliefs`` and ``mapper`` (the three steps).
"""

from __future__ import annotations

from typing import Any

from stretch_pref.errors import InputError

BACKEND = "offline"


class UnsupportedStep(ValueError):
    """A step the offline backend does not answer (the judge)."""


_REQUIRED = {
    "profile": ("phase", "feedback"),
    "belief": ("phase", "feedback", "parameters", "state_variables"),
    "mapping": ("parameters", "state_variables"),
}


def respond(inputs: dict[str, Any]) -> dict[str, Any]:
    """One step's reply, as a JSON-ready dict that validates against its output model."""
    if not isinstance(inputs, dict):
        raise InputError("offline backend: inputs must be a JSON object")
    step = inputs.get("step")
    if step == "judge":
        raise UnsupportedStep(
            "the offline backend does not judge: with no judge model configured the "
            "deterministic structural checker alone scores candidates"
        )
    if step not in _REQUIRED:
        raise InputError(f"offline backend: unknown step {step!r}")
    missing = [k for k in _REQUIRED[step] if k not in inputs]
    if missing:
        raise InputError(f"offline backend: {step} inputs lack {', '.join(missing)}")
    if step in ("profile", "belief") and not isinstance(inputs.get("phase"), dict):
        raise InputError(f"offline backend: {step} inputs need phase as an object with an id")
    if step == "profile":
        from stretch_pref.llm.offline.profile import build_profile

        return build_profile(inputs)
    if step == "belief":
        from stretch_pref.llm.offline.beliefs import infer

        return infer(inputs)
    from stretch_pref.llm.offline.mapper import map_policy

    return map_policy(inputs)


__all__ = ["BACKEND", "UnsupportedStep", "respond"]
