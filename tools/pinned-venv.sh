#!/usr/bin/env bash
# Makes (once) a Python virtual environment with pinned packages and prints its python.
# The one body behind tools/ray-env.sh and ros_msgs/tests/python-env.sh.
#
#   pinned-venv.sh ENV_DIR STAMP PIN...
#
# STAMP names the marker file written inside ENV_DIR once every PIN is installed (bump it
# when the pins change). Concurrent callers wait on ENV_DIR.lock. Exit status: 0 and the
# interpreter's path on stdout when ready; 3 when pip cannot reach the package index
# (callers' tests then skip LOUDLY); anything else is a real failure.
set -euo pipefail
env_dir="$1"
stamp="$env_dir/$2"
shift 2
pins=("$@")
py="$env_dir/bin/python"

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
