"""What every step of one personalization shares: context, gateway, prompts, models."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

from pydantic import BaseModel

from stretch_pref.contracts import Context
from stretch_pref.llm.gateway import Gateway, ModelSpec
from stretch_pref.pipeline.prompts import PromptSet
from stretch_pref.pipeline.settings import ProgressEvent, Settings

T = TypeVar("T", bound=BaseModel)


@dataclass
class RunEnv:
    context: Context
    request_id: str
    gateway: Gateway
    prompts: PromptSet
    reasoning: ModelSpec
    judge: ModelSpec | None
    settings: Settings

    def emit(self, event: ProgressEvent) -> None:
        if self.settings.on_event is not None:
            self.settings.on_event(event)

    def spec_for(self, base: ModelSpec, candidate: int) -> ModelSpec:
        """Candidates differ by seed (base seed + index), so a seeded run is reproducible."""
        if base.seed is None:
            return base
        return dataclasses.replace(base, seed=base.seed + candidate)

    async def ask(
        self,
        step: str,
        inputs: dict[str, Any],
        output: type[T],
        *,
        spec: ModelSpec,
        candidate: int,
        phase: str | None = None,
        validate: Callable[[T], None] | None = None,
        schema: type[BaseModel] | None = None,
    ) -> T:
        """Render ``step``'s prompts for ``inputs`` and get a validated ``output``."""
        messages = self.prompts.render(step, inputs)
        return await self.gateway.complete(
            self.spec_for(spec, candidate),
            output,
            messages,
            request_id=self.request_id,
            step=step,
            phase=phase,
            candidate=candidate,
            validate=validate,
            schema=schema,
        )
