"""The simulated Stretch 3 doing the meal-preparation task (pure MuJoCo, no rclpy).

Modules: ``scene`` (the robot and the kitchen), ``world`` (physics and actuators),
``observe`` (the state vocabulary from the physics), ``task`` (the seven-phase controller),
``runner`` (the whole task, measured), ``session`` (objects in order and the driver's
services: the stretch_sim node's core), ``planner`` and ``geometry`` (plan view), ``envelope`` (levels to physical values, clamped;
importable without MuJoCo), ``render`` (offscreen PNGs). Import the submodule you need:
this package imports nothing, so the policy executor can use the envelope cheaply.
"""
