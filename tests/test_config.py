"""The settings model (fxtsym.config): Table I defaults, one table per dataclass, every problem at once."""
import dataclasses
import math
import tomllib
from fractions import Fraction
from importlib import resources

import pytest

from fxtsym import config


def test_table1_defaults():
    s = config.paper_scenario()
    g = s.gains
    assert g.p_c == 3 and g.q_c == pytest.approx(99 / 101)
    assert g.k1 == (5.0, 22.0) and g.k2 == (100.0, 2000.0) and g.k3 == (200.0, 3000.0)
    assert s.nn.nodes == 8 and s.nn.width == 40 and s.admittance.a == (1.0, 2.0)
    assert s.sim.q0 == (0.5236, 2.0944)
    assert s.plant.masses == (1.5, 1.0) and s.plant.lengths == (0.3, 0.3)
    assert config.odd_ratio(g.q_c) == Fraction(99, 101)


def test_paper_scenario_is_the_shipped_paper_toml():
    """paper_scenario() reads fxtsym/data/paper.toml: every value of the file is the scenario's."""
    data = tomllib.loads(resources.files("fxtsym").joinpath("data", "paper.toml").read_text())
    s = config.paper_scenario()
    assert set(data) == set(config.TABLES)  # the shipped file has every table
    for table, values in data.items():
        obj = getattr(s, table)
        for key, v in values.items():
            got = getattr(obj, key)
            want = config.parse_number(v)
            if isinstance(want, list):
                assert tuple(got) == pytest.approx(tuple(want)), f"[{table}] {key}"
            else:
                assert got == (pytest.approx(want) if isinstance(want, float) else want), f"[{table}] {key}"
    # and the dataclass defaults agree with it (so Scenario() is Table I too)
    assert s == config.Scenario()


def test_every_table_is_a_frozen_dataclass_with_a_docstring_per_field():
    import ast
    import inspect
    import textwrap

    for name, cls in config.TABLES.items():
        assert dataclasses.is_dataclass(cls) and cls.__dataclass_params__.frozen, name
        body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body
        documented = {a.target.id for a, b in zip(body, body[1:])
                      if isinstance(a, ast.AnnAssign) and isinstance(b, ast.Expr)
                      and isinstance(b.value, ast.Constant) and isinstance(b.value.value, str)}
        missing = {f.name for f in dataclasses.fields(cls)} - documented
        assert not missing, f"[{name}] fields without a docstring: {sorted(missing)}"


def test_all_violations_listed_at_once():
    with pytest.raises(config.ConfigError) as e:
        config.Gains(p_c=1.0, q_c=1.5, k1=(0.4, 5.0), k2=(-1.0, 2.0), k4=0.0)
    msg = str(e.value)
    for part in ("p_c must be > 1", "q_c must be in (0, 1)", "k1 - I/2", "k2 must be positive", "k4 must be > 0"):
        assert part in msg
    assert len(e.value.problems) == 5


def test_problems_of_every_table_listed_at_once_naming_the_toml_path(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[plant]\nmasses = [1.0, 1.0]\nlengths = [0.3, -0.2]\n'
                 '[gains]\nk4 = -1\n[controller]\neps = -1.0\nnn_law = "magic"\n'
                 '[bounds]\nv = 2.0\n[readings]\nomega = "guess"\n[sim]\ndt = 0\n')
    with pytest.raises(config.ConfigError) as e:
        config.load(p)
    probs = e.value.problems
    for part in ("[plant] lengths[1] must be finite and > 0", "[gains] k4 must be > 0", "[controller] eps",
                 "[controller] nn_law", "[bounds] v must be in (0, 1]", "[readings] omega", "[sim] dt"):
        assert any(part in m for m in probs), (part, probs)
    assert all(str(p) in m for m in probs)  # each names the file


def test_odd_ratio_required_where_lemmas_3_6_need_it():
    with pytest.raises(config.ConfigError, match=r"\[gains\] q_c must be a ratio of odd integers"):
        config.Gains(q_c=0.75)  # 3/4: even denominator (the laws and Lemmas 3, 6 need an odd ratio)
    assert not config.Gains().problems(require_odd_ratio=True)


