"""The only place litellm is imported: its offline switches are set first.

With LITELLM_LOCAL_MODEL_COST_MAP and LITELLM_OFFLINE_MODE set before the import, litellm
opens no network connection on import (it otherwise fetches its model cost map). Every
module of stretch_pref.llm imports litellm through here.
"""

from __future__ import annotations

import os
import warnings

os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")
os.environ.setdefault("LITELLM_OFFLINE_MODE", "true")
# litellm's own TypedDicts use ReadOnly, which pydantic warns about when it first builds them.
warnings.filterwarnings("ignore", message=".*using the `ReadOnly` qualifier", category=UserWarning)
# A call cancelled by early stop inside litellm's dispatch leaves its handler coroutine unawaited.
warnings.filterwarnings(
    "ignore", message="coroutine '.*acompletion' was never awaited", category=RuntimeWarning
)

import litellm  # noqa: E402
from litellm import CustomLLM  # noqa: E402
from litellm.types.utils import ModelResponse, Usage  # noqa: E402

litellm.suppress_debug_info = True
litellm.telemetry = False

__all__ = ["CustomLLM", "ModelResponse", "Usage", "litellm"]
