"""The preference pipeline of paper section III: clinical reasoning, policy mapping,
judging and selection over N concurrent candidates (no rclpy, shared by the nodes and the
``stretch-pref personalize`` command).

Importing this package does not import litellm; ``stretch_pref.pipeline.personalize`` does.
"""
