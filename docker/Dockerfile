# stretch_pref on a full ROS 2 Jazzy install: ros_ws built with colcon, nodes run with
# `ros2 run stretch_pref <node>` by the same graph scripts as the pip install.
#   docker build -f docker/Dockerfile -t stretch_pref .
#   docker run --rm -it stretch_pref                      # the whole graph, headless
#   docker run --rm -it stretch_pref make-free-demo       # see docker/entrypoint.sh
FROM ros:jazzy-ros-base-noble

SHELL ["/bin/bash", "-o", "pipefail", "-c"]

# MuJoCo renders offscreen through EGL (Mesa); colcon builds ros_ws. The apt versions are
# those of the pinned base image's snapshot (Ubuntu noble + ROS Jazzy).
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends \
       python3-venv python3-pip python3-colcon-common-extensions \
       libegl1 libgl1 libgles2 libegl-mesa0 \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/stretch_pref

# Python dependencies ROS does not ship, exactly as locked (hashes verified).
COPY docker/requirements.lock docker/requirements.lock
RUN python3 -m venv --system-site-packages /opt/venv \
    && /opt/venv/bin/pip install --no-cache-dir --require-hashes --no-deps -r docker/requirements.lock

COPY . .
WORKDIR /opt/stretch_pref/ros_ws
RUN source /opt/ros/jazzy/setup.bash \
    && colcon build --symlink-install \
    && colcon list -t | grep -q 'ros.ament_python'
WORKDIR /opt/stretch_pref

ENV PYTHONPATH=/opt/venv/lib/python3.12/site-packages \
    STRETCH_PREF_RUNNER=ros2 \
    PYTHON=/usr/bin/python3 \
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    LITELLM_LOCAL_MODEL_COST_MAP=True \
    LITELLM_OFFLINE_MODE=true \
    MUJOCO_GL=egl

ENTRYPOINT ["/opt/stretch_pref/docker/entrypoint.sh"]
CMD ["graph"]
