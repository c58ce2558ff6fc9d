"""Is the sample rate fast enough for the loop that runs? The linearised sample map at the initial state.

The sampled loop (``control="zoh"``) is the map ``X_{k+1} = Phi(X_k, t_k; h)`` of one sample ``h = dt``:
``tau_k`` and ``dW_k`` from the law at ``X_k`` (the measured ``f_e(t_k)``), then the arm and the admittance
model (eq10) integrated by ``n_sub`` classical RK4 steps with ``tau_k`` held and ``f_e(t)`` acting, and
``W_{k+1} = W_k + h dW_k``: exactly the step :func:`fxtsym.sim.build_simulator` compiles (the tests check
``Phi`` against it). With ``control="continuous"`` (RK4) ``Phi`` is ``n_sub`` RK4 steps of the closed loop.

The fixed-time terms ``k2 sig(z2)^(2p-1) + k3 sig(z2)^(2q-1)`` (and ``k1 z2``) act through ``M_x^-1``: on a
light axis they are a fast mode ``lambda`` of the closed loop. Sampled with a zero-order hold, a real mode
``lambda`` becomes ``z ~ 1 - |lambda| h``, outside the unit circle once ``|lambda| h > 2``: the loop then
diverges within a few samples (issue 18: a 3-link arm at 1 kHz diverged at t = 3 ms). The check takes
the monodromy ``M(h) = dPhi/dX`` by CasADi AD (exact, not finite differences) at the initial state
``X_0`` and along the first :data:`WINDOW` seconds of the sampled run, and compares its spectral radius
with what the continuous closed loop itself does over one sample, ``exp(h sigma+)`` with
``sigma+ = max(0, max Re eig(A))``, ``A = df/dX`` of the continuous right-hand side at ``X_0``:

    too slow  <=>  log rho(M(h)) - h sigma+ > TOL      (TOL = 1e-3: an e-fold within 1000 samples)

so a physically unstable (or marginal) mode is not blamed on the sampling. The largest stable ``h`` is
found by bisection in ``log h`` (the map takes ``h`` as an input: no rebuild), and the suggested rate is
twice its inverse, rounded up to 1, 1.25, 1.5, 2, 2.5, 3, 4, 5, 6 or 8 times a power of ten: the fast
mode speeds up as ``z2`` shrinks (``|z2|^(2q - 2)``), which the factor 2 covers. Whether continuous
control at the same rate would do is read off the same ``A``: RK4 with step ``h/4`` is stable on
``A``'s spectrum when ``|R(h lambda / 4)| <= 1``, ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24``.

Where the Jacobian is not finite (the unregularised ``sig(W)^(2q-1)`` of the NN law at ``W = 0``: a
slope ``|W|^(2q-2) -> inf``, no linearisation) the states whose rows or columns are not finite are left
out and named in :attr:`SamplingCheck.excluded`. CVODES with continuous control adapts its step: the
check does not apply there; CVODES with ZOH is checked on the RK4 map with 4 steps per sample (the exact
flow of the held torque, to RK4 accuracy).
"""
from __future__ import annotations

import contextlib
import math
import time
import warnings
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["SamplingCheck", "SamplingWarning", "sampling_check", "sampling_function", "warning_lines", "TOL", "WINDOW"]

