#!/usr/bin/env bash
# Regenerates LOCK (tools/requirements.lock) from pyproject.toml's ranges: a fresh
# virtual environment gets the pinned tools and the newest release of every
# requirement (with EXTRAS) that the ranges allow, and its `pip freeze` is the lock.
# `make lock` then runs every test on it; commit the lock only if they pass.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
lock=${LOCK:-$here/requirements.lock}
extras=${EXTRAS:?EXTRAS: the extras make test installs, comma-separated}
venv=${LOCK_VENV:-build/lock-venv}
rm -rf "$venv"
"${PYTHON:-python3}" -m venv "$venv"
vpy="$venv/bin/python"
pins() { "$vpy" "$here/pins.py" "$@"; }
"$vpy" -m pip install -q $(pins group installer)
mapfile -t tools < <(pins tools)
mapfile -t ranges < <(pins ranges "$extras")
echo "resolving the newest releases within pyproject.toml's ranges ..."
"$vpy" -m pip install -q "${tools[@]}" "${ranges[@]}"
"$vpy" -m pip check
{
  echo "# The exact versions make test installs: \`pip freeze\` of an environment with the"
  echo "# pinned tools and pyproject.toml's requirements (extras: $extras) at the newest"
  echo "# releases their ranges allowed. Regenerate with \`make lock\`, never by hand."
  echo "# $("$vpy" -c 'import platform, sys; print(f"CPython {sys.version.split()[0]}, {platform.system()} {platform.machine()}")')"
  "$vpy" -m pip freeze --all | LC_ALL=C sort -f
} > "$lock.new"
mv "$lock.new" "$lock"
pins check-lock "$lock" "$extras"
echo "wrote $lock ($(grep -vc '^#' "$lock") packages)"
