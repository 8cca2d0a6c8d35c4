#!/usr/bin/env bash
# Builds LOWEST_VENV (build/lowest-venv): blockbridge with its runtime requirements (with
# EXTRAS) at the lowest versions pyproject.toml's ranges allow together (uv's lowest-direct
# resolution: a lower bound that another requirement's own floor lifts is taken there), the
# test tools at their pins, so `make test-lowest` shows whether the ranges are honest.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
extras=${EXTRAS:?EXTRAS: the extras to install, comma-separated}
venv=${LOWEST_VENV:-build/lowest-venv}
rm -rf "$venv"
"${PYTHON:-python3}" -m venv "$venv"
vpy="$venv/bin/python"
pins() { "$vpy" "$here/pins.py" "$@"; }
"$vpy" -m pip install -q $(pins group installer) $(pins group lowest)
mapfile -t ranges < <(pins ranges "$extras")
echo "resolving the lowest versions of: ${ranges[*]}"
# uv resolves; pip installs, as make install does (uv's installs keep the cache's file times,
# and viser then takes its client build for stale and tries to rebuild it with Node.js).
printf '%s\n' $(pins group test) "${ranges[@]}" > "$venv-requirements.in"
"$venv/bin/uv" pip compile -q --python "$vpy" --resolution lowest-direct \
  -o "$venv-requirements.txt" "$venv-requirements.in"
"$vpy" -m pip install -q -r "$venv-requirements.txt"
# The package builds in pip's isolated environment, from the pinned build tools, in a
# build folder of its own (make install's may be in use).
echo "installing blockbridge (pip) ..."
"$vpy" -m pip install -q --no-deps -C build-dir="$venv-build" .
"$vpy" -m pip check
echo "tested at: $("$vpy" -m pip freeze | grep -iE "^($(pins ranges "$extras" | sed -E 's/[][<>=;].*//' | paste -sd'|'))==" | paste -sd' ')"
