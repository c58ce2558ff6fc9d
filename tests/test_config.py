"""Scenario settings (fxtsym.config): Table I defaults and validation up front."""
import math

import pytest

from fxtsym import config


def test_table1_defaults():
    s = config.paper_scenario()
    g = s.gains
    assert g.p_c == 3 and g.q_c == pytest.approx(99 / 101)
    assert g.k1 == (5.0, 22.0) and g.k2 == (100.0, 2000.0) and g.k3 == (200.0, 3000.0)
    assert s.nn.nodes == 8 and s.nn.width == 40 and s.admittance.a == (1.0, 2.0)
    assert s.sim.q0 == (0.5236, 2.0944)
    assert config.odd_ratio(g.q_c) == config.Fraction(99, 101)


def test_all_violations_listed_at_once():
    with pytest.raises(config.ConfigError) as e:
        config.Gains(p_c=1.0, q_c=1.5, k1=(0.4, 5.0), k2=(-1.0, 2.0), k4=0.0)
    msg = str(e.value)
    for part in ("p_c must be > 1", "q_c must be in (0, 1)", "k1 - I/2", "k2 must be positive", "k4 must be > 0"):
        assert part in msg
    assert len(e.value.problems) == 5


def test_odd_ratio_required_where_lemmas_3_6_need_it():
    g = config.Gains(q_c=0.5)
    assert any("ratio of odd integers" in p for p in g.problems(require_odd_ratio=True))
    assert not config.Gains().problems(require_odd_ratio=True)


def test_toml_overrides_and_rejects_unknown_keys(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('[gains]\nq_c = "97/99"\nk1 = [6, 23]\n[sim]\nt_final = 5.0\n')
    s = config.load(p)
    assert s.gains.q_c == pytest.approx(97 / 99) and s.gains.k1 == (6.0, 23.0) and s.sim.t_final == 5.0
    p.write_text("[gains]\nkappa = 3\n[foo]\nx = 1\n")
    with pytest.raises(config.ConfigError) as e:
        config.load(p)
    assert "unknown keys ['kappa']" in str(e.value) and "'foo'" in str(e.value)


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


def test_non_diagonal_gain_matrix_is_refused():
    with pytest.raises(config.ConfigError, match="k2 must be a diagonal matrix"):
        config.Gains(k2=[[100.0, 5.0], [5.0, 2000.0]])
    assert config.Gains(k2=[[100.0, 0.0], [0.0, 2000.0]]).k2 == (100.0, 2000.0)
