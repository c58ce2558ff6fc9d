"""What a closed-loop run returns: :class:`SimResult` (arrays on the samples, summary, NPZ/CSV) and
:class:`SimulationError` (a run that produced NaN/inf or a solver failure, with the partial trajectory)."""
from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from fxtsym._io import atomic_path
from fxtsym.laws.registry import specs

__all__ = ["SimResult", "SimulationError", "RMSE_ERROR"]

#: what the RMSE of :meth:`SimResult.summary` measures
RMSE_ERROR = "task-space tracking error x - x_r per axis [m], over the samples t_k"


def _paper_rmse(name: str, m: int):
    spec = specs().get(name)
    return list(spec.paper_rmse) if spec is not None and spec.paper_rmse is not None and len(spec.paper_rmse) == m \
        else None


class SimulationError(RuntimeError):
    """A run produced NaN/inf (or a solver failure).

    Parameters
    ----------
    message : str
        What happened, when and where.
    t, state, partial, left_at
        See Attributes.

    Attributes
    ----------
    t : float
        Sample time at which the first non-finite value appeared (or the solver failed).
    state : numpy.ndarray
        Closed-loop state ``X`` at ``t``.
    partial : SimResult or None
        The trajectory up to (excluding) ``t``.
    left_at : float or None
        First sample time with ``|x_i| >= k_c_i`` (the usual cause: the BLF's logarithms), if any.
    """

    def __init__(self, message, t, state, partial=None, left_at=None):
        super().__init__(message)
        self.t = float(t)
        self.state = np.asarray(state, dtype=float)
        self.partial = partial
        self.left_at = left_at


