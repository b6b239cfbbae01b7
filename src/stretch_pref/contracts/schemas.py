"""JSON Schema export of every payload model, and the staleness check CI relies on."""

from __future__ import annotations

import json
from pathlib import Path

from stretch_pref.contracts import SCHEMA_MODELS


def render_schemas() -> dict[str, str]:
    """file name -> schema text, deterministic (sorted keys, trailing newline)."""
    out = {}
    for name, model in SCHEMA_MODELS.items():
        schema = model.model_json_schema()
        schema["$id"] = f"stretch_pref/{name}.schema.json"
        out[f"{name}.schema.json"] = json.dumps(schema, indent=2, sort_keys=True) + "\n"
    return out


def write_schemas(directory: str | Path) -> list[Path]:
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    wanted = render_schemas()
    for old in d.glob("*.schema.json"):
        if old.name not in wanted:
            old.unlink()
    paths = []
    for fname, text in wanted.items():
        path = d / fname
        path.write_text(text, encoding="utf-8")
        paths.append(path)
    return paths


def stale_schemas(directory: str | Path) -> list[str]:
    """Names whose file is missing, differs, or should not be there."""
    d = Path(directory)
    wanted = render_schemas()
    stale = [
        f
        for f, text in wanted.items()
        if not (d / f).is_file() or (d / f).read_text(encoding="utf-8") != text
    ]
    stale += [p.name for p in d.glob("*.schema.json") if p.name not in wanted]
    return sorted(stale)
