"""The prompts of the four steps: strict Jinja templates in prompts/, rendered per call.

Each step has ``<step>.system.j2`` and ``<step>.user.j2``. Rendering is strict (a missing
variable is an error) and sandboxed, and the person's words reach a template only inside
the ``input_json`` block written by ``encode_inputs``: a variable's content is never
parsed as template code, so feedback saying ``{{ x }}`` or ``{% if %}`` stays literal text.
"""

from __future__ import annotations

import hashlib
import os
from functools import cache
from pathlib import Path
from typing import Any

import jinja2
from jinja2.sandbox import SandboxedEnvironment

from stretch_pref.llm.protocol import STEPS, encode_inputs

#: Where the templates live: $STRETCH_PREF_PROMPTS, else the package's prompts/ (a symlink to
#: prompts/ at the repository root, copied into wheels as package data).
ENV_VAR = "STRETCH_PREF_PROMPTS"
DEFAULT_DIR = Path(__file__).resolve().parent.parent / "prompts"
if not DEFAULT_DIR.is_dir():  # a checkout whose symlink was not kept
    DEFAULT_DIR = Path(__file__).resolve().parents[3] / "prompts"


def prompts_dir(override: str | Path | None = None) -> Path:
    return Path(override or os.environ.get(ENV_VAR) or DEFAULT_DIR)


class PromptSet:
    """The loaded templates of one prompts directory."""

    def __init__(self, directory: str | Path | None = None) -> None:
        self.directory = prompts_dir(directory)
        if not self.directory.is_dir():
            raise FileNotFoundError(
                f"prompts directory {self.directory} does not exist "
                f"(set {ENV_VAR} or --prompts-dir to the repository's prompts/)"
            )
        self.env = SandboxedEnvironment(
            loader=jinja2.FileSystemLoader(str(self.directory)),
            undefined=jinja2.StrictUndefined,
            autoescape=False,
            trim_blocks=True,
            lstrip_blocks=True,
            keep_trailing_newline=False,
        )
        self.templates = {
            (step, role): self.env.get_template(f"{step}.{role}.j2")
            for step in STEPS
            for role in ("system", "user")
        }
        digest = hashlib.sha256()
        for path in sorted(self.directory.glob("*.j2")):
            digest.update(path.name.encode() + b"\0" + path.read_bytes())
        #: Changes whenever any template does (recorded runs replay only with the same prompts).
        self.version = digest.hexdigest()[:12]

    def render(self, step: str, inputs: dict[str, Any], **view: Any) -> list[dict[str, str]]:
        """[system, user] messages for ``step``; ``view`` holds the templates' other variables.

        The inputs go at the end of the user message as the tagged JSON block; templates see
        them as ``input_json`` and may also read the inputs' top-level keys (trusted
        structure such as parameters and state variables, never re-parsed as templates).
        """
        if inputs.get("step") != step:
            raise ValueError(f"inputs are for step {inputs.get('step')!r}, not {step!r}")
        variables = {**inputs, **view, "input_json": encode_inputs(inputs)}
        system = self.templates[(step, "system")].render(variables).strip()
        user = self.templates[(step, "user")].render(variables).strip()
        if not user.endswith("</input_json>"):
            raise ValueError(f"{step}.user.j2 must end with the input_json block")
        return [{"role": "system", "content": system}, {"role": "user", "content": user}]


@cache
def default_prompts() -> PromptSet:
    return PromptSet()
