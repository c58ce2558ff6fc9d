"""Fuzz of the exported C status contract (issue 9): >= 10^5 states driven in C by a driver written here.

Each state goes through ``_step``, ``_step_update`` and ``_eval``; the driver writes the three statuses,
whether every output is finite, and the torques. The expected status is computed here, independently
of the C wrapper: the checks of the header (in their order) applied in numpy to the law's values from
CasADi's virtual machine (``code.law``, not the compiled code). States within rounding of a threshold
(|tau| within 1e-9 of TAU_LIMIT, an overflow boundary, a guard margin below 1e-12) are counted as
ambiguous and accept either status; they must stay rare.
"""
from __future__ import annotations

import subprocess

import numpy as np
import pytest

from fxtsym import codegen, config

STATUS = codegen.STATUS
pytestmark = pytest.mark.skipif(not codegen.compiler_available(), reason="no C compiler: fuzz skipped")

DRIVER = r"""
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "PFX.h"
#include "PFX_casadi.h"
#define N PFXU_N
#define M PFXU_M
#define NI NIN
#define NR (3 + 2 * N + M + NI * M + PFXU_NXA + PFXU_NW + 2)
static int fin(const double *v, int n) { int i; for (i = 0; i < n; ++i) if (!isfinite(v[i])) return 0; return 1; }
int main(int argc, char **argv)
{
  FILE *in = fopen(argv[1], "rb"), *out = fopen(argv[2], "wb");
  double r[NR], tau1[N], tau2[N], res_row[8 + 2 * N + M];
  PFX_inputs inp;
  PFX_state s, s2;
  PFX_outputs o;
  (void)argc;
  if (in == NULL || out == NULL) return 1;
  while (fread(r, sizeof(double), NR, in) == NR) {
    int mode = (int)r[0], k = 3, i, st1, st2, st3, fin_eval;
    double t = r[1], dt = r[2];
    const double *q = r + k, *dq = r + k + N, *fe = r + k + 2 * N;
    k += 2 * N + M;
    memset(&inp, 0, sizeof inp);
    PFX_init(&s);
    memcpy((double *)&inp, r + k, sizeof(double) * NI * M + (NI == 0 ? 0 : 0));
    k += NI * M;
    memcpy(s.e, r + k, sizeof(double) * PFXU_NXA);
    k += PFXU_NXA;
    memcpy(s.W, r + k, sizeof(double) * PFXU_NW);
    k += PFXU_NW;
    memcpy(s.origin, r + k, sizeof(double) * 2);
    if (mode == 1) { /* z1 = 0 exactly: x_d := x (as the law computes it), e[0..M) = 0 */
      const casadi_real *arg[PFXU_EVAL_SZ_ARG];
      casadi_real *res[PFXU_EVAL_SZ_RES];
      casadi_int iw[PFXU_EVAL_SZ_IW];
      casadi_real w[PFXU_EVAL_SZ_W];
      memset(&o, 0, sizeof o);
      arg[0] = &t; arg[1] = q; arg[2] = dq; arg[3] = fe; arg[4] = s.e; arg[5] = s.W; arg[6] = s.origin;
      for (i = 0; i < NI; ++i) arg[7 + i] = (const double *)&inp + i * M;
      LAWRES
      PFX_eval_fn(arg, res, iw, w, 0);
      memcpy(inp.x_d, o.x, sizeof(double) * M);
      for (i = 0; i < M; ++i) s.e[i] = 0.0;
    }
    s2 = s;
    st1 = PFX_step(t, q, dq, fe, &inp, &s, tau1);
    st2 = PFX_step_update(t, dt, q, dq, fe, &inp, &s2, tau2);
    st3 = PFX_eval(t, q, dq, fe, &inp, &s, &o);
    fin_eval = fin((const double *)&o, (int)(sizeof o / sizeof(double)));
    res_row[0] = st1; res_row[1] = st2; res_row[2] = st3;
    res_row[3] = fin(tau1, N) && fin(tau2, N);
    res_row[4] = fin(s2.e, PFXU_NXA) && fin(s2.W, PFXU_NW);
    res_row[5] = fin_eval;
    res_row[6] = 0; res_row[7] = 0;
    memcpy(res_row + 8, tau1, sizeof tau1);
    memcpy(res_row + 8 + N, tau2, sizeof tau2);
    memcpy(res_row + 8 + 2 * N, inp.x_d, sizeof(double) * M);
    fwrite(res_row, sizeof(double), 8 + 2 * N + M, out);
  }
  fclose(in);
  return fclose(out) != 0;
}
"""

PER_CLASS = 10_000


