"""LLM access: the litellm gateway and its backends (offline, local, replay, any litellm model).

Importing this package does not import litellm; ``stretch_pref.llm.gateway`` does.
"""
