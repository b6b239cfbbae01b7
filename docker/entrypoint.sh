#!/usr/bin/env bash
# Container entry point: source ROS and the built workspace, then run a graph script.
#   graph            start the whole graph (ros_ws/scripts/graph.sh up)
#   demo             the main job: graph, bundled participant, meal task, summary
#   <anything else>  run it as a command in the sourced environment
set -eo pipefail
# shellcheck disable=SC1091
source /opt/ros/jazzy/setup.bash
# shellcheck disable=SC1091
source /opt/stretch_pref/ros_ws/install/setup.bash
export PYTHONPATH=/opt/venv/lib/python3.12/site-packages:${PYTHONPATH}
cd /opt/stretch_pref
case "${1:-graph}" in
  graph) shift || true; exec ros_ws/scripts/graph.sh up "$@" ;;
  demo) shift || true; exec scripts/demo.sh "$@" ;;
  *) exec "$@" ;;
esac
