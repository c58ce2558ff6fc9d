"""`fxtsym reproduce`'s runs: a pool writes the reports of a serial run, the solvers' C output goes to
reproduce.log (not to the terminal), a stored Table II search adds no runs, the fd-level capture."""
import ctypes
import json
import os
import re
import sys

import pytest

from fxtsym import sim
from fxtsym._io import captured_output
from fxtsym.cli import main
from fxtsym.reproduction import reproduce

PLANTED = "Function F (0xdeadbeef) planted by the test"
#: a stored search's best setting (what table2_search.json holds; the numbers are made up, as the labels say)
SEARCH = {"best": {"params": {"nn.gamma": 1000.0}, "rmse": {"fxt": [0.00123, 0.000456]}}}


def _normalised(d):
    """The reports without the wall and build times (which differ between any two runs)."""
    md = re.sub(r"all runs took [0-9.]+ s wall \([^)]*\)", "", (d / "reproduction.md").read_text())
    md = re.sub(r"\| [0-9.e+-]+ \|\n", "|\n", md)  # the wall column of the default runs
    js = json.loads((d / "reproduce.json").read_text())
    for s in js["runs"].values():
        s.pop("wall_s"), s.pop("build_s")
    return (d / "table2.md").read_text(), md, js


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """A serial reproduce whose runs print from C (as CasADi does), with the terminal's output caught."""
    d = tmp_path_factory.mktemp("serial")
    real = sim.simulate
    libc = ctypes.CDLL(None)

    def noisy(*a, **kw):
        libc.printf(f"{PLANTED}\n".encode())  # C stdio, buffered: reaches the file only when flushed
        os.write(2, b"At t = 0.1, mxstep steps taken before reaching tout.\n")
        return real(*a, **kw)

    sim.simulate = noisy
    streams = sys.stdout, sys.stderr
    try:
        with captured_output() as term:  # the terminal: descriptors 1 and 2, Python's streams on them as in a shell
            sys.stdout, sys.stderr = (open(fd, "w", buffering=1, closefd=False) for fd in (1, 2))
            try:
                reproduce.reproduce(d, t_final=0.05, variants=False, progress=False, workers=1, search=SEARCH)
            finally:
                sys.stdout.flush(), sys.stderr.flush()
                sys.stdout, sys.stderr = streams
    finally:
        sim.simulate = real
    return d, term.text


def test_a_pool_writes_the_reports_of_a_serial_run(serial, tmp_path):
    d, _ = serial
    reproduce.reproduce(tmp_path, t_final=0.05, variants=False, progress=False, workers=2, search=SEARCH)
    assert _normalised(tmp_path) == _normalised(d)
    log = (tmp_path / "reproduce.log").read_text()
    pids = set(re.findall(r", pid (\d+), ", log))
    assert str(os.getpid()) in pids and len(pids) == 2  # this process and one worker ran runs
    assert set(re.findall(r", pid (\d+), ", (d / "reproduce.log").read_text())) == {str(os.getpid())}


def test_the_solvers_c_output_goes_to_the_log_and_one_line_to_the_terminal(serial):
    d, term = serial
    assert PLANTED not in term and "mxstep" not in term
    log = (d / "reproduce.log").read_text()
    assert log.count(PLANTED) == 6 and log.count("mxstep steps taken") == 6  # one per run, each under its run
    assert re.search(r"## \[3/6\] fxt \(fxt\): at \+[0-9.]+ s, [0-9.]+ s, CPU [0-9.]+ s, pid \d+, 2 lines\n" + re.escape(PLANTED),
                     log)
    assert term.strip().splitlines() == [f"fxtsym: CasADi/SUNDIALS printed 12 lines during 6 runs (solver "
                                         f"diagnostics, kept in full): {d / 'reproduce.log'}"]
    names = {f["name"] for f in json.loads((d / "reproduce.manifest.json").read_text())["files"]}
    assert "reproduce.log" in names  # committed with the other reports