#: per-sample growth beyond the continuous loop's (``log rho - h sigma+``) that counts as too slow
TOL = 1e-3
#: the first seconds of the run along which the map is linearised (besides ``X_0``)
WINDOW = 5e-3
#: at most this many samples of the window
_WINDOW_SAMPLES = 50
#: the smallest fraction of the sample time the stable one is searched down to (2^-20: a million times the rate)
_SEARCH = 2.0 ** -20
#: the mantissas a suggested rate is rounded up to
_NICE = (1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


class SamplingWarning(UserWarning):
    """The control rate is too low for the loop's fast modes (see :func:`sampling_check`)."""


@dataclass(frozen=True)
class SamplingCheck:
    """What :func:`sampling_check` found about one loop at one rate."""

    controller: str
    """Registry name."""
    control: str
    """``"zoh"`` or ``"continuous"``."""
    integrator: str
    """``"rk"`` or ``"cvodes"``."""
    dt: float
    """Sample time ``h`` [s]."""
    n_sub: int
    """RK4 steps per sample of the checked map."""
    applicable: bool
    """False for CVODES with continuous control (variable step: nothing to check)."""
    spectral_radius: float
    """``rho(M(h))`` at ``X_0`` [-] (NaN if not applicable)."""
    window_radius: float
    """``max rho(M(h))`` over ``X_0`` and the first :data:`WINDOW` s of the sampled run (up to where the state
    or the Jacobian turns non-finite: a law that is not finite is no matter of the rate)."""
    continuous_growth: float
    """``sigma+ = max(0, max Re eig(A))`` of the continuous closed loop at ``X_0`` [1/s]."""
    too_slow: bool
    """``log rho - h sigma+ > TOL``: the rate is too low (warn)."""
    critical_dt: float | None
    """The largest ``h`` at which the map is still stable at the window's worst point (``X_0`` unless later
    states are worse) [s] (None if not searched or not found)."""
    suggested_rate: float | None
    """A rate [Hz] with a factor-2 margin on ``1/critical_dt``, rounded up (None when not too slow)."""
    continuous_stable: bool | None
    """Whether continuous control at this rate (RK4, 4 steps per sample) is stable on ``A``'s spectrum."""
    excluded: tuple = ()
    """States left out of the linearisation (non-finite Jacobian entries: a law not differentiable there)."""
    seconds: float = 0.0
    """Wall time of the check [s] (without building the map)."""

    @property
    def rate(self) -> float:
        """``1 / dt`` [Hz]."""
        return 1.0 / self.dt

    @property
    def message(self) -> str:
        """The warning text (one line): the rate, the spectral radius, the suggested rate and the remedies."""
        if not self.too_slow:
            return (f"{self.controller}: the {_hz(self.rate)} {self.control} loop is stable at its initial state "
                    f"(spectral radius {self.spectral_radius:.4g})")
        suggest = (f"about {_hz(self.suggested_rate)} would do: --rate {self.suggested_rate:g}" if self.suggested_rate
                   else f"not even {_hz(self.rate / _SEARCH)} is stable there (a gain too high to sample at the "
                        "initial state): --rate HZ")
        verdict = "stable" if self.continuous_stable else "also unstable"
        cont = "" if self.control == "continuous" else (
            " or --control continuous" + ("" if self.continuous_stable is None else
                                          f" (RK4, 4 steps per sample: {verdict} at {_hz(self.rate)})"))
        where = (f"at the initial state has spectral radius {self.spectral_radius:.3g} > 1"
                 if self.spectral_radius > 1 else
                 f"reaches spectral radius {self.window_radius:.3g} > 1 within {WINDOW * 1e3:g} ms")
        return (f"{self.controller}: the control rate {_hz(self.rate)} is too low for the loop's fast modes: the "
                f"linearised sample map ({self.control}, RK4 x{self.n_sub}) {where}, so the run diverges within a "
                f"few samples; {suggest}{cont}")


def _hz(rate: float) -> str:
    for scale, unit in ((1e6, "MHz"), (1e3, "kHz")):
        if rate >= scale:
            return f"{rate / scale:g} {unit}"
    return f"{rate:g} Hz"


def _nice_up(x: float) -> float:
    e = math.floor(math.log10(x))
    for mant in _NICE:
        if mant * 10 ** e >= x * (1 - 1e-12):
            return float(f"{mant * 10 ** e:.12g}")
    return float(10 ** (e + 1))


def sampling_function(ctrl, *, control: str, n_sub: int, integrator: str = "rk",
                      strict: bool = True) -> ca.Function | None:
    """The one-sample map of the loop that runs, its Jacobian and the continuous closed loop's Jacobian.

    Parameters
    ----------
    ctrl : fxtsym.laws.controllers.Controller
        The controller (its scenario's ``[perturbation]`` arm and force spikes included; no sensor noise).
    control : {"zoh", "continuous"}
    n_sub : int
        RK4 steps per sample.
    integrator : {"rk", "cvodes"}
    strict : bool
        ``False``: a law the map cannot be built from (e.g. a plugin's step that is not SX) gives ``None``
        instead of the error (the simulator's cache builds it beside the loop, never fatally).

    Returns
    -------
    casadi.Function or None
        ``samp(X, t, h) -> (X_next, M, A)``: ``Phi(X, t; h)``, ``dPhi/dX`` and ``df/dX`` of the continuous
        closed loop at ``(X, t)``; ``None`` for CVODES with continuous control.
    """
    if not strict:
        try:
            return sampling_function(ctrl, control=control, n_sub=n_sub, integrator=integrator)
        except Exception:  # noqa: BLE001 -- no check rather than no run
            return None
    from fxtsym.models.admittance import admittance_function
    from fxtsym.sim._loop import _Loop

    if integrator == "cvodes":
        if control == "continuous":
            return None
        n_sub = max(int(n_sub), 4)
    n, m, nW = ctrl.n, ctrl.m, ctrl.n_W
    ny = 2 * n + 2 * m
    lp = _Loop(ctrl, "fixed")
    adm = admittance_function(ctrl.scenario, m)
    X, t, h = ca.SX.sym("X", ny + nW), ca.SX.sym("t"), ca.SX.sym("h")
    P = ca.SX.sym("P", 0)

    def cont(s, Y):  # the closed loop with the law inside the ODE (continuous control)
        fe = lp.force(s, P)
        o = lp.law(s, Y[:n], Y[n:2 * n], fe, Y[2 * n:ny], Y[ny:], P)
        return ca.vertcat(Y[n:2 * n], lp.plant(Y[:n], Y[n:2 * n], o["tau"], fe, P), o["dxa"], o["dW"])

    def rk4(f, s, Y, steps):
        hh = h / steps
        for _ in range(int(steps)):
            k1 = f(s, Y)
            k2 = f(s + hh / 2, Y + hh / 2 * k1)
            k3 = f(s + hh / 2, Y + hh / 2 * k2)
            k4 = f(s + hh, Y + hh * k3)
            Y, s = Y + hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4), s + hh
        return Y

    if control == "zoh":
        o = lp.law(t, X[:n], X[n:2 * n], lp.force(t, P), X[2 * n:ny], X[ny:], P)
        tau = o["tau"]

        def held(s, Y):  # tau held over the sample, f_e(t) acting continuously (as build_simulator)
            fe = lp.force(s, P)
            return ca.vertcat(Y[n:2 * n], lp.plant(Y[:n], Y[n:2 * n], tau, fe, P), adm(s, Y[2 * n:], fe)[0])

        Xn = ca.vertcat(rk4(held, t, X[:ny], n_sub), X[ny:] + h * o["dW"])
    else:
        Xn = rk4(cont, t, X, n_sub)
    M = ca.jacobian(Xn, X)
    A = ca.jacobian(cont(t, X), X)
    return ca.Function("fxtsym_sampling", [X, t, h], [Xn, M, A], ["X", "t", "h"], ["X_next", "M", "A"])


