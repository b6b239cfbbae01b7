#!/usr/bin/env bash
# Regenerate the committed sample bag bags/samples/meal_P01 and the pictures made from it.
#
#   scripts/make_sample_bag.sh [OUT_DIR]
#
# A real recorder process (zstd chunks, to keep the fixture small) records a real rclpy
# process (tests/bags/scenario.py) that personalizes example participant P01 with the real
# pipeline on the offline backend (N=3), publishes what the graph publishes, then runs the
# seven-phase meal task under the deployed policy at 10 Hz. Both run on their own
# ROS_DOMAIN_ID on loopback and are stopped by pid. Then: bag info, the timeline plot and
# the rendered trees, which bags/README.md shows.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/.." && pwd)
PY=${PYTHON:-$REPO/.venv/bin/python}
OUT=${1:-$REPO/bags/samples/meal_P01}
SAMPLES=$(dirname "$OUT")
NAME=$(basename "$OUT")
CONTEXT=$REPO/examples/participants/P01_als_slow_near.yaml
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-78}
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST PYTHONUNBUFFERED=1
export LITELLM_LOCAL_MODEL_COST_MAP=True LITELLM_OFFLINE_MODE=true

WORK=$(mktemp -d)
REC_PID=""
cleanup() {
  if [ -n "$REC_PID" ] && kill -0 "$REC_PID" 2>/dev/null; then kill -INT "$REC_PID"; wait "$REC_PID" || true; fi
  rm -rf "$WORK"
}
trap cleanup EXIT

rm -rf "$OUT"
mkdir -p "$SAMPLES"
"$PY" -m stretch_pref.nodes.recorder --ros-args -r __node:=recorder \
  -p output:="$OUT" -p compression:=zstd -p flush_interval_s:=1.0 > "$WORK/recorder.log" 2>&1 &
REC_PID=$!
for _ in $(seq 100); do grep -q "recording " "$WORK/recorder.log" && break; sleep 0.1; done
grep -q "recording " "$WORK/recorder.log" || { cat "$WORK/recorder.log" >&2; exit 1; }

"$PY" "$REPO/tests/bags/scenario.py" --context "$CONTEXT" -n 3 --rate-hz 10 --phase-s 1.5 \
  --result-out "$WORK/result.json"
kill -INT "$REC_PID"; wait "$REC_PID"; REC_PID=""

"$PY" -m stretch_pref.cli.main bag info "$OUT"
"$PY" -m stretch_pref.cli.main plot "$OUT" --out "$SAMPLES/${NAME}_timeline.png"
"$PY" -m stretch_pref.cli.main render "$WORK/result.json" --out "$SAMPLES/${NAME}_trees.svg"
du -sh "$OUT" "$SAMPLES"/"${NAME}"_*
