#!/usr/bin/env bash
# Builds LOWEST_VENV (build/lowest-venv): blockbridge with every runtime
# requirement (with EXTRAS) at the lower bound pyproject.toml states and the test
# tools at their pins, so `make test-lowest` shows whether the ranges are honest.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
extras=${EXTRAS:?EXTRAS: the extras to install, comma-separated}
venv=${LOWEST_VENV:-build/lowest-venv}
rm -rf "$venv"
"${PYTHON:-python3}" -m venv "$venv"
vpy="$venv/bin/python"
pins() { "$vpy" "$here/pins.py" "$@"; }
"$vpy" -m pip install -q $(pins group installer)
mapfile -t lowest < <(pins lowest "$extras")
echo "installing the lower bounds: ${lowest[*]}"
"$vpy" -m pip install -q $(pins group test) "${lowest[@]}"
# The package builds in pip's isolated environment, from the pinned build tools, in a
# build folder of its own (make install's may be in use).
echo "installing blockbridge (pip) ..."
"$vpy" -m pip install -q --no-deps -C build-dir="$venv-build" .
"$vpy" -m pip check
