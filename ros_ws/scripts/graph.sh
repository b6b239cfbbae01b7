#!/usr/bin/env bash
# Start, watch and stop the stretch_pref node graph: every node its own process.
#
#   graph.sh up     [--run-dir DIR] [--domain N] [--params FILE] [--nodes "a b ..."]
#                   [--respawn "a b ..."] [--respawn-delay S] [-p node.name:=value ...]
#                   starts the nodes, waits until each announces ready on /pref/status, then
#                   supervises them in the foreground: Ctrl-C, SIGTERM or `graph.sh down`
#                   stops them all (recorder last); a node that dies stops the graph and
#                   makes `up` exit 1, naming it, unless it is listed in --respawn: then it
#                   is started again after --respawn-delay seconds (as ROS 2 launch's
#                   respawn_delay), at most MAX_RESPAWNS times.
#   graph.sh down   [--run-dir DIR]     stop a running graph (signals its supervisor)
#   graph.sh status [--run-dir DIR]     which nodes run, with their pids
#   graph.sh wait-ready [--run-dir DIR] [--timeout S]   block until `up` reports ready
#
# Logs go to DIR/logs/<node>.log, pids to DIR/pids/<node>.pid, the domain to DIR/domain.
# The nodes run as `$PYTHON -m stretch_pref.nodes.<node>` (the repository's .venv by
# default), or as `ros2 run stretch_pref <node>` with STRETCH_PREF_RUNNER=ros2 after
# sourcing a colcon-built ros_ws on a full ROS 2 Jazzy install.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
PYTHON=${PYTHON:-$REPO/.venv/bin/python}
RUNNER=${STRETCH_PREF_RUNNER:-python}
ALL_NODES="recorder stretch_sim policy_executor judge policy_mapping clinical_reasoning feedback_intake"
STOP_GRACE_S=${STOP_GRACE_S:-10}

die() { echo "graph.sh: $*" >&2; exit 2; }

cmd=${1:-}; [ -n "$cmd" ] || die "usage: graph.sh up|down|status|wait-ready [options]"; shift
RUN_DIR=$REPO/run/graph
DOMAIN=${ROS_DOMAIN_ID:-42}
PARAMS=$REPO/ros_ws/src/stretch_pref/config/graph.yaml
NODES=$ALL_NODES
TIMEOUT=60
RESPAWN=""
RESPAWN_DELAY=0
MAX_RESPAWNS=${MAX_RESPAWNS:-5}
EXTRA=()
while [ $# -gt 0 ]; do
  case "$1" in
    --run-dir) RUN_DIR=$2; shift 2 ;;
    --domain) DOMAIN=$2; shift 2 ;;
    --params) PARAMS=$2; shift 2 ;;
    --nodes) NODES=$2; shift 2 ;;
    --timeout) TIMEOUT=$2; shift 2 ;;
    --respawn) RESPAWN=$2; shift 2 ;;
    --respawn-delay) RESPAWN_DELAY=$2; shift 2 ;;
    -p) EXTRA+=("$2"); shift 2 ;;
    *) die "unknown option $1" ;;
  esac
done
case "$DOMAIN" in ''|*[!0-9]*) die "--domain must be a number 0-232" ;; esac
[ "$DOMAIN" -le 232 ] || die "--domain must be a number 0-232"
export ROS_DOMAIN_ID=$DOMAIN
export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
export LITELLM_LOCAL_MODEL_COST_MAP=True LITELLM_OFFLINE_MODE=${LITELLM_OFFLINE_MODE:-true}
export PYTHONUNBUFFERED=1
PIDS=$RUN_DIR/pids
LOGS=$RUN_DIR/logs

running() {  # the pid runs (a zombie, exited but not yet reaped by its parent, does not)
  local state
  kill -0 "$1" 2>/dev/null || return 1
  state=$(awk '{print $3}' "/proc/$1/stat" 2>/dev/null || echo "?")
  [ "$state" != Z ]
}
alive() { [ -f "$1" ] && running "$(cat "$1")"; }

