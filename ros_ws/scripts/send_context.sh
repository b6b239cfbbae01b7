#!/usr/bin/env bash
# Send a context file into a running graph and wait for its outcome:
#   send_context.sh CONTEXT [--run-dir DIR] [--timeout S] [--n-candidates N]
# Prints one JSON line; exit 0 deployed, 3 flagged for human review, 2 rejected, 1 timeout.
# The ROS domain is the running graph's (DIR/domain), else $ROS_DOMAIN_ID.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
PYTHON=${PYTHON:-$REPO/.venv/bin/python}
RUN_DIR=$REPO/run/graph
ARGS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --run-dir) RUN_DIR=$2; shift 2 ;;
    *) ARGS+=("$1"); shift ;;
  esac
done
[ ${#ARGS[@]} -gt 0 ] || { echo "usage: send_context.sh CONTEXT [--run-dir DIR] [--timeout S]" >&2; exit 2; }
if [ -f "$RUN_DIR/domain" ]; then export ROS_DOMAIN_ID; ROS_DOMAIN_ID=$(cat "$RUN_DIR/domain"); fi
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
if [ "${STRETCH_PREF_RUNNER:-python}" = ros2 ]; then
  exec ros2 run stretch_pref send_context "${ARGS[@]}"
fi
exec "$PYTHON" -m stretch_pref.nodes.send_context "${ARGS[@]}"