def test_toml_overrides_and_rejects_unknown_keys(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[gains]\nq_c = "97/99"\nk1 = [6, 23]\n[sim]\nt_final = 5.0\n[bounds]\nW_bar = 2.0\n')
    s = config.load(p)
    assert s.gains.q_c == pytest.approx(97 / 99) and s.gains.k1 == (6.0, 23.0) and s.sim.t_final == 5.0
    assert s.bounds.W_bar == 2.0  # [bounds] is a table of every scenario file
    p.write_text("[gains]\nkappa = 3\nk4 = -1.0\n[foo]\nx = 1\n")
    with pytest.raises(config.ConfigError) as e:
        config.load(p)
    assert "unknown keys ['kappa']" in str(e.value) and "'foo'" in str(e.value)
    assert "[gains] k4 must be > 0" in str(e.value)  # the known keys of the same table are still checked


def test_top_level_arm_keys_point_to_the_plant_table(tmp_path):
    p = tmp_path / "old.toml"
    p.write_text("masses = [1.5, 1.0]\n")
    with pytest.raises(config.ConfigError, match=r"belongs in \[plant\]"):
        config.load(p)


def test_missing_or_broken_config_file(tmp_path):
    with pytest.raises(config.ConfigError, match="does not exist"):
        config.load(tmp_path / "nope.toml")
    (tmp_path / "bad.toml").write_text("[gains\n")
    with pytest.raises(config.ConfigError, match="not valid TOML"):
        config.load(tmp_path / "bad.toml")


def test_constraints_as_printed():
    c = config.paper_scenario().constraints
    t = 1.7
    k1 = c.offset[0] + c.amp[0] * math.cos(c.freq[0] * t + c.phase[0])
    k2 = c.offset[1] + c.amp[1] * math.cos(c.freq[1] * t + c.phase[1])
    assert k1 == pytest.approx(0.48 + 0.1 * math.cos(0.2 * t - math.pi / 3))
    assert k2 == pytest.approx(-0.48 + 0.1 * math.sin(0.2 * t))
    assert not c.asymmetric


def test_non_diagonal_gain_matrix_is_refused():
    with pytest.raises(config.ConfigError, match="k2 must be a diagonal matrix"):
        config.Gains(k2=[[100.0, 5.0], [5.0, 2000.0]])
    assert config.Gains(k2=[[100.0, 0.0], [0.0, 2000.0]]).k2 == (100.0, 2000.0)
    with pytest.raises(config.ConfigError, match=r"k1 - I/2 must be positive definite"):
        config.Gains(k1=[[0.4, 0.0], [0.0, 5.0]])


@pytest.mark.parametrize("plant, msg", [
    (dict(masses=(1.0,), lengths=(0.3,)), "[plant] masses has 1 links; an arm needs n >= 2"),
    (dict(masses=(1.0, 1.0), lengths=(0.3, 0.0)), "[plant] lengths[1] must be finite and > 0"),
    (dict(masses=(1.0, 1.0, 1.0), lengths=(0.3, 0.3)), "[plant] lengths has 2 entries, masses has 3"),
    (dict(masses=(1.0, 1.0, 1.0), lengths=(0.3, 0.3, 0.2), disturbance="paper"), "disturbance='paper'"),
])
def test_bad_arm_refused_naming_the_key(plant, msg):
    with pytest.raises(config.ConfigError) as e:
        config.Plant(**plant)
    assert any(msg in p for p in e.value.problems), e.value.problems


def test_counts_per_axis_and_per_joint_checked_against_the_arm():
    s = config.paper_scenario()
    three = config.Plant(masses=(1.0, 1.0, 1.0), lengths=(0.3, 0.3, 0.2))
    with pytest.raises(config.ConfigError) as e:
        dataclasses.replace(s, plant=three)
    probs = e.value.problems
    assert any(p.startswith("[gains] kappa1 has 2 entries, the task space has m = 3 axes") for p in probs)
    assert any(p.startswith("[admittance] km has 2 entries") for p in probs)
    assert any(p.startswith("[constraints] offset has 2 entries") for p in probs)
    assert any(p.startswith("[sim] q0 has 2 entries, the arm has n = 3 joints") for p in probs)


def test_asymmetric_bounds_must_keep_lower_below_upper_over_the_run():
    s = config.paper_scenario()
    ok = config.Constraints(lower=("-0.3 + 0.05*sin(0.2*t)", "-0.4"), upper=("0.5", "0.3 + 0.05*cos(t)"))
    assert dataclasses.replace(s, constraints=ok).constraints.asymmetric
    # crosses at t = 30 s only (inside the 60-s run): must be refused, naming the time
    bad = config.Constraints(lower=("-0.3", "t/100"), upper=("0.5", "0.3"))
    with pytest.raises(config.ConfigError) as e:
        dataclasses.replace(s, constraints=bad)
    (msg,) = [p for p in e.value.problems if "lower[1]" in p]
    assert "at t = 30 s" in msg and "k_l < k_u" in msg
    # the same bounds are fine for a 20-s run (no crossing before t = 30 s)
    short = dataclasses.replace(s, sim=config.SimSettings(t_final=20.0))
    assert dataclasses.replace(short, constraints=bad).constraints.upper == ("0.5", "0.3")


@pytest.mark.parametrize("text, msg", [("0.3 + y", "symbols ['y']"), ("0.3 +", "not a SymPy expression")])
def test_bound_expression_errors_name_the_key(text, msg):
    with pytest.raises(config.ConfigError) as e:
        config.Constraints(lower=(text, "-0.4"), upper=("0.5", "0.3"))
    assert any(p.startswith("[constraints] lower[0]") and msg in p for p in e.value.problems)


def test_symmetric_bound_must_stay_positive():
    s = config.paper_scenario()
    with pytest.raises(config.ConfigError, match=r"\|offset\[1\]\| = 0.05 must be > \|amp\[1\]\| = 0.1"):
        dataclasses.replace(s, constraints=dataclasses.replace(s.constraints, offset=(0.48, 0.05)))


def test_printed_omega_is_a_reading_of_the_paper_barrier_only():
    s = config.paper_scenario()
    asym = config.Constraints(lower=("-0.4", "-0.4"), upper=("0.5", "0.5"))
    with pytest.raises(config.ConfigError, match="omega='printed'"):
        dataclasses.replace(s, constraints=asym, readings=config.Readings(omega="printed"))


@pytest.mark.parametrize("text", ['__import__("os").system("true")', "__import__(os)", "t.__class__",
                                  "open(t)", "(lambda: 1)()", "t; 1"])
def test_formula_text_cannot_run_code(text):
    """SymPy's parser evaluates Python: a scenario file's formula is limited to numbers, its symbols and
    the listed functions before it is parsed."""
    with pytest.raises(ValueError) as e:
        config.parse_formula(text, {"t": config.T})
    assert repr(text) in str(e.value)
    with pytest.raises(config.ConfigError):
        config.Constraints(lower=(text, "-0.4"), upper=("0.5", "0.3"))


def test_reports_are_written_atomically_with_the_umask_mode(tmp_path):
    """fxtsym._io: a report replaces the old one whole and gets 0666 & ~umask (not mkstemp's 0600)."""
    import os

    from fxtsym._io import write_json, write_text

    p = write_text(tmp_path / "r.md", "old\n")
    mask = os.umask(0o022)
    try:
        write_text(p, "new\n")
        js = write_json(tmp_path / "r.json", {"x": float("nan"), "y": [1.0, float("inf")]})
    finally:
        os.umask(mask)
    assert p.read_text() == "new\n" and (p.stat().st_mode & 0o777) == 0o644
    assert js.read_text().count("null") == 2 and "NaN" not in js.read_text()
    assert sorted(x.name for x in tmp_path.iterdir()) == ["r.json", "r.md"]  # no temporary file left
    with pytest.raises(RuntimeError):
        from fxtsym._io import atomic_path

        with atomic_path(p) as tmp:
            tmp.write_text("half")
            raise RuntimeError("interrupted")
    assert p.read_text() == "new\n" and sorted(x.name for x in tmp_path.iterdir()) == ["r.json", "r.md"]


def test_field_docs_are_shown_by_help():
    """The attribute docstring of each field is part of the class docstring (``help(Gains)``)."""
    from numpydoc.docscrape import ClassDoc

    for name, cls in config.TABLES.items():
        attrs = {p.name for p in ClassDoc(cls)["Attributes"]}
        assert attrs == {f.name for f in dataclasses.fields(cls)}, name
    assert "Fixed-time exponent ``p_c > 1`` (Lemma 1)." in config.Gains.__doc__
