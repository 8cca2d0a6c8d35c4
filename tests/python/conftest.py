"""Shared fixtures for the Python tests."""

from __future__ import annotations

import importlib.util
import os
import shutil
import signal
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]

# A non-interactive shell starts background jobs with SIGINT ignored, and the
# ignore is inherited through exec. The Ctrl-C tests (real signals, in this
# process and in the programs it starts) need what a user at a terminal has:
# Python's KeyboardInterrupt handler here, the default action in children.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def cartpole_sim() -> Path:
    """The cartpole_sim executable: $BB_CARTPOLE_SIM, else the one on PATH."""
    explicit = os.environ.get("BB_CARTPOLE_SIM")
    found = explicit or shutil.which("cartpole_sim")
    if not found or not Path(found).exists():
        pytest.fail("cartpole_sim not found: set BB_CARTPOLE_SIM or install the package (make install)")
    return Path(found)


def load_example(name: str) -> ModuleType:
    """Imports examples/<name>.py as a module."""
    path = ROOT / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"examples_{name}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def interrupt_once_running(argv: list[str], started: Path) -> tuple[int, str, str]:
    """Starts `argv`, sends SIGINT once `started` exists (the run has begun, e.g. its CSV is
    open) and 0.2 s more have passed (into a step's wait); (exit code, stdout, stderr)."""
    import subprocess
    import time

    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not started.exists():
            assert proc.poll() is None and time.monotonic() < deadline, "the run never got going"
            time.sleep(0.01)
        time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)  # far short of the waits these runs are made of
    finally:
        proc.kill()
    return proc.returncode, out, err
