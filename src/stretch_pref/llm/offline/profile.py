"""Step 1a, the Occupational Profile of phase t_i: B, t_i and F sorted into OTPF domains.

The background gives Client Factors (the diagnosis and what it means for body functions)
and Contexts (mobility aid, input methods, age, people); the phase gives the occupation
being supported; the feedback this phase takes up (see ``analysis``) gives domain cues and
the preferences stated, each quoted verbatim from the utterance it came from.
"""

from __future__ import annotations

from typing import Any

from stretch_pref.contracts import Evidence, OccupationalProfile, ProfileEntry
from stretch_pref.llm.offline.analysis import Statement, analyse
from stretch_pref.llm.offline.cues import Intent
from stretch_pref.llm.offline.otpf import background_facts
from stretch_pref.llm.offline.semantics import Semantics

_WANTS = {
    "speed": ("faster movement", "slower movement"),
    "distance": ("more distance from them", "less distance"),
    "notification": ("more notifications", "fewer notifications"),
}


def build_profile(inputs: dict[str, Any]) -> dict[str, Any]:
    """The ``profile`` step for ``inputs['phase']``."""
    sem = Semantics.from_inputs(inputs)
    phase = inputs["phase"]
    pid, desc = str(phase["id"]), str(phase.get("description", ""))
    analysis = analyse(inputs.get("feedback", []), sem)
    entries: dict[tuple[str, str, str], ProfileEntry] = {}

    def add(domain: str, sub: str, finding: str, quote: str | None, source: str) -> None:
        key = (domain, sub, finding)
        entry = entries.get(key)
        if entry is None:
            if len(entries) >= 50:
                return
            entry = ProfileEntry(
                domain=domain, subcategory=sub[:2_000], finding=finding[:19_000], evidence=[]
            )  # type: ignore[arg-type]
            entries[key] = entry
        if (
            quote
            and len(entry.evidence) < 20
            and all(e.quote != quote[:2_000] for e in entry.evidence)
        ):
            entry.evidence.append(Evidence(quote=quote[:2_000], source=source))

    for fact in background_facts(inputs.get("background") or {}):
        add(fact.domain, fact.subcategory, fact.finding, fact.quote, "background")
    add(
        "occupations",
        "task phase (meal preparation and delivery)",
        f"phase {pid}: {desc}".strip(),
        None,
        "feedback",
    )
    relevant = [s for s in analysis.statements if s.emit_phase == pid or pid in s.phases]
    for st in relevant:
        source = f"feedback[{st.utterance}]"
        for h in st.hits:
            add(h.domain, h.subcategory, f'{h.finding} ("{h.words}")', st.quote, source)
        for intent in st.intents:
            add("client_factors", "values and beliefs", _wants(intent, st), st.quote, source)
    count = len(inputs.get("phases", [])) or int(phase.get("count", 1) or 1)
    summary = [
        f"Phase {int(phase.get('index', 0)) + 1} of {count}, {pid}: {len(relevant)} statement(s) bear on it."
    ]
    notes = sorted({n for st in relevant for n in st.notes})
    if notes:
        summary.append("Not observable: " + "; ".join(notes[:5]) + ".")
    aside = [q for _, q, ph in analysis.set_aside if ph == pid]
    if aside:
        summary.append(
            f"{len(aside)} instruction-like sentence(s) set aside as data, not preference."
        )
    prior = inputs.get("prior") or []
    if prior:
        summary.append(
            f"Builds on {len(prior)} earlier phase(s): "
            + ", ".join(str(p.get("phase")) for p in prior if isinstance(p, dict))[:500]
            + "."
        )
    profile = OccupationalProfile(
        phase=pid, entries=list(entries.values()), summary=" ".join(summary)
    )
    return profile.model_dump(mode="json")


def _wants(intent: Intent, st: Statement) -> str:
    where = f" during {', '.join(st.phases)}" if st.phases else ""
    name = intent.family.split(":", 1)[-1]
    if intent.kind == "level":
        return f"asks for {name} at {intent.level}{where}"
    if intent.direction == 0:
        return f"is content with the current {name}{where}"
    more, less = _WANTS.get(intent.family, (f"a higher {name}", f"a lower {name}"))
    wish = more if intent.direction > 0 else less
    how = " strongly" if intent.strength >= 2 else (" tentatively" if intent.hedged else "")
    why = " (read from discomfort)" if intent.kind == "inferred" else ""
    return f"wants{how} {wish}{where}{why}"


__all__ = ["build_profile"]
