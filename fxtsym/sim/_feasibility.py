"""The checks before a run: the bound, the initial state and the reference inside the constraint set (compiled)."""
from __future__ import annotations


import casadi as ca
import numpy as np

from fxtsym.models.admittance import reference_step, spike_parameters
from fxtsym.codegen import compiler_available, jit
from fxtsym.config import Scenario
from fxtsym.laws.controllers import (Controller)
from fxtsym.sim._common import CHUNK
from fxtsym.sim._loop import _run_chunks


class _Feasibility:
    """The checks of :func:`check_feasible`, with what does not change between runs computed once."""

    def __init__(self, scenario: Scenario, m: int, kin: ca.Function, k_c_design, bound: ca.Function,
                 t_final: float, dt: float, allow_infeasible: bool):
        sc = scenario
        self.scenario, self.m, self.kin, self.dt = sc, m, kin, dt
        self.N = int(round(t_final / dt))
        self.grid = np.arange(self.N + 1) * dt
        grid = self.grid
        self.bound_problems = []
        c = sc.constraints
        if c.asymmetric:
            lo, hi = (np.asarray(v).T for v in bound.map(grid.size)(grid.reshape(1, -1)))
        else:  # (kc) in numpy: the same formula as fxtsym.laws.controllers.bound_sx
            raw = np.stack([o + a * np.cos(w * grid + p) for o, a, w, p in zip(c.offset, c.amp, c.freq, c.phase)], 1)
            if sc.readings.kc_sign == "abs":
                raw = raw * np.array([1.0 if o >= 0 else -1.0 for o in c.offset])
            lo, hi = -raw, raw
        bad = np.argwhere(~(hi - lo > 0))
        if bad.size:
            k, i = bad[0]
            if c.asymmetric:
                self.bound_problems.append(f"[constraints] axis {i + 1}: lower({grid[k]:g}) = {lo[k, i]:.4g} must be "
                                           f"< upper = {hi[k, i]:.4g}")
            else:
                msg = (f"[constraints] axis {i + 1}: bound k_c{i + 1}(t={grid[k]:g}) = {hi[k, i]:.4g} must be > 0 "
                       f"(readings.kc_sign={sc.readings.kc_sign!r}: |x_{i + 1}| <= k_c{i + 1} is then empty)")
                if not allow_infeasible:
                    self.bound_problems.append(msg)
                hi = np.abs(hi)
                lo = -hi
        self.lo, self.hi = lo, hi
        kdes = k_c_design
        self.kdes = None
        if kdes is not None:
            self.kdes = (np.asarray(kdes[0]), np.asarray(kdes[1])) if c.asymmetric else \
                (-np.abs(np.asarray(kdes)), np.abs(np.asarray(kdes)))
        self._ref = {}

    def reference(self, spikes) -> np.ndarray:
        """``x_r`` of (eq10) alone on the grid (RK4, 4 substeps; compiled), with the force spikes."""
        key = tuple(spikes)
        if key not in self._ref:
            self._ref = {k: v for k, v in self._ref.items() if k == ()}  # keep the unperturbed one
            self._ref[key] = _reference(self.scenario, self.N, self.dt, self.m, spikes)
        return self._ref[key]

    def problems(self, q0, origin, spikes=(), q0_true=None) -> list:
        """Messages naming the parameter and the broken condition (see :func:`check_feasible`)."""
        out = list(self.bound_problems)
        m, lo, hi, grid = self.m, self.lo, self.hi, self.grid
        q0 = np.asarray(q0, dtype=float)
        pos, J0 = (np.asarray(v) for v in self.kin(q0))
        sv = np.linalg.svd(J0, compute_uv=False)
        if sv.min() < 1e-6 * max(sv.max(), 1e-300):
            out.append(f"[sim] q0 = {[float(v) for v in q0]}: the Jacobian is singular (singular values "
                       f"{sv.round(9).tolist()}); (eq4) needs J of full rank")

        def task_x(q, p):  # the origin shifts the tip position, never phi nor a joint task (origin 0)
            x = p.ravel().copy()
            k = min(2, x.size)  # a one-joint arm's task has one axis (its origin is 0 anyway)
            x[:k] -= np.asarray(origin, dtype=float)[:k]
            return x

        starts = [("[sim] q0", task_x(q0, pos))]
        if q0_true is not None and not np.array_equal(np.asarray(q0_true), q0):
            q1 = np.asarray(q0_true, dtype=float)
            starts.append(("[perturbation] q0_offset", task_x(q1, np.asarray(self.kin(q1)[0]))))
        for where, x0 in starts:
            for i in range(m):
                if not lo[0, i] < x0[i] < hi[0, i]:
                    out.append(f"{where}: initial state outside the constraint set: x{i + 1}(0) = {x0[i]:.4g} must be "
                               f"in ({lo[0, i]:.4g}, {hi[0, i]:.4g})")
                if self.kdes is not None and not self.kdes[0][i] < x0[i] < self.kdes[1][i]:
                    out.append(f"{where}: x{i + 1}(0) = {x0[i]:.4g} must be inside the IBLF bound "
                               f"({self.kdes[0][i]:.4g}, {self.kdes[1][i]:.4g})")
        xr = self.reference(tuple(spikes))
        for i in range(m):
            over = np.flatnonzero(~((lo[:, i] < xr[:, i]) & (xr[:, i] < hi[:, i])))
            if over.size:
                k = over[0]
                out.append(f"[constraints] axis {i + 1}: the bound crosses the reference: x_r{i + 1}(t={grid[k]:g}) = "
                           f"{xr[k, i]:.4g} is not in ({lo[k, i]:.4g}, {hi[k, i]:.4g})")
            if self.kdes is not None:
                klo, khi = self.kdes
                over = np.flatnonzero(~((klo[i] < xr[:, i]) & (xr[:, i] < khi[i])))
                if over.size:
                    out.append(f"[controller] iblf_bound axis {i + 1}: x_r{i + 1}(t={grid[over[0]]:g}) = "
                               f"{xr[over[0], i]:.4g} is outside the IBLF bound ({klo[i]:.4g}, {khi[i]:.4g})")
        return out


