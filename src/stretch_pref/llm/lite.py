"""The only place litellm is imported: its offline switches are set first.

With LITELLM_LOCAL_MODEL_COST_MAP and LITELLM_OFFLINE_MODE set before the import, litellm
opens no network connection on import (it otherwise fetches its model cost map). Every
module of stretch_pref.llm imports litellm through here.
"""

from __future__ import annotations

import os

os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")
os.environ.setdefault("LITELLM_OFFLINE_MODE", "true")

import litellm
from litellm import CustomLLM
from litellm.types.utils import ModelResponse, Usage

litellm.suppress_debug_info = True
litellm.telemetry = False

__all__ = ["CustomLLM", "ModelResponse", "Usage", "litellm"]