def test_a_stored_search_is_shown_as_stored_and_adds_no_runs(serial):
    d, _ = serial
    log = (d / "reproduce.log").read_text()
    assert "search best" not in log and "[6/6]" in log
    table = (d / "table2.md").read_text()
    assert "not run by this reproduce" in table
    row = next(ln for ln in table.splitlines() if ln.startswith("| FxTTVIBLF | 1 |"))
    assert row.rstrip().endswith("| 0.00123 | 0.384 |")  # the stored RMSE and its ratio to the paper's 0.0032
    js = json.loads((d / "reproduce.json").read_text())["search_best"]
    assert js["source"] == "stored by the search (not run here)" and js["runs"] == {"fxt": {"rmse": [0.00123, 0.000456]}}


def test_search_best_without_a_search_is_refused_before_any_run(tmp_path, capsys):
    assert main(["reproduce", "--search-best", "--out", str(tmp_path / "o"), "--t-final", "0.05"]) == 2
    assert "--search-best needs a Table II search" in capsys.readouterr().err
    assert not (tmp_path / "o" / "reproduce.json").exists()


def test_captured_output_catches_c_stdio_and_raw_descriptor_writes(capfd):
    libc = ctypes.CDLL(None)
    with captured_output() as c:
        libc.printf(b"from printf\n")
        os.write(1, b"fd 1\n")
        os.write(2, b"fd 2\n")
    os.write(2, b"after\n")
    assert sorted(c.lines) == ["fd 1", "fd 2", "from printf"]  # printf's buffer is flushed at the block's end
    out, err = capfd.readouterr()
    assert "from printf" not in out and "fd 1" not in out and "fd 2" not in err and err == "after\n"



def test_captured_output_sends_python_warnings_to_the_terminal_and_shows_what_it_caught_on_an_error(capfd):
    """A warning names something a person can change: it is not buried in the solver log. A block that fails
    writes no log, so what it caught is shown; a Ctrl-C drops it (one line is all an interrupt prints)."""
    import warnings

    with captured_output() as c, warnings.catch_warnings():
        warnings.simplefilter("always")
        os.write(2, b"solver dump\n")
        warnings.warn("lower --t-final")
    assert c.lines == ["solver dump"]
    _, err = capfd.readouterr()
    assert "lower --t-final" in err and "solver dump" not in err
    with pytest.raises(RuntimeError), captured_output():
        os.write(1, b"mxstep at t = 0.3\n")
        raise RuntimeError("the run failed")
    assert "mxstep at t = 0.3" in capfd.readouterr().err
    with pytest.raises(KeyboardInterrupt), captured_output():
        os.write(1, b"dump before ctrl-c\n")
        raise KeyboardInterrupt
    out, err = capfd.readouterr()
    assert "dump before ctrl-c" not in out + err

def test_the_cvodes_tolerance_verdict_follows_whether_the_eps_effect_moves_with_the_tolerance():
    """The verdict on the regularisation's effect: resolved iff it is the same at both tolerances."""
    from fxtsym.reproduction._report import EPS_ROWS, _cvodes_md
    from fxtsym.reproduction._runs import Digest

    def d(r1):
        return Digest(10, {"rmse": [r1, 1.0]}, None, 0.1, 1.0)

    def text(eps0, eps4, eps0_tight, eps4_tight):
        alt = {EPS_ROWS[0]: ("fxt", "", d(eps0), None), EPS_ROWS[1]: ("fxt", "", d(eps4), None)}
        tol = {EPS_ROWS[0]: (d(eps0_tight), None), EPS_ROWS[1]: (d(eps4_tight), None)}
        return "\n".join(_cvodes_md(alt, tol))

    same = text(1.0, 1.0 + 3e-9, 1.0 + 2e-8, 1.0 + 2e-8 + 3e-9)  # both runs shift, their difference stays
    assert "so it is resolved" in same and "| 2e-08 |" in same
    moved = text(1.0, 1.0 + 3e-9, 1.0 + 2e-8, 1.0 + 2e-8 + 1e-10)
    assert "not resolved" in moved