@dataclass
class SimResult:
    """A closed-loop trajectory on the samples ``t_k`` (arrays of shape ``(N+1, dim)``).

    ``lower``, ``upper`` are the safety set ``lower_i < x_i < upper_i`` of the scenario; ``k_c`` its
    half-width, i.e. the bound ``|k_c(t)|`` of (kc) (reading ``kc_sign``; signed for ``"literal"``);
    ``k_c_design`` is the (half-width of the) bound the controller uses (constant for IBLF).
    ``f_e`` is the human force (fe); ``u`` the Cartesian control force, ``tau = J^T u``.
    ``V1, V2, V3`` are (s3_2), (s3_12), (s3_23) (the latter with ideal weights 0).
    """

    controller: str
    """Registry name of the controller."""
    t: np.ndarray
    """Sample times ``t_k`` [s], shape ``(N+1,)``."""
    q: np.ndarray
    """Joint angles [rad], ``(N+1, n)``."""
    dq: np.ndarray
    """Joint rates [rad/s], ``(N+1, n)``."""
    x: np.ndarray
    """Task position ``eta1`` (m axes; pose tasks: x, y [m], phi [rad])."""
    dx: np.ndarray
    """Task velocity ``eta2 = J dq``."""
    x_r: np.ndarray
    """Admittance reference (eq10)."""
    dx_r: np.ndarray
    """Its rate."""
    x_d: np.ndarray
    """Desired trajectory (xd)."""
    k_c: np.ndarray
    """Half-width of the safety set (the bound of (kc))."""
    k_c_design: np.ndarray
    """Half-width of the bound the law uses (constant for IBLF)."""
    lower: np.ndarray
    """Lower bound of the safety set per axis."""
    upper: np.ndarray
    """Upper bound of the safety set per axis."""
    f_e: np.ndarray
    """Human force (fe) [N]."""
    u: np.ndarray
    """Task-space control force (s3_14)/(s3_32)."""
    tau: np.ndarray
    """Joint torque ``tau_c`` [N m]."""
    W: np.ndarray
    """NN weights ``W_hat``, ``(N+1, m l)`` (``(N+1, 0)`` for model-based laws)."""
    V1: np.ndarray
    """TVIBLF (s3_2) summed over the axes."""
    V2: np.ndarray
    """``1/2 z2^T M_x z2`` (s3_12)."""
    V3: np.ndarray
    """``1/2 |W_hat|^2`` (s3_23, ideal weights 0)."""
    alpha: np.ndarray
    """Stabilising function (s3_9)."""
    dalpha: np.ndarray
    """Its total time derivative."""
    z1: np.ndarray
    """``eta1 - x_r`` (s3_1)."""
    z2: np.ndarray
    """``eta2 - alpha`` (s3_1)."""
    meta: dict = field(default_factory=dict)
    """Run information: integrator, control mode, wall time, readings, flags."""

    ARRAYS = ("t", "q", "dq", "x", "dx", "x_r", "dx_r", "x_d", "k_c", "k_c_design", "lower", "upper", "f_e", "u", "tau", "W",
              "V1", "V2", "V3", "alpha", "dalpha", "z1", "z2")

    def __len__(self):
        return self.t.size

    def error(self) -> np.ndarray:
        """Tracking error ``x - x_r`` (the error of the RMSE).

        Returns
        -------
        numpy.ndarray
            Shape ``(N+1, m)``.
        """
        return self.x - self.x_r

    def margin(self) -> np.ndarray:
        """Safety margin ``min(x - lower, upper - x)`` per axis (``k_c - |x|`` for (kc)).

        Returns
        -------
        numpy.ndarray
            Shape ``(N+1, m)``; negative = outside the constraint set.
        """
        return np.minimum(self.x - self.lower, self.upper - self.x)

    def law_margin(self) -> np.ndarray:
        """Margin against the bound the *law* runs on, per axis.

        The IBLF family runs on a constant bound (``[controller] iblf_bound``, e.g. ``min_t k_c(t)``), not on
        the scenario's ``k_c(t)`` that :meth:`margin` measures; the law's barrier is singular at its own
        bound, so this is the margin that says how close a run came to breaking the law. For the
        time-varying laws both margins are the same.

        Returns
        -------
        numpy.ndarray
            Shape ``(N+1, m)``.
        """
        kd = self.meta.get("k_c_design")
        if kd is None:
            return self.margin()
        kd = np.asarray(kd, dtype=float)
        if kd.ndim == 2:  # asymmetric: (lower, upper) per axis
            return np.minimum(self.x - kd[0], kd[1] - self.x)
        return kd - np.abs(self.x)

    def truncated(self, k: int) -> "SimResult":
        """The first ``k`` samples.

        Parameters
        ----------
        k : int

        Returns
        -------
        SimResult
        """
        kw = {a: getattr(self, a)[:k] for a in self.ARRAYS}
        return replace(self, **kw)

    def summary(self, t0: float = 10.0, settle_tol: float = 5e-3) -> dict:
        """JSON-able summary: RMSE per axis (of ``x - x_r``), RMSE after ``t0``, safety margin, effort.

        ``settling_time``: the first sample time after which ``max_i |x_i - x_r_i| <= settle_tol``
        for the rest of the run (``None`` if never). ``min_margin`` is measured against the scenario's
        bound (:meth:`margin`), ``min_margin_law`` against the bound the law runs on (:meth:`law_margin`).

        Parameters
        ----------
        t0 : float
            Start of ``rmse_after`` [s].
        settle_tol : float
            Tolerance of the settling time on ``max_i |x_i - x_r_i|`` [m].

        Returns
        -------
        dict
        """
        e = self.error()
        rmse = np.sqrt(np.mean(e**2, axis=0))
        after = self.t >= t0
        # no sample after t0 (a run shorter than t0): None, so that the summary is strict JSON
        rmse_after = np.sqrt(np.mean(e[after] ** 2, axis=0)).tolist() if after.any() else [None] * e.shape[1]
        marg = self.margin()
        lmarg = self.law_margin()
        kmin = np.unravel_index(np.argmin(marg), marg.shape)
        bad = np.flatnonzero((marg <= 0).any(axis=1))
        emax = np.abs(e).max(axis=1)
        above = np.flatnonzero(emax > settle_tol)
        if above.size == 0:
            settle = float(self.t[0])
        elif above[-1] + 1 < self.t.size:
            settle = float(self.t[above[-1] + 1])
        else:
            settle = None
        out = {
            "controller": self.controller,
            "rmse": rmse.tolist(),
            "rmse_error": RMSE_ERROR,
            "rmse_after": {"t0": t0, "values": rmse_after},
            "min_margin": float(marg[kmin]),
            "min_margin_axis": int(kmin[1]) + 1,
            "min_margin_t": float(self.t[kmin[0]]),
            "min_margin_per_axis": marg.min(axis=0).tolist(),
            "min_margin_law": float(lmarg.min()),
            "min_margin_law_t": float(self.t[np.unravel_index(np.argmin(lmarg), lmarg.shape)[0]]),
            "min_margin_law_per_axis": lmarg.min(axis=0).tolist(),
            "left_constraints": bool(bad.size),
            "left_constraints_t": float(self.t[bad[0]]) if bad.size else None,
            "max_abs_u": float(np.abs(self.u).max()),
            "max_abs_u_per_axis": np.abs(self.u).max(axis=0).tolist(),
            "max_abs_tau": float(np.abs(self.tau).max()),
            "settling_time": settle,
            "settling_tol": settle_tol,
            "paper_rmse": _paper_rmse(self.controller, e.shape[1]),
        }
        out.update({k: self.meta[k] for k in ("wall_s", "build_s", "integrator", "control", "dt", "n_sub",
                                              "t_final", "compiled", "readings", "options", "flags")
                    if k in self.meta})
        return out

    def save_npz(self, path, compressed: bool = True) -> Path:
        """All arrays plus ``meta`` (as JSON text) to ``path`` (``.npz``, written atomically).

        Parameters
        ----------
        path : str or pathlib.Path
        compressed : bool
            Deflate the arrays (about 3x smaller; ~3 s for a 60-s 1-kHz run instead of ~0.1 s).

        Returns
        -------
        pathlib.Path
        """
        path = Path(path)
        with atomic_path(path) as tmp:
            save = np.savez_compressed if compressed else np.savez
            save(tmp, controller=self.controller, meta=json.dumps(self.meta, default=str),
                 **{a: getattr(self, a) for a in self.ARRAYS})
        return path

    @classmethod
    def load_npz(cls, path) -> "SimResult":
        """Read a result written by :meth:`save_npz`.

        Parameters
        ----------
        path : str or pathlib.Path

        Returns
        -------
        SimResult
        """
        d = np.load(path, allow_pickle=False)
        return cls(controller=str(d["controller"]), meta=json.loads(str(d["meta"])),
                   **{a: d[a] for a in cls.ARRAYS})

    def save_csv(self, path) -> Path:
        """One row per sample; columns ``t, q1.., dq1.., x1.., ...`` (1-based axis suffixes), written atomically.

        Written in blocks of rows (a long run's rows as Python floats would take several times the
        arrays' memory); a non-finite value is an empty cell, never ``nan``.

        Parameters
        ----------
        path : str or pathlib.Path

        Returns
        -------
        pathlib.Path
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        cols, header = [], []
        for a in self.ARRAYS:
            v = getattr(self, a)
            v = v.reshape(v.shape[0], -1)
            cols.append(v)
            header += [a] if v.shape[1] == 1 and a in ("t", "V1", "V2", "V3") else \
                [f"{a}{j + 1}" for j in range(v.shape[1])]
        data = np.hstack(cols)
        with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for a in range(0, data.shape[0], 20000):
                block = data[a:a + 20000]
                rows = block.astype(object)
                rows[~np.isfinite(block)] = ""
                w.writerows(rows.tolist())
        return path
