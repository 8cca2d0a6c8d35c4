"""Where an unpacked FMU's shared library is, and loading it without moving the process.

fmpy changes the working directory into the library's folder to load it (some Windows
DLLs find their dependencies there) and changes back only when the load succeeds: a
garbage or wrong-architecture binary would leave the whole process standing in the
unpacked FMU, which the block later deletes. So the library is first opened here by
its absolute path, with no change of directory (a bad binary fails right there, with
the loader's reason), and fmpy's own load, which then finds it already mapped, runs
with the working directory put back on every path out.
"""

from __future__ import annotations

import ctypes
import os
from pathlib import Path
from typing import Any

from .fmu_interface import FmuInterface


def library_path(interface: FmuInterface, unzip_dir: Path) -> Path:
    """binaries/<platform>/<modelIdentifier>.<ext> of the FMU unpacked in `unzip_dir` (FMI 2.0's
    platform names, or 3.0's platform tuples)."""
    import fmpy

    platform = fmpy.platform if interface.fmi_major == 2 else fmpy.platform_tuple
    return unzip_dir / "binaries" / platform / (interface.model_identifier + fmpy.sharedLibraryExtension)


def load_slave(slave_class: Any, interface: FmuInterface, unzip_dir: Path, **kwargs: Any) -> Any:
    """fmpy's `slave_class` (FMU2Slave, FMU3Slave) on the FMU unpacked in `unzip_dir`; the
    process's working directory is the same after, whether the load succeeds or fails.

    Raises:
        OSError: the library cannot be loaded (not a shared library, another architecture,
            a missing dependency), with the loader's message and the library's path.
    """
    library = library_path(interface, unzip_dir).resolve()
    try:
        # Held until fmpy has its own handle, so the library is mapped once, not twice.
        probe = ctypes.CDLL(str(library))
    except OSError as e:
        # The loader says "no such file" also for a file of another architecture.
        why = " (the file is there: it is for another architecture, or a library it needs is missing)"
        raise OSError(
            f"cannot load the FMU's shared library {library}: {e}{why if 'No such file' in str(e) else ''}"
        ) from None
    import fmpy

    work_dir = os.getcwd()
    try:
        return slave_class(
            guid=interface.instantiation_token,
            unzipDirectory=str(unzip_dir),
            modelIdentifier=interface.model_identifier,
            **kwargs,
        )
    finally:
        os.chdir(work_dir)
        fmpy.freeLibrary(probe._handle)
