"""Atomic file output: a reader never sees a half-written file, an interrupted run leaves none."""
from __future__ import annotations

import json
import math
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

__all__ = ["atomic_path", "write_text", "write_json", "finite_json", "writable_dir"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_path(path, suffix: str | None = None):
    """A temporary path beside ``path`` that replaces ``path`` when the block succeeds.

    Parameters
    ----------
    path : str or pathlib.Path
        The final file.
    suffix : str, optional
        Suffix of the temporary file (default: that of ``path``, so that writers that dispatch
        on the extension, e.g. ``savefig``, keep working).

    Yields
    ------
    pathlib.Path
        Write here; on an exception the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix if suffix is None else suffix,
                               dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp's 0600 would hide reports from the user's group
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically.

    Parameters
    ----------
    path : str or pathlib.Path
    text : str

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def finite_json(x):
    """``x`` with every non-finite float replaced by ``None`` (JSON has no NaN or Infinity).

    Parameters
    ----------
    x : object
        Nested dicts, lists, tuples, numbers, NumPy scalars and arrays.

    Returns
    -------
    object
        The same structure, JSON-serialisable without ``allow_nan``.
    """
    import numpy as np

    if isinstance(x, dict):
        return {str(k): finite_json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [finite_json(v) for v in x]
    if isinstance(x, np.ndarray):
        return finite_json(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def write_json(path, data) -> Path:
    """Write ``data`` as strict JSON (non-finite numbers as ``null``) to ``path`` atomically.

    Parameters
    ----------
    path : str or pathlib.Path
    data : object
        See :func:`finite_json`; other objects are written with ``str``.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return write_text(path, json.dumps(finite_json(data), indent=2, default=str, allow_nan=False) + "\n")


def writable_dir(path, option: str = "--out") -> Path:
    """``path`` as a directory that exists and is writable, checked before any long work.

    Parameters
    ----------
    path : str or pathlib.Path
    option : str
        The command-line option or setting that named it (for the message).

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        Naming ``option`` if ``path`` is a file, cannot be created or is not writable.
    """
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{option} {out} exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{option} {out} cannot be created: {exc.strerror}") from None
    if not os.access(out, os.W_OK):
        raise ValueError(f"{option} {out} is not writable")
    return out
