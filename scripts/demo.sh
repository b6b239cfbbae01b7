#!/usr/bin/env bash
# The main job (`make demo`): the whole node graph on the simulated Stretch 3, offline
# backend, one bundled participant personalized (N=10), the meal task run under the
# deployed policy, everything recorded, and a summary read back from the bag.
#
#   scripts/demo.sh [CONTEXT_FILE]      (default: examples/participants/P01_als_slow_near.yaml)
#
# Environment: ROS_DOMAIN_ID (default: one of 120-199 from the pid), N_CANDIDATES (10),
# MODEL / JUDGE_MODEL (litellm model strings; unset = the offline backend and the checker),
# BAG (where to record; default bags/<timestamp>), STATE_RATE (task states per simulated
# second, 10), OBJECTS (comma-separated, default cup), SCENE (front, left, right or a file).
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/.." && pwd)
PYTHON=${PYTHON:-$REPO/.venv/bin/python}
CONTEXT=${1:-$REPO/examples/participants/P01_als_slow_near.yaml}
STAMP=$(date +%Y%m%d-%H%M%S)
RUN=$REPO/run/demo-$STAMP
BAG=${BAG:-$REPO/bags/$STAMP}
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-$((120 + $$ % 80))}
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST PYTHON
GRAPH=$REPO/ros_ws/scripts/graph.sh
N=${N_CANDIDATES:-10}

[ -f "$CONTEXT" ] || { echo "demo: no context file $CONTEXT" >&2; exit 2; }
PARAMS=(
  -p "recorder.output:=$BAG"
  -p "stretch_sim.start_on:=policy"
  -p "stretch_sim.real_time_factor:=0.0"
  -p "policy_executor.state_dir:=$RUN/state/policy_executor"
  -p "judge.state_dir:=$RUN/state/judge"
  -p "feedback_intake.n_candidates:=$N"
  -p "stretch_sim.rate:=${STATE_RATE:-10.0}"
  -p "stretch_sim.objects:=[${OBJECTS:-cup}]"
  -p "stretch_sim.scene:=${SCENE:-front}"
)
for node in clinical_reasoning policy_mapping judge; do
  [ -n "${MODEL:-}" ] && PARAMS+=(-p "$node.model:=$MODEL")
  [ -n "${JUDGE_MODEL:-}" ] && PARAMS+=(-p "$node.judge_model:=$JUDGE_MODEL")
done

mkdir -p "$RUN"
t0=$SECONDS
echo "demo: starting the graph on ROS_DOMAIN_ID=$ROS_DOMAIN_ID (run dir $RUN)"
"$GRAPH" up --run-dir "$RUN" "${PARAMS[@]}" > "$RUN/graph.log" 2>&1 &
SUPERVISOR=$!
stop_graph() {
  "$GRAPH" down --run-dir "$RUN" > /dev/null 2>&1 || true
  wait "$SUPERVISOR" 2>/dev/null || true
}
trap stop_graph EXIT
trap 'exit 130' INT TERM
ready=0
for _ in $(seq 1800); do  # up to 180 s, while the supervisor lives
  [ -f "$RUN/ready" ] && { ready=1; break; }
  kill -0 "$SUPERVISOR" 2>/dev/null || break
  sleep 0.1
done
if [ $ready -ne 1 ]; then
  echo "demo: the graph did not come up; see $RUN/graph.log and $RUN/logs/" >&2
  cat "$RUN/graph.log" >&2
  exit 1
fi
echo "demo: graph ready in $((SECONDS - t0)) s; personalizing $(basename "$CONTEXT") (N=$N)"

set +e
OUTCOME=$("$PYTHON" -m stretch_pref.nodes.send_context "$CONTEXT" --timeout 180 --n-candidates "$N")
rc=$?
set -e
echo "demo: outcome $OUTCOME"
case $rc in
  0) echo "demo: policy deployed after $((SECONDS - t0)) s; the robot runs the meal task under it" ;;
  3) echo "demo: flagged for human review: nothing deployed, the robot would stay at its safe levels" >&2 ;;
  *) echo "demo: personalization failed (exit $rc); see $RUN/logs/" >&2; exit "$rc" ;;
esac

if [ $rc -eq 0 ]; then
  if ! "$PYTHON" -m stretch_pref.nodes.graph_monitor task-done --timeout 600 > "$RUN/task.json"; then
    echo "demo: the task did not complete; see $RUN/logs/stretch_sim.log" >&2
    rc=1
  fi
  echo "demo: task finished after $((SECONDS - t0)) s"
fi

stop_graph
trap - EXIT
graph_status=$(cat "$RUN/exit_status" 2>/dev/null || echo 1)
if [ "$graph_status" != 0 ]; then
  echo "demo: a node died during the run; see $RUN/graph.log" >&2
  cat "$RUN/graph.log" >&2
  rc=1
fi
echo
"$PYTHON" -m stretch_pref.cli.main bag summary "$BAG"
echo
echo "demo: done in $((SECONDS - t0)) s. Logs: $RUN/logs/  Bag: $BAG"
echo "      more: stretch-pref bag info $BAG | stretch-pref plot $BAG --out timeline.png"
exit "$rc"
