#!/usr/bin/env bash
# Makes (once) the Python environment of garvey's interop tests and prints its python.
#
#   target/pyenv with cyclonedds 11.0.1 (ships the Cyclone DDS C library),
#   mcap 1.6.0, mcap-ros2-support 0.6.0 and rosbags 0.11.9 (an independent bag reader).
#
# GARVEY_PYENV moves it. Exit status: 0 and the interpreter's path on stdout when ready;
# 3 when pip cannot reach the package index (the tests then skip LOUDLY); anything else
# is a real failure (tools/pinned-venv.sh).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
exec bash "$root/tools/pinned-venv.sh" "${GARVEY_PYENV:-$root/target/pyenv}" .garvey-interop-v2 \
  cyclonedds==11.0.1 mcap==1.6.0 mcap-ros2-support==0.6.0 rosbags==0.11.9
