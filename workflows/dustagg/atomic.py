"""Atomic file writes: the one implementation the whole package uses (aggregates, analysis,
campaign).

A file written with these helpers is either absent, the old version, or the complete new
version -- never half written -- even if the process is killed mid-write: the content goes to
a temporary file in the same folder, is flushed and ``fsync``-ed, then renamed over the target
with :func:`os.replace` (atomic on POSIX file systems). The folder is ``fsync``-ed afterwards
so the rename itself survives a crash of the machine. ``durable=False`` skips the two fsyncs
(the write is still atomic against a killed process, not against a crash of the machine):
for files rewritten every few seconds whose loss in a machine crash costs only a recomputation,
such as a run's per-chunk checkpoint, where the fsyncs cost more than the rest of the write.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_write_json", "canonical_json",
           "json_safe"]


def atomic_write_bytes(path: str | os.PathLike, data: bytes, durable: bool = True) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file + ``os.replace``).

    Parameters
    ----------
    path : path-like
        Target file; its folder must exist.
    data : bytes
        Complete new content.
    durable : bool
        ``fsync`` the file and its folder (default), so the new version survives a crash of
        the machine; ``False``: atomic against a killed process only (see the module notes).

    Returns
    -------
    pathlib.Path
        The target path.
    """
    path = Path(path)
    folder = path.parent
    if not folder.is_dir():
        raise FileNotFoundError(
            f"atomic_write_bytes: folder {folder} of target {path.name!r} does not exist; "
            "create it first"
        )
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            if durable:
                os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual mode of a new file
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    if not durable:
        return path
    try:
        dfd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return path
    try:
        os.fsync(dfd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(dfd)
    return path


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8",
                      durable: bool = True) -> Path:
    """Write ``text`` to ``path`` atomically; see :func:`atomic_write_bytes`."""
    return atomic_write_bytes(path, text.encode(encoding), durable=durable)


def atomic_write_json(path: str | os.PathLike, obj: Any, indent: int | None = 2,
                      durable: bool = True) -> Path:
    """Write ``obj`` as JSON (sorted keys, NaN/inf refused) to ``path`` atomically.

    Raises
    ------
    ValueError
        If ``obj`` holds NaN or infinity (not valid JSON); encode them as ``null`` first.
    """
    try:
        text = json.dumps(obj, indent=indent, sort_keys=True, allow_nan=False)
    except ValueError as exc:
        raise ValueError(
            f"atomic_write_json({str(path)!r}): {exc}; JSON has no NaN/Infinity -- store null "
            "instead"
        ) from None
    return atomic_write_text(path, text + "\n", durable=durable)


def json_safe(obj: Any) -> Any:
    """``obj`` with every non-finite float (NaN, inf) replaced by None, through dicts, lists
    and tuples: what strict JSON (``allow_nan=False``) can hold, e.g. statistics of empty sets."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def canonical_json(obj: Any) -> str:
    """Canonical JSON text of ``obj``: sorted keys, no whitespace, ASCII, no NaN.

    Two objects that are equal as JSON values give the same string, so the string can be
    hashed into an identifier (as signac does for state points).
    """
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=False)
