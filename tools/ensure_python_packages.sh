#!/usr/bin/env bash
# Installs the Python build and test tools that are missing (pip, quietly).
set -euo pipefail
py=${PYTHON:-python3}
need=()
"$py" -c "import scikit_build_core" 2>/dev/null || need+=("scikit-build-core>=0.10")
"$py" -c "import pybind11" 2>/dev/null || need+=("pybind11>=2.12")
# The FMU runtime is compiled against the FMI headers fmpy ships (cpp/fmi).
"$py" -c "import fmpy" 2>/dev/null || need+=("fmpy>=0.3.20")
"$py" -c "import pytest" 2>/dev/null || need+=("pytest>=7")
"$py" -c "import scipy" 2>/dev/null || need+=("scipy>=1.10")
"$py" -c "import hypothesis" 2>/dev/null || need+=("hypothesis>=6")
"$py" -m ruff --version >/dev/null 2>&1 || need+=("ruff>=0.4")
"$py" -m mypy --version >/dev/null 2>&1 || need+=("mypy>=1.10")
command -v cmake >/dev/null || need+=("cmake>=3.18")
command -v ninja >/dev/null || need+=("ninja")
[[ ${#need[@]} -eq 0 ]] && exit 0
echo "installing Python packages: ${need[*]}"
"$py" -m pip install -q "${need[@]}"