@pytest.fixture(scope="module")
def fuzz_build(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz")
    res = codegen.export_c("fxt-nn", config.paper_scenario(), d / "x")
    code, p = res.code, res.prefix
    assert code.input_names[:3] == ("x_d", "dx_d", "ddx_d")
    law = code.eval_fn
    lawres = " ".join(f"res[{i}] = o.{law.name_out(i)};" for i in range(law.n_out()))
    src = (DRIVER.replace("PFXU", p.upper()).replace("PFX", p).replace("NIN", str(len(code.input_names)))
           .replace("LAWRES", lawres))
    (res.out_dir / "fuzz.c").write_text(src)
    objs = codegen.compile_objects(res.out_dir, [f"{p}_casadi.c", f"{p}.c", "fuzz.c"], pic=False)
    cc = codegen.find_compiler()
    subprocess.run([*cc, "-o", "fuzz", *[o.name for o in objs], "-lm"], cwd=res.out_dir, check=True)
    return res


def _states(code, rng):
    """Rows of the driver per class, as a dict class -> (mode, t, dt, q, dq, fe, inputs, e, W, origin)."""
    n, m, nW, NI = code.n, code.m, code.n_W, len(code.input_names)
    K = PER_CLASS

    def base(k):
        t = rng.uniform(0, 60, k)
        q = np.column_stack([rng.uniform(-np.pi, np.pi, k), rng.choice([-1, 1], k) * rng.uniform(0.2, np.pi - 0.2, k)])
        inp = np.zeros((k, NI, m))
        for j in range(k):
            v = codegen.reference_inputs(code, t[j]) if j < 50 else None
            if v is not None:
                inp[j] = np.array([v[nm] for nm in code.input_names])
        # runtime reference and bounds: x_d inside, k_c in [0.3, 0.6], rates random
        inp[:, 0] = rng.uniform(-0.15, 0.15, (k, m))
        inp[:, 1] = rng.normal(0, 0.1, (k, m))
        inp[:, 2] = rng.normal(0, 0.1, (k, m))
        inp[:, 3] = rng.uniform(0.3, 0.6, (k, m))
        inp[:, 4] = rng.normal(0, 0.05, (k, m))
        inp[:, 5] = rng.normal(0, 0.02, (k, m))
        e = np.column_stack([rng.normal(0, 0.01, (k, m)), rng.normal(0, 0.05, (k, m))])
        return dict(mode=np.zeros(k), t=t, dt=np.full(k, code.dt), q=q, dq=rng.normal(0, 0.5, (k, n)),
                    fe=rng.normal(0, 2, (k, m)), inp=inp, e=e, W=rng.normal(0, 0.5, (k, nW)),
                    origin=np.tile(code.origin, (k, 1)))

    # x(q) of the law with the default origin (for classes that place x relative to k_c)
    def x_of(q):
        return np.asarray(code.kinematics.map(q.shape[0])(q.T)[0]).T

    out = {}
    out["interior"] = base(2 * K)
    b = base(K)
    b["mode"][:] = 1
    out["z1=0"] = b
    b = base(K)  # z2 ~ 0: dq = J^-1 alpha (alpha does not depend on dq)
    a = _law(code, b)
    J = np.asarray(code.kinematics.map(K)(b["q"].T)[1]).reshape(m, K, n, order="F").transpose(1, 0, 2)
    with np.errstate(all="ignore"):
        dq = np.linalg.solve(J, np.nan_to_num(a["alpha"]).T[..., None])[..., 0]
    keep = np.all(np.isfinite(a["alpha"]), axis=0) & np.all(np.isfinite(dq), axis=1)
    b["dq"][keep] = dq[keep]  # where alpha is undefined (x outside the set) the rates stay random
    out["z2=0"] = b
    b = base(K)
    b["W"][:] = 0.0
    out["W=0"] = b
    b = base(K)  # |x_i| -> k_c_i from inside on one axis: k_c_i = |x_i| / (1 - delta)
    x = x_of(b["q"])
    ax = rng.integers(0, m, K)
    delta = 10.0 ** -rng.uniform(1, 12, K)
    b["inp"][:, 3] = np.maximum(2 * np.abs(x), 0.3)
    b["inp"][np.arange(K), 3, ax] = np.abs(x[np.arange(K), ax]) / (1 - delta)
    b["inp"][:, 0] = 0.0
    b["e"][:, :m] = 0.0  # x_r = x_d = 0: inside
    out["x->k_c"] = b
    b = base(K)  # outside: x beyond k_c on one axis, or x_r beyond
    x = x_of(b["q"])
    b["inp"][:, 3] = np.maximum(2 * np.abs(x), 0.3)
    half = K // 2
    b["inp"][np.arange(half), 3, ax[:half]] = np.abs(x[np.arange(half), ax[:half]]) * rng.uniform(0.2, 0.999, half)
    b["inp"][half:, 0] = 0.0
    b["e"][np.arange(half, K), ax[half:]] = b["inp"][np.arange(half, K), 3, ax[half:]] * rng.uniform(1.0, 3, K - half)
    out["outside"] = b
    b = base(K)  # NaN / inf in one entry of one input
    flat = ["t", "q", "dq", "fe", "inp", "e", "W", "origin"]
    for j in range(K):
        key = flat[rng.integers(0, len(flat))]
        bad = rng.choice([np.nan, np.inf, -np.inf])
        if key == "t":
            b["t"][j] = bad
        else:
            arr = b[key][j]
            arr.reshape(-1)[rng.integers(0, arr.size)] = bad
    out["nonfinite"] = b
    b = base(K)  # k_c <= 0 on one axis
    b["inp"][np.arange(K), 3, ax] = rng.choice([0.0, -0.0, -1e-300, -0.2], K)
    out["k_c<=0"] = b
    b = base(K)  # huge W: above W_LIMIT (E_W_LIMIT), or at half of it
    idx = rng.integers(0, nW, K)
    big = code.w_limit * 10.0 ** rng.uniform(1e-9, np.log10(1e308 / code.w_limit), K)
    big[: K // 5] = 0.5 * code.w_limit
    b["W"][np.arange(K), idx] = rng.choice([-1, 1], K) * big
    out["huge W"] = b
    b = base(K // 2)  # huge finite rates and forces
    b["dq"] *= 10.0 ** rng.uniform(2, 308, (K // 2, 1))
    b["fe"] *= 10.0 ** rng.uniform(0, 300, (K // 2, 1))
    out["huge dq, fe"] = b
    b = base(1000)  # dt outside the range: _step_update returns E_DT
    b["dt"] = rng.choice([0.0, -1e-3, code.options.dt_min / 3, code.options.dt_max * 2, np.nan], 1000)
    out["bad dt"] = b
    return out


def _law(code, b):
    """The law's outputs in CasADi's virtual machine (no compiled code), columns = states."""
    k = b["t"].shape[0]
    args = {"t": b["t"][None, :], "q": b["q"].T, "dq": b["dq"].T, "fe": b["fe"].T, "e": b["e"].T, "W": b["W"].T,
            "origin": b["origin"].T}
    for i, nm in enumerate(code.input_names):
        args["in_" + nm] = b["inp"][:, i, :].T
    with np.errstate(all="ignore"):
        res = code.eval_fn.map(k, "serial").call(args)
    return {kk: np.asarray(v) for kk, v in res.items()}


def _expected(code, b, law):
    """(status, ambiguous) per state by the header's rules, computed here."""
    k = b["t"].shape[0]
    m = code.m
    status = np.full(k, -1)
    amb = np.zeros(k, bool)
    vals = [b["t"][:, None], b["q"], b["dq"], b["fe"], b["inp"].reshape(k, -1), b["e"], b["W"], b["origin"]]
    finite = np.all(np.isfinite(np.hstack(vals)), axis=1)
    status[~finite] = STATUS["E_NONFINITE_INPUT"]
    wl = np.any(np.abs(b["W"]) > code.w_limit, axis=1) & (status < 0)
    status[wl] = STATUS["E_W_LIMIT"]
    lo = np.maximum(law["lower"], -law["k_c"])
    hi = np.minimum(law["upper"], law["k_c"])
    x, xr, tau = law["x"], law["x_r"], law["tau"]
    empty = np.any(~(lo < hi), axis=0) & (status < 0)
    status[empty] = STATUS["E_BOUND"]
    inside = np.all((lo < x) & (x < hi) & (lo < xr) & (xr < hi), axis=0)
    status[~inside & (status < 0)] = STATUS["E_OUTSIDE"]
    with np.errstate(all="ignore"):
        margin = np.min(np.minimum.reduce([x - lo, hi - x, xr - lo, hi - xr]) / np.maximum(hi - lo, 1e-300), axis=0)
    amb |= (status < 0) & (np.abs(margin) < 1e-12)
    nf = np.any(~np.isfinite(tau), axis=0)
    status[nf & (status < 0)] = STATUS["E_NONFINITE_OUTPUT"]
    with np.errstate(all="ignore"):
        mag = np.max(np.abs(tau), axis=0)
    lim = np.any(np.abs(tau) > codegen.TAU_LIMIT, axis=0)
    status[lim & (status < 0)] = STATUS["E_TAU_LIMIT"]
    amb |= (np.abs(mag / codegen.TAU_LIMIT - 1) < 1e-9) | ((mag > 1e300) & np.isfinite(mag))
    u = law["u"]
    with np.errstate(all="ignore"):
        amb |= np.any(np.abs(u) > 1e300, axis=0) & (status < 0) | (nf & ~np.all(np.isnan(tau) | np.isinf(tau), axis=0))
    status[status < 0] = STATUS["OK"]
    del m
    return status, amb


def test_status_contract_on_1e5_fuzzed_states(fuzz_build, tmp_path, capsys):
    """>= 10^5 states: no NaN/inf output, _step, _step_update and _eval agree (E_DT aside), and each status
    is the documented one (independently computed) on every unambiguous state."""
    res = fuzz_build
    code = res.code
    rng = np.random.default_rng(20240509)
    classes = _states(code, rng)
    rows, where = [], []
    for name, b in classes.items():
        k = b["t"].shape[0]
        rows.append(np.hstack([b["mode"][:, None], b["t"][:, None], b["dt"][:, None], b["q"], b["dq"], b["fe"],
                               b["inp"].reshape(k, -1), b["e"], b["W"], b["origin"]]))
        where += [name] * k
    R = np.vstack(rows)
    n, m = code.n, code.m
    assert R.shape[0] >= 100_000
    (tmp_path / "in.bin").write_bytes(np.ascontiguousarray(R, float).tobytes())
    subprocess.run([str(res.out_dir / "fuzz"), str(tmp_path / "in.bin"), str(tmp_path / "out.bin")], check=True,
                   timeout=120)
    out = np.fromfile(tmp_path / "out.bin").reshape(R.shape[0], 8 + 2 * n + m)
    where = np.array(where)
    st1, st2, st3 = out[:, 0].astype(int), out[:, 1].astype(int), out[:, 2].astype(int)
    bad = out[:, 3:6] != 1
    # a state given with NaN/inf (e or W) stays as given when the update refuses it: only that is allowed
    state_in_bad = ~np.all(np.isfinite(R[:, 3 + 2 * n + m + len(code.input_names) * m:-2]), axis=1)
    bad[:, 1] &= ~state_in_bad
    assert not bad.any(), ("a NaN/inf output", np.unique(where[bad.any(axis=1)]), np.argwhere(bad)[:5])
    bad_dt = where == "bad dt"
    assert np.all(st2[bad_dt] == STATUS["E_DT"])
    assert np.array_equal(st1[~bad_dt], st2[~bad_dt]) and np.array_equal(st1, st3), "step/step_update/eval differ"
    ok = np.isin(st1, [STATUS["OK"], STATUS["SATURATED"]])
    tau1, tau2 = out[:, 8:8 + n], out[:, 8 + n:8 + 2 * n]
    assert np.all(tau1[~ok] == 0) and np.all(tau2[~ok & ~bad_dt] == 0)
    both = ok & ~bad_dt
    assert np.allclose(tau1[both], tau2[both], rtol=1e-12, atol=0)
    report, n_amb, n_wrong = [], 0, 0
    start = 0
    inv = {v: k for k, v in STATUS.items()}
    for name, b in classes.items():
        k = b["t"].shape[0]
        sl = slice(start, start + k)
        start += k
        bb = dict(b)
        if name == "z1=0":  # the driver set x_d := x, e[:m] = 0
            bb["inp"] = b["inp"].copy()
            bb["inp"][:, 0] = out[sl, 8 + 2 * n:8 + 2 * n + m]
            bb["e"] = b["e"].copy()
            bb["e"][:, :m] = 0.0
        want, amb = _expected(code, bb, _law(code, bb))
        got = st1[sl]
        wrong = (got != want) & ~amb
        n_amb += int(amb.sum())
        n_wrong += int(wrong.sum())
        counts = {inv[s]: int(c) for s, c in zip(*np.unique(got, return_counts=True))}
        report.append(f"{name:12s} {k:6d} states  {counts}  ambiguous {int(amb.sum())}")
        if name == "nonfinite":
            assert np.all(got == STATUS["E_NONFINITE_INPUT"])
        if name == "k_c<=0":
            assert np.all(got == STATUS["E_BOUND"])
        if name == "outside":
            assert np.all(got == STATUS["E_OUTSIDE"])
        if name == "huge W":
            assert np.sum(got == STATUS["E_W_LIMIT"]) >= 0.8 * k
        assert not wrong.any(), (name, got[wrong][:5], want[wrong][:5])
    with capsys.disabled():
        print("\n" + "\n".join(report) + f"\ntotal {R.shape[0]}, ambiguous {n_amb}, wrong {n_wrong}")
    assert n_amb <= 0.01 * R.shape[0]
