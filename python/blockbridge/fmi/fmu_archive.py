"""An FMU's ZIP archive, checked before anything is read from it, and unpacked within bounds.

A small archive can hold far more once unpacked: a 2 MB FMU of zeros unpacks to a
gigabyte. Its central directory says how many entries it holds and the unpacked size of
each, so the archive is refused, before fmpy reads its modelDescription.xml, when it
holds more than MAX_FILES entries, claims more than MAX_UNPACKED_BYTES in all, or names
a path that would land outside the folder it is unpacked in. Raise the limits (module
attributes) for an FMU that legitimately needs more."""

from __future__ import annotations

import zipfile
from pathlib import Path, PurePosixPath

from .._core import ParameterError

#: The most bytes an FMU unpacks to, all files together.
MAX_UNPACKED_BYTES = 256 * 2**20
#: The most entries (files and folders) an FMU's archive may hold.
MAX_FILES = 10_000


def _members(fmu: Path, archive: zipfile.ZipFile) -> list[zipfile.ZipInfo]:
    """The archive's entries, once each is known to stay inside the folder and within the limits."""
    where = f"FMU {str(fmu)!r}"
    members = archive.infolist()
    if len(members) > MAX_FILES:
        raise ParameterError(
            f"{where} holds {len(members)} files; at most {MAX_FILES} are unpacked "
            "(blockbridge.fmi.fmu_archive.MAX_FILES)"
        )
    total = 0
    for info in members:
        name = info.filename
        parts = PurePosixPath(name).parts
        if "\\" in name or ":" in name or name.startswith("/") or ".." in parts:
            raise ParameterError(
                f"{where} holds the path {name!r}: an FMU's paths are relative, with '/' and without "
                "'..', a drive or a leading '/'"
            )
        total += info.file_size
    if total > MAX_UNPACKED_BYTES:
        largest = max(members, key=lambda i: i.file_size)
        raise ParameterError(
            f"{where} unpacks to {total} bytes ({largest.filename!r} alone {largest.file_size}); at most "
            f"{MAX_UNPACKED_BYTES} are unpacked (blockbridge.fmi.fmu_archive.MAX_UNPACKED_BYTES)"
        )
    return members


def check_archive(fmu: Path) -> None:
    """A ParameterError when `fmu` is not a ZIP archive or breaks the limits (nothing is unpacked)."""
    try:
        with zipfile.ZipFile(fmu) as archive:
            _members(fmu, archive)
    except zipfile.BadZipFile as e:
        raise ParameterError(f"FMU {str(fmu)!r} cannot be read: {e}") from None


def unpack(fmu: Path, folder: Path) -> None:
    """Unpack `fmu` into the existing `folder`, at most MAX_UNPACKED_BYTES and MAX_FILES.

    zipfile writes no more of an entry than its declared size (it stops there and checks
    the CRC), so the directory's sizes, checked first, bound what is written.

    Raises:
        ParameterError: the archive breaks a limit or is damaged (a bad CRC, a truncated entry).
    """
    try:
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(folder, members=_members(fmu, archive))
    except ParameterError:
        raise
    except Exception as e:  # BadZipFile, zlib.error, OSError, NotImplementedError (an unknown compression)
        raise ParameterError(f"FMU {str(fmu)!r} cannot be unpacked: {e}") from None