_REF_FUNS: dict = {}


def _reference(scenario: Scenario, N: int, dt: float, m: int, spikes) -> np.ndarray:
    """(eq10) alone by RK4 (4 substeps per sample), as :func:`fxtsym.models.admittance.reference_trajectory`, compiled."""
    from fxtsym.models.admittance import desired_sx

    key = (repr(scenario.trajectory), repr(scenario.admittance), dt, m, len(spikes))
    if key not in _REF_FUNS:
        step = reference_step(scenario, dt, m, n_spikes=len(spikes))
        ch = min(CHUNK, max(N, 1))
        run = step.mapaccum("fxtsym_ref", ch)
        c = jit(run) if compiler_available() else None
        t = ca.SX.sym("t")
        xd = desired_sx(t, scenario.trajectory, m)
        y0 = ca.Function("xa0", [t], [ca.vertcat(xd[0], xd[1])])
        _REF_FUNS[key] = (c if c is not None else run, ch, np.asarray(y0(0.0)).ravel())
    run, ch, y0 = _REF_FUNS[key]
    if N == 0:
        return y0[None, :m]
    n_pad = -(-N // ch) * ch
    grid = np.arange(n_pad) * dt
    mapped = [grid[:, None]]
    if spikes:
        mapped.append(("const", np.broadcast_to(spike_parameters(spikes, m), (ch, len(spikes) * (m + 2)))))
    (ys,) = _run_chunks(run, y0, N, ch, mapped, stop_nonfinite=False, offsets=[1])
    ys[0] = y0
    return ys[:, :m]


def _kin_function(ctrl: Controller) -> ca.Function:
    """``kin(q) -> x, J``: the task coordinates at the base origin (:func:`fxtsym.models.task.coordinates`) and task J."""
    from fxtsym.models.task import coordinates

    task = ctrl.task
    q = ca.SX.sym("q", task.n)
    x = coordinates(task, q, ca.DM.zeros(2))
    return ca.Function("kin", [q], [x, ca.jacobian(x, q)], ["q"], ["x", "J"])


def check_feasible(ctrl: Controller, t_final: float, dt: float, *, allow_infeasible: bool = False) -> list:
    """Problems with the initial state, the bound and the reference (checked on the sample grid).

    * ``lower_i(t) < upper_i(t)`` for all samples (for (kc): ``k_c_i(t) > 0``; a bound ``<= 0`` is
      refused unless ``allow_infeasible``, for the literal reading of (kc): then ``|k_c|`` is used below);
    * ``J(q0)`` of full row rank;
    * ``lower_i(0) < x_i(0) < upper_i(0)`` (and inside the IBLF's constant bound), also for the
      perturbed start ``q0 + [perturbation] q0_offset``;
    * ``lower_i(t) < x_r_i(t) < upper_i(t)`` along the admittance reference (eq10) with the force spikes
      of ``[perturbation]`` (RK4 of (eq10) alone, compiled).

    Parameters
    ----------
    ctrl : fxtsym.laws.controllers.Controller
    t_final, dt : float
        The run's duration and sample time [s].
    allow_infeasible : bool
        Accept an empty constraint set (reading ``kc_sign="literal"``).

    Returns
    -------
    list of str
        Messages naming the parameter and the broken condition.
    """
    from fxtsym.models.task import task_origin

    sc = ctrl.scenario
    f = _Feasibility(sc, ctrl.m, _kin_function(ctrl), ctrl.k_c_design, ctrl.bound, t_final, dt, allow_infeasible)
    p = sc.perturbation
    q_true = np.asarray(sc.sim.q0) + np.asarray(p.per_joint("q0_offset", sc.n))
    return f.problems(sc.sim.q0, task_origin(sc), p.spikes, q_true)


# ----------------------------------------------------------------------------- building the loop