def _state_names(n: int, m: int, nW: int) -> list:
    return ([f"q{i + 1}" for i in range(n)] + [f"dq{i + 1}" for i in range(n)] + [f"x_r{i + 1}" for i in range(m)]
            + [f"dx_r{i + 1}" for i in range(m)] + [f"W{i + 1}" for i in range(nW)])


def _finite_block(M: np.ndarray) -> tuple:
    """The states whose rows and columns of ``M`` are finite (a mask), and that submatrix."""
    ok = np.isfinite(M).all(axis=0) & np.isfinite(M).all(axis=1)
    return ok, M[np.ix_(ok, ok)]


def _radius(M: np.ndarray) -> float:
    return float(np.abs(np.linalg.eigvals(M)).max()) if M.size else 0.0


def _rk4_stable(A_eig: np.ndarray, h: float) -> bool:
    z = A_eig * h / 4
    R = 1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24
    return bool(np.abs(R).max() <= 1 + 1e-9) if z.size else True


def evaluate(fn: ca.Function | None, X0, sizes: tuple, *, controller: str, dt: float, control: str, n_sub: int,
             integrator: str) -> SamplingCheck:
    """:func:`sampling_check` on a built map (what :func:`fxtsym.sim.simulate` calls with its cached one).

    Parameters
    ----------
    fn : casadi.Function or None
        :func:`sampling_function`.
    X0 : array_like
        The initial closed-loop state.
    sizes : tuple of int
        ``(n, m, n_W)`` of the loop (for the names of excluded states).
    controller, control, integrator : str
    dt : float
        Sample time [s].
    n_sub : int
        RK4 steps per sample of the run.

    Returns
    -------
    SamplingCheck
    """
    t0 = time.perf_counter()
    n_sub_map = max(int(n_sub), 4) if integrator == "cvodes" else int(n_sub)
    if fn is None:
        return SamplingCheck(controller, control, integrator, dt, n_sub_map, False, float("nan"), float("nan"), 0.0,
                             False, None, None, None, (), time.perf_counter() - t0)
    X0 = np.asarray(X0, dtype=float).ravel()
    _, M0, A0 = (np.asarray(v) for v in fn(X0, 0.0, dt))
    okA, A = _finite_block(A0)
    eigA = np.linalg.eigvals(A) if A.size else np.zeros(0)
    sigma = max(0.0, float(eigA.real.max())) if eigA.size else 0.0
    ok0, _ = _finite_block(M0)
    keep = ok0 & okA

    def radius_at(h: float, X=X0, t=0.0) -> float:
        M = np.asarray(fn(X, t, h)[1])[np.ix_(keep, keep)]
        return _radius(M) if np.isfinite(M).all() else float("nan")

    def too_slow(rho: float, h: float) -> bool:
        return not (math.log(max(rho, 1e-300)) - h * sigma <= TOL)  # NaN counts as too slow

    # X_0, then the first WINDOW seconds of the sampled run (stopped once too slow, or where the state or the
    # Jacobian is not finite: a law that is not finite there is no matter of the rate, and the run says so)
    rho = rho_w = radius_at(dt)
    X = X0
    worst = (X0, 0.0)  # where the window's largest radius is: the point the stable h is searched at
    for k in range(1, min(_WINDOW_SAMPLES, max(1, int(math.ceil(WINDOW / dt)))) + 1):
        if too_slow(rho_w, dt):
            break
        X = np.asarray(fn(X, (k - 1) * dt, dt)[0]).ravel()
        r = radius_at(dt, X, k * dt) if np.isfinite(X).all() else float("nan")
        if not math.isfinite(r):
            break
        if r > rho_w:
            rho_w, worst = r, (X, k * dt)
    slow = bool(keep.any()) and too_slow(rho_w, dt)
    crit = suggested = None
    if slow:
        lo, hi = dt * _SEARCH, dt  # stable at lo (else not found), too slow at hi
        if not too_slow(radius_at(lo, *worst), lo):
            for _ in range(30):
                mid = math.sqrt(lo * hi)
                if too_slow(radius_at(mid, *worst), mid):
                    hi = mid
                else:
                    lo = mid
                if hi / lo < 1.01:
                    break
            crit = lo
            suggested = _nice_up(2.0 / crit)
    n, m, nW = sizes
    names = _state_names(n, m, nW) if 2 * n + 2 * m + nW == X0.size else [f"X{i + 1}" for i in range(X0.size)]
    return SamplingCheck(controller, control, integrator, float(dt), n_sub_map, True, rho, rho_w, sigma, slow, crit,
                         suggested, _rk4_stable(eigA, dt) if slow and control == "zoh" else None,
                         tuple(nm for nm, k in zip(names, keep) if not k), time.perf_counter() - t0)


