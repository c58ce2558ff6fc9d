"""Figures corresponding to the paper's Figs. 5-9 (matplotlib, Agg backend).

Every function takes :class:`fxtsym.sim.SimResult` objects and a path, and
returns the path written. A run that leaves the constraint set is marked in
red on the trajectory figures (safety is the paper's headline claim).
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from fxtsym._io import atomic_path  # noqa: E402
from fxtsym.laws.registry import specs  # noqa: E402

__all__ = ["trajectories", "tracking_errors", "nn_weights", "control_effort", "forces", "reference_vs_desired",
           "label"]


def label(name: str) -> str:
    """The registry title of controller ``name`` (the name itself if it is not registered).

    Parameters
    ----------
    name : str

    Returns
    -------
    str
    """
    s = specs().get(name)
    return s.title if s is not None else name


def _save(fig, path) -> Path:
    fig.tight_layout()
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, format=Path(path).suffix.lstrip(".") or "png")
    finally:
        plt.close(fig)
    return Path(path)


def trajectories(results, path, title: str) -> Path:
    """Task-space x_i(t) of each controller with x_r and the time-varying bounds (Figs. 5, 6).

    Parameters
    ----------
    results : list of fxtsym.sim.SimResult
        One row of panels per run.
    path : str or pathlib.Path
        PNG to write (atomically).
    title : str
        Figure title.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    n_ax = results[0].x.shape[1]
    fig, axes = plt.subplots(len(results), n_ax, figsize=(10, 2.6 * len(results)), sharex=True, squeeze=False)
    for r, row in zip(results, axes):
        out = (r.margin() <= 0).any(axis=1)
        for i, ax in enumerate(row):
            ax.fill_between(r.t, r.lower[:, i], r.upper[:, i], color="0.93", label="constraint set")
            ax.plot(r.t, r.upper[:, i], "k--", lw=0.8, label="bounds")
            ax.plot(r.t, r.lower[:, i], "k--", lw=0.8)
            ax.plot(r.t, r.x_r[:, i], "C1", lw=1.0, label="$x_r$")
            ax.plot(r.t, r.x[:, i], "C0", lw=1.0, label="$x$")
            if out.any():
                ax.plot(r.t[out], r.x[out, i], "r.", ms=2, label="outside the constraint set")
            ax.set_ylabel(f"$x_{i + 1}$ [m]")
            ax.set_title(f"{label(r.controller)}: axis {i + 1}", fontsize=9)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)


def _per_axis_all(results, values, ylabel, path, *, log: bool = False, lw: float = 0.9) -> Path:
    """One subplot per axis, one line per controller (dashed: model-based, solid: with NN)."""
    n = values(results[0]).shape[1]
    fig, axes = plt.subplots(n, 1, figsize=(10, 3.0 * n), sharex=True)
    for i, ax in enumerate(np.atleast_1d(axes)):
        for j, r in enumerate(results):
            (ax.semilogy if log else ax.plot)(r.t, values(r)[:, i], lw=lw, color=f"C{j}",
                                              ls="-" if specs().get(r.controller) is not None and specs()[r.controller].nn else "--",
                                              label=label(r.controller))
        ax.set_ylabel(ylabel(i + 1))
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].legend(fontsize=7, ncol=3)
    np.atleast_1d(axes)[-1].set_xlabel("t [s]")
    return _save(fig, path)


def tracking_errors(results, path) -> Path:
    """Tracking errors x_i - x_r_i of all controllers (Fig. 7), log scale.

    Parameters
    ----------
    results : list of fxtsym.sim.SimResult
    path : str or pathlib.Path
        PNG to write (atomically).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return _per_axis_all(results, lambda r: np.abs(r.error()) + 1e-12,
                         lambda i: f"$|x_{i} - x_{{r,{i}}}|$ [m]", path, log=True)


def nn_weights(result, path) -> Path:
    """Evolution of the NN weights W_i of one controller (Fig. 8).

    Parameters
    ----------
    result : fxtsym.sim.SimResult
        A run of an NN controller.
    path : str or pathlib.Path
        PNG to write (atomically).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    n_ax = result.x.shape[1]
    W = result.W.reshape(result.W.shape[0], n_ax, -1)
    fig, axes = plt.subplots(n_ax, 1, figsize=(10, 2.8 * n_ax), sharex=True)
    for i, ax in enumerate(np.atleast_1d(axes)):
        ax.plot(result.t, W[:, i, :], lw=0.8)
        ax.set_ylabel(f"$\\hat W_{i + 1}$")
        ax.set_title(f"{label(result.controller)}: NN of axis {i + 1} ({W.shape[2]} nodes)", fontsize=9)
    np.atleast_1d(axes)[-1].set_xlabel("t [s]")
    return _save(fig, path)


def control_effort(results, path) -> Path:
    """Joint torques tau_c = J^T u of all controllers (Fig. 9).

    Parameters
    ----------
    results : list of fxtsym.sim.SimResult
    path : str or pathlib.Path
        PNG to write (atomically).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return _per_axis_all(results, lambda r: r.tau, lambda i: f"$\\tau_{{c,{i}}}$ [N m]", path, lw=0.7)


def forces(result, path) -> Path:
    """The human force profile (fe) (the paper's Fig. 4).

    Parameters
    ----------
    result : fxtsym.sim.SimResult
    path : str or pathlib.Path
        PNG to write (atomically).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    fig, ax = plt.subplots(figsize=(8, 2.8))
    for i in range(result.f_e.shape[1]):
        ax.plot(result.t, result.f_e[:, i], label=f"$f_{{e,{i + 1}}}$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("force [N]")
    ax.legend()
    return _save(fig, path)


def reference_vs_desired(result, path) -> Path:
    """x_r (admittance output, eq10) against x_d (xd) (the paper's Fig. 3).

    Parameters
    ----------
    result : fxtsym.sim.SimResult
    path : str or pathlib.Path
        PNG to write (atomically).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    n_ax = result.x.shape[1]
    fig, axes = plt.subplots(n_ax, 1, figsize=(8, 2.6 * n_ax), sharex=True)
    for i, ax in enumerate(np.atleast_1d(axes)):
        ax.plot(result.t, result.x_d[:, i], "k--", lw=0.9, label="$x_d$")
        ax.plot(result.t, result.x_r[:, i], "C1", lw=1.0, label="$x_r$")
        ax.set_ylabel(f"axis {i + 1} [m]")
    np.atleast_1d(axes)[0].legend()
    np.atleast_1d(axes)[-1].set_xlabel("t [s]")
    return _save(fig, path)
