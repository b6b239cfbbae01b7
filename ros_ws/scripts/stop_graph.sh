#!/usr/bin/env bash
# Stop a running stretch_pref graph: `graph.sh down` [--run-dir DIR].
exec "$(dirname "${BASH_SOURCE[0]}")/graph.sh" down "$@"