#: what the map does not depend on (``h`` and ``X_0`` are its inputs; the noise is not in it)
_NOT_IN_THE_MAP = ("sim.dq0", "sim.t_final", "sim.dt", "perturbation.seed", "perturbation.q0_offset",
                   "perturbation.dq0_offset", "perturbation.q_noise", "perturbation.dq_noise")


def _structure(scenario) -> tuple:
    """``scenario`` as ``(path, repr(value))`` pairs but :data:`_NOT_IN_THE_MAP` (as the simulator's cache keys)."""
    from dataclasses import fields

    from fxtsym.config import TABLES

    from fxtsym.config._urdf import robot_key

    return tuple((f"{t}.{f.name}", repr(getattr(getattr(scenario, t), f.name))) for t in TABLES
                 for f in fields(getattr(scenario, t)) if f"{t}.{f.name}" not in _NOT_IN_THE_MAP) + (
        ("plant.urdf#content", robot_key(scenario.plant)),)


#: the maps built by :func:`sampling_check` (not those of the simulator's cache), by loop (most recent last)
_FUNCTIONS: dict = {}
_MAX_FUNCTIONS = 16


def sampling_check(scenario, controller: str, *, dt: float | None = None, control: str | None = None,
                   n_sub: int | None = None, integrator: str = "rk", options=None, X0=None) -> SamplingCheck:
    """Whether the control rate is high enough for the loop's fast modes (see the module docstring).

    Linearises the one-sample map of the loop that runs (the law's ``step``, the arm, (eq10), RK4 with
    ``n_sub`` steps, ZOH or continuous control) at the initial state and along the first :data:`WINDOW`
    seconds by CasADi AD, and compares its spectral radius with the continuous closed loop's growth over
    one sample. Too slow: the largest stable sample time is found by bisection and a rate with a factor-2
    margin is suggested. Cheap once built (a few ms to tens of ms; :func:`fxtsym.sim.simulate` uses the map
    cached with its loop, on disk too).

    Parameters
    ----------
    scenario : fxtsym.config.Scenario or None
        Any valid scenario (``None``: the paper's).
    controller : str
        A key of :data:`fxtsym.laws.registry.REGISTRY`.
    dt : float, optional
        Sample time [s] (default ``[sim] dt``).
    control : {"zoh", "continuous"}, optional
        Default ``[sim] control``.
    n_sub : int, optional
        RK4 steps per sample (default 1 for ZOH, 4 for continuous, as :func:`fxtsym.sim.simulate`).
    integrator : {"rk", "cvodes"}
    options : fxtsym.config.ControllerSettings, optional
        Overrides ``scenario.controller``.
    X0 : array_like, optional
        Initial state (default that of :func:`fxtsym.sim.simulate`).

    Returns
    -------
    SamplingCheck
        ``too_slow``, ``spectral_radius``, ``suggested_rate``, ``message``, ...

    Raises
    ------
    fxtsym.config.ConfigError
        Bad input (as :func:`fxtsym.sim.simulate`).
    """
    from fxtsym.config import ConfigError, paper_scenario
    from fxtsym.laws.controllers import build_controller, validate
    from fxtsym.sim._loop import _initial_state

    scenario = scenario or paper_scenario()
    options = options or scenario.controller
    control = scenario.sim.control if control is None else control
    problems = validate(controller, scenario, options)
    if problems:
        raise ConfigError(problems)
    from fxtsym.sim._common import CONTROL_MODES, INTEGRATORS

    dt = float(scenario.sim.dt if dt is None else dt)
    n_sub = (1 if control == "zoh" else 4) if n_sub is None else n_sub
    bad = [msg for ok, msg in (
        (integrator in INTEGRATORS, f"integrator must be one of {INTEGRATORS}, got {integrator!r}"),
        (control in CONTROL_MODES, f"control must be one of {CONTROL_MODES}, got {control!r}"),
        (math.isfinite(dt) and dt > 0, f"dt must be finite and > 0, got {dt}"),
        (isinstance(n_sub, int) and not isinstance(n_sub, bool) and n_sub >= 1,
         f"n_sub must be an integer >= 1, got {n_sub!r}")) if not ok]
    if bad:
        raise ConfigError(bad)
    key = (_structure(scenario), controller, repr(options), control, n_sub, integrator)
    hit = _FUNCTIONS.pop(key, None)
    if hit is None:
        ctrl = build_controller(controller, scenario, options)
        fn = sampling_function(ctrl, control=control, n_sub=n_sub, integrator=integrator)
        hit = (fn, (ctrl.n, ctrl.m, ctrl.n_W), tuple(float(v) for v in ctrl.initial_admittance()))
    _FUNCTIONS[key] = hit  # most recently used last
    while len(_FUNCTIONS) > _MAX_FUNCTIONS:
        _FUNCTIONS.pop(next(iter(_FUNCTIONS)))
    fn, sizes, xa0 = hit
    X0v = _initial_state(scenario, xa0, sizes[2], X0)
    return evaluate(fn, X0v, sizes, controller=controller, dt=dt, control=control, n_sub=n_sub,
                    integrator=integrator)


