"""ament_python package: the same stretch_pref code (a symlink to ../../../src/stretch_pref),
so `ros2 run stretch_pref <node>` works on a full ROS 2 Jazzy install.

The Python dependencies that ROS does not provide (pydantic, litellm, mujoco, rosbags, ...)
come from the repository's requirements.lock: `pip install --require-hashes -r requirements.lock`.
"""

from glob import glob

from setuptools import find_packages, setup

NODES = (
    "feedback_intake",
    "clinical_reasoning",
    "policy_mapping",
    "judge",
    "policy_executor",
    "stretch_sim",
    "recorder",
    "send_context",
)

setup(
    name="stretch_pref",
    version="0.1.0",
    packages=find_packages(include=["stretch_pref", "stretch_pref.*"]),
    package_data={"stretch_pref": ["defaults/*.yaml", "sim/*.yaml", "sim/assets/*", "prompts/*.j2"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/stretch_pref"]),
        ("share/stretch_pref", ["package.xml"]),
        ("share/stretch_pref/config", glob("config/*.yaml")),
    ],
    zip_safe=False,
    maintainer="stretch_pref team",
    maintainer_email="team@stretch-pref.invalid",
    description="Natural-language preference learning for a Stretch 3 (ROS 2 Jazzy nodes).",
    license="Apache-2.0",
    entry_points={"console_scripts": [f"{n} = stretch_pref.nodes.{n}:main" for n in NODES]},
)
