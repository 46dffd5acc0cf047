#!/usr/bin/env bash
# Makes (once) the Python environment of the Ray batch runner (tools/ray_batch.py) and
# prints its python.
#
#   target/rayenv with ray 2.60.0 (PyPI `ray`, the core: tasks and clusters).
#
# GARVEY_RAYENV moves it. Exit status: 0 and the interpreter's path on stdout when ready;
# 3 when pip cannot reach the package index (tests/ray_batch.rs then skips LOUDLY);
# anything else is a real failure.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
env_dir="${GARVEY_RAYENV:-$root/target/rayenv}"
py="$env_dir/bin/python"
stamp="$env_dir/.garvey-ray-v1"
pins=(ray==2.60.0)

if [[ -x "$py" && -f "$stamp" ]]; then
  echo "$py"
  exit 0
fi
mkdir -p "$(dirname "$env_dir")"
exec 9>"$env_dir.lock"
flock 9
if [[ -x "$py" && -f "$stamp" ]]; then
  echo "$py"
  exit 0
fi
python3 -m venv "$env_dir" >&2
log="$env_dir/pip.log"
if ! "$py" -m pip install --disable-pip-version-check -q "${pins[@]}" >"$log" 2>&1; then
  if grep -qiE "connection|resolve|network|timed out|No matching distribution" "$log"; then
    echo "pip cannot reach the package index; see $log" >&2
    exit 3
  fi
  cat "$log" >&2
  exit 1
fi
touch "$stamp"
echo "$py"