def warn(check: SamplingCheck, stacklevel: int = 3) -> None:
    """Issue ``check.message`` as a :class:`SamplingWarning` if the rate is too low.

    Parameters
    ----------
    check : SamplingCheck
    stacklevel : int
        As for :func:`warnings.warn`.
    """
    if check.too_slow:
        warnings.warn(check.message, SamplingWarning, stacklevel=stacklevel)


@contextlib.contextmanager
def warning_lines(shown: set | None = None, key: str | None = None, label: str = "", write=None):
    """A context in which a :class:`SamplingWarning` prints as one line ``fxtsym: warning: ...`` when issued.

    The commands use it (the library only warns): ``fxtsym simulate`` prints each, ``fxtsym reproduce`` once
    per controller (``shown``/``key``). Other warnings go to the previous handler.

    Parameters
    ----------
    shown : set, optional
        Keys already printed: a warning whose ``key`` is in it is dropped, else ``key`` is added.
    key : str, optional
        The key of the warnings issued inside (e.g. the controller).
    label : str
        Put in brackets before the message (a variant's reading).
    write : callable, optional
        ``write(line)`` (default: print to stderr; ``tqdm.write`` under a progress bar).

    Yields
    ------
    None
    """
    import sys

    def out(line):
        print(line, file=sys.stderr, flush=True)

    write = write or out
    with warnings.catch_warnings():
        warnings.simplefilter("always", SamplingWarning)
        previous = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            if not issubclass(category, SamplingWarning):
                previous(message, category, filename, lineno, file, line)
            elif shown is None or key not in shown:
                if shown is not None:
                    shown.add(key)
                write(f"fxtsym: warning: {f'[{label}] ' if label else ''}{message}")

        warnings.showwarning = show
        yield
