"""The campaign's output directory: ``campaign.json``, ``runs.jsonl`` (one line per run) and resuming.

A record is appended with one ``os.write`` of the whole line on an ``O_APPEND`` descriptor, then
``fsync``: a kill leaves at most one partial last line, which :func:`open_out` cuts off on resume.
"""
from __future__ import annotations

import json
import os
from pathlib import Path

from fxtsym._io import finite_json, writable_dir, write_json

__all__ = ["RUNS", "CAMPAIGN", "RecordWriter", "read_records", "open_out", "write_campaign_json"]

RUNS = "runs.jsonl"
CAMPAIGN = "campaign.json"


def read_records(path) -> tuple:
    """The complete records of a ``runs.jsonl`` and the byte length they occupy.

    Parameters
    ----------
    path : str or pathlib.Path

    Returns
    -------
    tuple
        ``(records, good_bytes)``: a trailing partial line (no newline, or not JSON) is not counted.
    """
    p = Path(path)
    if not p.exists():
        return [], 0
    data = p.read_bytes()
    recs, good, pos = [], 0, 0
    while pos < len(data):
        nl = data.find(b"\n", pos)
        if nl < 0:
            break  # a line cut by a kill
        line = data[pos:nl]
        try:
            rec = json.loads(line)
        except (json.JSONDecodeError, UnicodeDecodeError):
            if data.find(b"\n", nl + 1) < 0 and not data[nl + 1:].strip():
                break  # the last line is damaged: drop it with the tail
            lineno = data.count(b"\n", 0, pos) + 1
            raise ValueError(f"{p}: line {lineno} is not a JSON record; "
                             "the file was not written by fxtsym campaign") from None
        recs.append(rec)
        pos = good = nl + 1
    return recs, good


class RecordWriter:
    """Appends one record per line to ``runs.jsonl``, atomically per line.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``runs.jsonl``.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)

    def append(self, record: dict, sync: bool = True) -> None:
        """Write ``record`` as one strict-JSON line (one ``write``: a kill never leaves half a line but the last).

        Parameters
        ----------
        record : dict
        sync : bool
            Also flush it to disk (:meth:`sync`); a campaign syncs once per task (an ``fsync`` costs
            milliseconds, as much as a short run; a killed process loses no written line without it, only a
            crash of the machine does).
        """
        line = (json.dumps(finite_json(record), allow_nan=False, default=str) + "\n").encode()
        n = os.write(self.fd, line)
        if n != len(line):  # a short write (disk full): make the line unmistakably partial
            raise OSError(f"{self.path}: short write ({n} of {len(line)} bytes)")
        if sync:
            self.sync()

    def sync(self) -> None:
        """Flush the lines written so far to disk (``fsync``)."""
        if self.fd >= 0:
            os.fsync(self.fd)

    def close(self) -> None:
        """Flush and close the file."""
        if self.fd >= 0:
            self.sync()
            os.close(self.fd)
            self.fd = -1


def open_out(out, spec_hash: str, name: str, resume: bool) -> tuple:
    """Check ``out`` for the campaign and return the records already finished there.

    Parameters
    ----------
    out : str or pathlib.Path
        The output directory.
    spec_hash : str
        :attr:`CampaignSpec.hash` of this campaign.
    name : str
        The campaign's name (for messages).
    resume : bool
        ``--resume``: continue the records of the same spec.

    Returns
    -------
    tuple
        ``(directory, records)``.

    Raises
    ------
    ValueError
        If ``out`` holds another campaign's results (a different hash, or records without a
        ``campaign.json``), or this campaign's records without ``resume``; nothing is touched.
    """
    d = writable_dir(out, "--out")
    runs, meta = d / RUNS, d / CAMPAIGN
    old = None
    if meta.exists():
        try:
            old = json.loads(meta.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            raise ValueError(f"--out {d}: {meta} is not valid JSON; choose another --out") from None
    recs, good = read_records(runs)
    if old is None:
        if runs.exists() and runs.stat().st_size:
            raise ValueError(f"--out {d} holds {runs} without a {CAMPAIGN}: results of something else; "
                             "choose another --out (nothing was changed)")
        return d, []
    if old.get("hash") != spec_hash:
        raise ValueError(f"--out {d} holds the results of another campaign ({old.get('name')!r}, spec hash "
                         f"{str(old.get('hash'))[:12]}, this spec {spec_hash[:12]}); choose another --out "
                         "(nothing was changed)")
    if recs and not resume:
        raise ValueError(f"--out {d} already holds {len(recs)} records of campaign {name!r}; pass --resume to "
                         "continue it, or choose another --out (nothing was changed)")
    if runs.exists() and runs.stat().st_size > good:
        os.truncate(runs, good)  # the line a kill cut: its run is done again
    return d, recs


def write_campaign_json(d, spec, counts: dict, extra: dict | None = None) -> Path:
    """Write ``campaign.json``: the spec, its hash, the fxtsym version and the counts.

    Parameters
    ----------
    d : pathlib.Path
        Output directory.
    spec : CampaignSpec
    counts : dict
        Runs in total / done / by status.
    extra : dict, optional
        More fields (backend, workers, ...).

    Returns
    -------
    pathlib.Path
    """
    from fxtsym import __version__

    data = {"name": spec.name, "hash": spec.hash, "fxtsym": __version__, "source": spec.source,
            "spec": spec.raw, "axes": [a.path for a in spec.axes],
            "grid_axes": [a.path for a in spec.grid_axes], "draws": [x.path for x in spec.draws],
            "controllers": list(spec.controllers), "counts": counts, **(extra or {})}
    return write_json(Path(d) / CAMPAIGN, data)
