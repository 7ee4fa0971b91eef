"""Byte-deterministic, atomic artifact files.

Every stage writes through these helpers so that

* a file appears under its final name only once it is complete (written to a
  temporary file in the same folder, flushed, then renamed), and an earlier
  version stays intact if writing fails;
* the same content always gives the same bytes: JSON with sorted keys and no
  floats that depend on formatting state, ``.npz`` archives with fixed zip
  timestamps and a stable member order.
"""

from __future__ import annotations

import contextlib
import glob
import hashlib
import io
import json
import os
import tempfile
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from otmorph.errors import InputFileError

# Zip's earliest representable date, used for every member so archives do not
# depend on the clock.
_FIXED_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def _read_umask() -> int:
    """The process's umask (reading it means setting it; it is set straight back)."""
    current = os.umask(0)
    os.umask(current)
    return current


# Read once at import, while no other thread of ours writes files: reading it sets it
# to 0 for an instant.
_UMASK = _read_umask()


@contextlib.contextmanager
def atomic_path(path: str | Path, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    Parameters
    ----------
    path : str or Path
        Final destination. Its parent folder is created if missing.
    suffix : str, optional
        Suffix of the temporary file (some writers choose the format by it);
        defaults to the suffix of ``path``.

    Notes
    -----
    On an exception the temporary file is removed and ``path`` is untouched;
    temporary files of ``path`` left by a killed writer are removed first.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # A writer killed with SIGKILL leaves its temporary file behind; the next write of the
    # same artifact (one job per output under Snakemake) removes it.
    for stale in path.parent.glob(f".{glob.escape(path.name)}.*"):
        stale.unlink(missing_ok=True)
    handle, temporary = tempfile.mkstemp(
        prefix=f".{path.name}.",
        suffix=suffix if suffix is not None else path.suffix,
        dir=path.parent,
    )
    os.close(handle)
    temporary_path = Path(temporary)
    try:
        yield temporary_path
        with open(temporary_path, "rb+") as stream:
            os.fsync(stream.fileno())
        # mkstemp creates the file readable by its owner only; give it the permissions
        # an ordinary write would (0666 less the umask), so others can open the results.
        os.chmod(temporary_path, 0o666 & ~_UMASK)
        os.replace(temporary_path, path)
    except BaseException:
        temporary_path.unlink(missing_ok=True)
        raise


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as temporary:
        temporary.write_bytes(data)


def json_bytes(document: Any) -> bytes:
    """Serialise ``document`` as canonical JSON (sorted keys, 2-space indent, final newline).

    NaN and infinities are refused: they are not JSON and would hide trouble.
    """
    text = json.dumps(_plain(document), sort_keys=True, indent=2, allow_nan=False)
    return (text + "\n").encode("utf-8")


def write_json(path: str | Path, document: Any) -> None:
    """Write ``document`` as canonical JSON to ``path`` atomically."""
    write_bytes(path, json_bytes(document))


def read_json(path: str | Path) -> Any:
    """Read a JSON artifact; a missing or malformed file names the path."""
    path = Path(path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputFileError(path, "file does not exist") from None
    except json.JSONDecodeError as error:
        raise InputFileError(path, f"not valid JSON ({error})") from None


def npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """Serialise named arrays as a deterministic, uncompressed ``.npz`` archive.

    Members are written in sorted name order with fixed timestamps; the result
    loads with :func:`numpy.load`.
    """
    buffer = io.BytesIO()
    _write_npz_stream(buffer, arrays)
    return buffer.getvalue()


def write_npz(path: str | Path, arrays: Mapping[str, np.ndarray]) -> None:
    """Write named arrays to ``path`` as a deterministic ``.npz``, atomically.

    The archive streams to disk, so memory stays at the arrays' own size.
    """
    with atomic_path(path) as temporary, open(temporary, "wb") as stream:
        _write_npz_stream(stream, arrays)


def _write_npz_stream(stream, arrays: Mapping[str, np.ndarray]) -> None:
    with zipfile.ZipFile(stream, "w", compression=zipfile.ZIP_STORED) as archive:
        for name in sorted(arrays):
            array = np.asarray(arrays[name])
            if array.dtype == object:
                raise ValueError(f"array '{name}' has dtype object; artifacts hold plain arrays")
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_FIXED_ZIP_TIME)
            info.external_attr = 0o644 << 16
            with archive.open(info, "w", force_zip64=True) as member:
                # np.ascontiguousarray would turn 0-d arrays into 1-d ones
                contiguous = np.require(array, requirements="C")
                np.lib.format.write_array(member, contiguous, allow_pickle=False)


def read_npz(path: str | Path, names: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """Read the arrays ``names`` (default: all) of an ``.npz`` artifact into memory."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as archive:
            missing = [name for name in names or () if name not in archive.files]
            if missing:
                raise InputFileError(
                    path, f"expected arrays {list(names)}, found {archive.files}; missing {missing}"
                )
            return {name: archive[name] for name in (archive.files if names is None else names)}
    except FileNotFoundError:
        raise InputFileError(path, "file does not exist") from None
    except (zipfile.BadZipFile, ValueError, OSError) as error:
        raise InputFileError(path, f"not a readable .npz archive ({error})") from None


def sha256_file(path: str | Path) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _plain(value: Any) -> Any:
    """Convert numpy scalars/arrays and paths inside ``value`` to JSON types."""
    if isinstance(value, Mapping):
        return {str(key): _plain(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(item) for item in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, Path):
        return value.as_posix()
    return value
