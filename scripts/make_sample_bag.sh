#!/usr/bin/env bash
# Regenerate the committed sample bag bags/samples/meal_P01 and the pictures made from it.
#
#   scripts/make_sample_bag.sh [OUT_DIR]
#
# It is a real `make demo` run, kept small: the whole node graph on the simulated Stretch 3,
# example participant P01 personalized by the offline backend with N=1, the meal task at
# 5 task states per simulated second, recorded by the real recorder (zstd). Then the
# timeline plot and the rendered trees, which bags/README.md and the README show.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/.." && pwd)
PY=${PYTHON:-$REPO/.venv/bin/python}
OUT=${1:-$REPO/bags/samples/meal_P01}
SAMPLES=$(dirname "$OUT")
NAME=$(basename "$OUT")
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT

rm -rf "$OUT"
mkdir -p "$SAMPLES"
BAG="$WORK/$NAME" N_CANDIDATES=1 STATE_RATE=5.0 "$REPO/scripts/demo.sh" \
  "$REPO/examples/participants/P01_als_slow_near.yaml"
mv "$WORK/$NAME" "$OUT"  # the .mcap inside is named after the directory
"$PY" -m stretch_pref.cli.main bag info "$OUT"
"$PY" -m stretch_pref.cli.main plot "$OUT" --out "$SAMPLES/${NAME}_timeline.png"
"$PY" -m stretch_pref.cli.main bag summary "$OUT" --json > "$WORK/summary.json"
"$PY" - "$WORK/summary.json" "$WORK/policy.json" <<'PY'
import json, sys
summary = json.load(open(sys.argv[1]))
json.dump({"trees": summary["deployment"]["policy"]["trees"]}, open(sys.argv[2], "w"))
PY
"$PY" -m stretch_pref.cli.main render "$WORK/policy.json" --out "$SAMPLES/${NAME}_trees.svg"
du -sh "$OUT" "$SAMPLES"/"${NAME}"_*
