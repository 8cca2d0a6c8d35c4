#!/usr/bin/env bash
# Installs the pinned build, lint and test tools (pyproject.toml's [build-system]
# and [dependency-groups], read by tools/pins.py) that are missing or at another
# version. Quiet and fast when every pin is in place.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
py=${PYTHON:-python3}
mapfile -t need < <("$py" "$here/pins.py" missing)
[[ ${#need[@]} -eq 0 ]] && exit 0
echo "installing the pinned tools: ${need[*]}"
"$py" -m pip install -q "${need[@]}"