build_cmd() {  # CMD=(the command line of one node, with its parameters)
  local node=$1 kv value overrides=""
  local args=(--ros-args -r "__node:=$node")
  [ -f "$PARAMS" ] && args+=(--params-file "$PARAMS")
  # -p node.name:=value goes in a params file of its own, after $PARAMS: a plain
  # `--ros-args -p` is a /** override, and a node's own block in $PARAMS beats that.
  for kv in "${EXTRA[@]+"${EXTRA[@]}"}"; do
    case "$kv" in "$node".*)
      kv=${kv#"$node".}
      value=${kv#*:=}; [ -n "$value" ] || value='""'
      overrides+="    ${kv%%:=*}: $value"$'\n' ;;
    esac
  done
  if [ -n "$overrides" ]; then
    mkdir -p "$RUN_DIR/params"
    printf '%s:\n  ros__parameters:\n%s' "$node" "$overrides" > "$RUN_DIR/params/$node.yaml"
    args+=(--params-file "$RUN_DIR/params/$node.yaml")
  fi
  if [ "$RUNNER" = ros2 ]; then
    CMD=(ros2 run stretch_pref "$node" "${args[@]}")
  else
    CMD=("$PYTHON" -m "stretch_pref.nodes.$node" "${args[@]}")
  fi
}

stop_pid() {  # SIGINT, then SIGTERM, then SIGKILL, each after a grace period
  local pid=$1 name=$2 sig waited
  for sig in INT TERM KILL; do
    running "$pid" || return 0
    kill -s "$sig" "$pid" 2>/dev/null || true
    waited=0
    while running "$pid" && [ $waited -lt $((STOP_GRACE_S * 10)) ]; do
      sleep 0.1; waited=$((waited + 1))
    done
    running "$pid" || return 0
    echo "graph.sh: $name (pid $pid) ignored SIG$sig" >&2
  done
}

stop_all() {  # reverse start order: the recorder, started first, stops last
  local node order=""
  for node in $NODES; do order="$node $order"; done
  for node in $order; do
    if alive "$PIDS/$node.pid"; then stop_pid "$(cat "$PIDS/$node.pid")" "$node"; fi
    rm -f "$PIDS/$node.pid"
  done
}

start_node() {
  build_cmd "$1"
  setsid "${CMD[@]}" >>"$LOGS/$1.log" 2>&1 < /dev/null &
  echo $! > "$PIDS/$1.pid"
}

up() {
  mkdir -p "$PIDS" "$LOGS"
  if alive "$PIDS/supervisor.pid"; then die "a graph already runs in $RUN_DIR (pid $(cat "$PIDS/supervisor.pid"))"; fi
  echo "$DOMAIN" > "$RUN_DIR/domain"
  echo $$ > "$PIDS/supervisor.pid"
  rm -f "$RUN_DIR/ready" "$RUN_DIR/exit_status"
  local stopping=0 status=0 node pid rc
  declare -A respawns=()
  trap 'stopping=1' INT TERM
  trap 'stop_all; rm -f "$PIDS/supervisor.pid"' EXIT
  for node in $NODES; do start_node "$node"; done
  local t0=$SECONDS
  if ! "$PYTHON" -m stretch_pref.nodes.graph_monitor ready $NODES --timeout "$TIMEOUT" \
      --out "$RUN_DIR/ready.json" > "$LOGS/graph_monitor.log" 2>&1; then
    echo "graph.sh: not every node became ready within ${TIMEOUT}s: $(cat "$RUN_DIR/ready.json")" >&2
    echo 1 > "$RUN_DIR/exit_status"; exit 1
  fi
  mv "$RUN_DIR/ready.json" "$RUN_DIR/ready"
  echo "graph.sh: $(echo $NODES | wc -w) nodes ready on ROS_DOMAIN_ID=$DOMAIN in $((SECONDS - t0))s; logs in $LOGS"
  while [ $stopping -eq 0 ]; do
    for node in $NODES; do
      if ! alive "$PIDS/$node.pid"; then
        pid=$(cat "$PIDS/$node.pid" 2>/dev/null || echo "?")
        wait "$pid" 2>/dev/null && rc=0 || rc=$?
        if [[ " $RESPAWN " == *" $node "* ]] && [ "${respawns[$node]:-0}" -lt "$MAX_RESPAWNS" ]; then
          respawns[$node]=$(( ${respawns[$node]:-0} + 1 ))
          echo "graph.sh: node $node (pid $pid) died (exit $rc); respawning in ${RESPAWN_DELAY}s (${respawns[$node]}/$MAX_RESPAWNS)" >&2
          sleep "$RESPAWN_DELAY"
          start_node "$node"
          continue
        fi
        echo "graph.sh: node $node (pid $pid) died (exit $rc); stopping the graph. Last log lines:" >&2
        tail -n 5 "$LOGS/$node.log" >&2 || true
        status=1; stopping=1; break
      fi
    done
    [ $stopping -eq 0 ] && sleep 0.2
  done
  echo "graph.sh: stopping"
  stop_all
  echo "$status" > "$RUN_DIR/exit_status"
  exit "$status"
}

down() {
  if alive "$PIDS/supervisor.pid"; then
    local sup; sup=$(cat "$PIDS/supervisor.pid")
    kill -s TERM "$sup"
    local waited=0
    while running "$sup" && [ $waited -lt $(( (STOP_GRACE_S * 3 + 10) * 10 )) ]; do sleep 0.1; waited=$((waited + 1)); done
    running "$sup" && die "supervisor $sup did not stop"
  fi
  stop_all  # nodes left by a supervisor that was killed
  echo "graph.sh: stopped ($RUN_DIR)"
}

status() {
  local node any=0
  for node in $ALL_NODES supervisor; do
    if alive "$PIDS/$node.pid"; then echo "$node running (pid $(cat "$PIDS/$node.pid"))"; any=1; fi
  done
  [ $any -eq 1 ] || { echo "no graph running in $RUN_DIR"; return 1; }
}

wait_ready() {
  local waited=0
  while [ ! -f "$RUN_DIR/ready" ]; do
    if [ -f "$RUN_DIR/exit_status" ]; then die "the graph stopped before it was ready (see $LOGS)"; fi
    [ $waited -lt $((TIMEOUT * 10)) ] || die "not ready within ${TIMEOUT}s"
    sleep 0.1; waited=$((waited + 1))
  done
}

case "$cmd" in
  up) up ;;
  down) down ;;
  status) status ;;
  wait-ready) wait_ready ;;
  *) die "unknown command $cmd (up, down, status, wait-ready)" ;;
esac
