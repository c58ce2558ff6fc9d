"""Claims on Table II (RMS errors): an unreadable entry, and the text's comparisons against the table."""
from __future__ import annotations

from fxtsym import claim
from fxtsym.verify import Context, Result
from fxtsym_fxttviblf.claims._helpers import not_applicable


TABLE2 = {"IBLF": (3.74e-2, 4.68e-2), "TVIBLF": (3.73e-2, 4.69e-2), "FxTTVIBLF": (3.2e-3, 8.63e-4),
          "IBLF+NN": (2.56e-2, None), "TVIBLF+NN": (2.56e-2, 2.74e-2), "FxTTVIBLF+NN": (6.10e-4, 7.71e-4)}
TABLE2_TYPO_READINGS = (2.73e-2, 2.59e-2)


@claim("table2.typo", section="Table II", summary="unreadable entry",
       printed="2.73.59e-2",
       latex=r"$2.73.59\times 10^{-2}$")
def check_table2_typo(printed, ctx: Context) -> Result:
    """Table II's entry ``2.73.59 x 10^-2`` (IBLF+NN, joint 2).

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    return Result("unchecked", "typo", note="'2.73.59' is not a number; plausible readings 2.73e-2 (next to "
                  "TVIBLF+NN's 2.74e-2) or 2.59e-2; the text's comparisons hold for both (table2.text). "
                  "Also: the \\label{table1} sits on this (second) table, whose caption is the RMSE table; "
                  "the parameter table has no label")


@claim("table2.text", section="IV-B / Table II", summary="the text's comparisons agree with Table II",
       printed=TABLE2,
       latex=r"It is clear that the tracking performance of IBLF and TVIBLF is similar. The tracking error is smaller when we apply NNs and integrate fixed-time techniques into the control design.")
def check_table2_text(printed, ctx: Context) -> Result:
    """The text's reading of Table II: IBLF ~ TVIBLF; NNs reduce the error; the fixed-time terms reduce it most.

    Parameters
    ----------
    printed : object
        The claim's printed transcription, or a planted error in its place.
    ctx : fxtsym.verify.Context
        Sample count and seeded generator.

    Returns
    -------
    fxtsym.verify.Result
    """
    res = []
    for reading in TABLE2_TYPO_READINGS:
        t = {k: list(v) for k, v in printed.items()}
        t["IBLF+NN"][1] = reading
        similar = all(abs(t["IBLF"][j] - t["TVIBLF"][j]) / t["IBLF"][j] < 0.05
                      and abs(t["IBLF+NN"][j] - t["TVIBLF+NN"][j]) / t["TVIBLF+NN"][j] < 0.1 for j in range(2))
        nn = all(t[c + "+NN"][j] < t[c][j] for c in ("IBLF", "TVIBLF", "FxTTVIBLF") for j in range(2))
        fxt = all(t["FxTTVIBLF" + s][j] < min(t["IBLF" + s][j], t["TVIBLF" + s][j]) for s in ("", "+NN")
                  for j in range(2))
        res.append((similar, nn, fxt))
    ok = all(all(r) for r in res)
    return Result("pass" if ok else "fail", "comparison of the printed RMSE values (both readings of the typo)",
                  note=f"(IBLF ~ TVIBLF, NN smaller, FxT smallest) = {res[0]} / {res[1]} for the two readings; "
                       "rows are labelled 'Joint' but the tracked variables are Cartesian axes x_1, x_2")


not_applicable("values printed in Table II (a typo and the text's numbers)",
               'table2.typo', 'table2.text')
