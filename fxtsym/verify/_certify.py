"""Certificates of a verifier run (``fxtsym verify --certify``): each claim's spec handed to
:func:`fxtsym.certify.certify_claim` within a shared wall-time budget."""
from __future__ import annotations

import time
from typing import Callable, Mapping

__all__ = ["certify_results"]


def _needs_check(spec) -> bool:
    """No branch-and-bound spec (none, or not-applicable): only a symbolic check can certify the claim."""
    from fxtsym.certify import NotApplicable

    if spec is None:
        return True
    try:
        return isinstance(spec(None), NotApplicable)
    except Exception:  # a real spec needs the printed object
        return False


def _symbolic_check(claim):
    """The claim's own check at the smallest sample count, kept only if it proves symbolically."""
    from fxtsym.verify._claim import Context

    try:
        r = claim.run(Context(10, 0))
    except Exception:  # a check that cannot run at 10 samples proves nothing here
        return None
    return r if r.status == "pass" and r.method.startswith("symbolic") else None


def _certify(claim, result, spec, seconds: float) -> dict:
    """:func:`fxtsym.certify.certify_claim`, with a problem it cannot handle reported on the claim.

    A plugin's spec is the plugin's code: a :class:`fxtsym.certify.Problem` that breaks branch and bound
    (a plain ``int`` scale, a symbol outside its domain) is reported as this claim's not-applicable
    certificate, naming the exception, instead of ending the whole run as an internal error.
    """
    from fxtsym.certify import certify_claim

    t0 = time.perf_counter()
    try:
        return certify_claim(claim, result, spec, seconds=seconds)
    except Exception as exc:  # noqa: BLE001 -- one claim's broken problem is its certificate, not the run's end
        return {"status": "not-applicable", "method": "none", "domain": None, "boxes": 0, "max_depth": 0,
                "proven_fraction": None, "counterexample": None, "seconds": round(time.perf_counter() - t0, 3),
                "note": f"certification raised {type(exc).__name__}: {exc} (check the claim's @certificate "
                        f"spec)", "unproven": []}


def certify_results(results, specs: Mapping, *, budget: float = 480.0, progress: Callable | None = None) -> dict:
    """Certify every claim of a run, sharing ``budget`` seconds among those with a domain.

    Each claim with a spec gets the remaining budget divided by the number of such claims left, so a
    claim proven quickly leaves its share to the next; what is left at the end goes to the partial ones,
    run again with the larger share. A budget that runs out gives ``partial``.

    Parameters
    ----------
    results : list of tuple
        ``(claim, result, seconds)`` (:func:`fxtsym.verify.run`; ``result`` may be ``None``).
    specs : mapping
        ``claim id -> spec(printed)`` (:func:`fxtsym.claims.certificate_specs`).
    budget : float, optional
        Seconds for all the branch and bound together.
    progress : callable, optional
        Called as ``progress(claim, certificate)`` after each claim.

    Returns
    -------
    dict
        ``claim id -> certificate`` (:func:`fxtsym.certify.certify_claim`).

    Raises
    ------
    ValueError
        If ``budget`` is not positive.
    """
    if not budget > 0:
        raise ValueError(f"budget must be > 0 seconds, got {budget!r}")
    t0 = time.perf_counter()
    out, given = {}, {}
    # the budget is shared among the claims that run branch and bound (not the not-applicable ones)
    todo = [c.id for c, _, _ in results if c.id in specs and not _needs_check(specs[c.id])]
    for c, r, _ in results:
        spec = specs.get(c.id)
        share = 1.0
        if c.id in todo:
            left = max(budget - (time.perf_counter() - t0), 0.0)
            share = max(left / len(todo), 0.5)
            todo.remove(c.id)
        if r is None and _needs_check(spec):
            r = _symbolic_check(c)  # certification alone: a check that proves symbolically is still kept
        out[c.id] = _certify(c, r, spec, share)
        if progress and out[c.id]["status"] != "partial":  # partial ones are reported after the second pass
            progress(c, out[c.id])
        given[c.id] = (r, share)
    # second pass: the time the quick claims left goes to the partial ones, each run again with a larger share
    # (a rerun starts afresh: it is worth it only with clearly more time than the first share)
    again = [c for c, _, _ in results if out.get(c.id, {}).get("status") == "partial" and c.id in given]
    again.sort(key=lambda c: -(out[c.id]["proven_fraction"] or 0.0))
    for i, c in enumerate(again):
        left = budget - (time.perf_counter() - t0)
        r, first = given[c.id]
        more = left / (len(again) - i)
        if more > 1.5 * first:
            cert = _certify(c, r, specs[c.id], more)
            if cert["status"] != "partial" or (cert["proven_fraction"] or 0) >= (out[c.id]["proven_fraction"] or 0):
                cert["seconds"] = round(cert["seconds"] + out[c.id]["seconds"], 3)
                out[c.id] = cert
        if progress:
            progress(c, out[c.id])
    return out
