#!/usr/bin/env bash
# Makes (once) the Python environment of the Ray batch runner (tools/ray_batch.py) and
# prints its python.
#
#   target/rayenv with ray 2.60.0 (PyPI `ray`, the core: tasks and clusters).
#
# GARVEY_RAYENV moves it. Exit status: 0 and the interpreter's path on stdout when ready;
# 3 when pip cannot reach the package index (tests/ray_batch.rs then skips LOUDLY);
# anything else is a real failure (tools/pinned-venv.sh).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
exec bash "$root/tools/pinned-venv.sh" "${GARVEY_RAYENV:-$root/target/rayenv}" .garvey-ray-v1 \
  ray==2.60.0
