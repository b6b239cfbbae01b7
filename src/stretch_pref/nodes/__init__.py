"""Thin rclpy nodes: each converts messages, holds declared parameters and calls the core.

Every node is its own process (``python -m stretch_pref.nodes.<name>`` or
``ros2 run stretch_pref <name>``); ``common`` holds the topic table and QoS they share.
"""
