#!/usr/bin/env bash
# Start the whole stretch_pref graph and supervise it (Ctrl-C stops it). Same options as
# `graph.sh up`: [--domain N] [--run-dir DIR] [--respawn "a b"] [-p node.param:=value] ...
exec "$(dirname "${BASH_SOURCE[0]}")/graph.sh" up "$@"
