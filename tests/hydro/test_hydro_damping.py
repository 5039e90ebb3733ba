"""Damping identification: the paper's Tables 4-5 fitted to Table 6, fit statistics, bad CSVs, figures."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from auvkit.errors import ConfigError
from auvkit.hydro import (
    DOFS,
    NonDissipativeWarning,
    fit_damping,
    fit_damping_csv,
    fit_paper_tables,
    load_damping_csv,
    plot_damping_fits,
)


@pytest.fixture(scope="module")
def fits():
    return fit_paper_tables()


def test_paper_table6_both_terms(fits):
    # Table 6: D11 = 32.1 u^2 + 0.013 |u|, D44 (pitch) = 0.531 q^2 + 0.373 |q|,
    # D55 (yaw) = 0.345 r^2 + 0.125 |r|
    assert list(fits) == list(DOFS)
    assert fits["surge"].a == pytest.approx(32.10, abs=0.005)
    assert fits["surge"].b == pytest.approx(0.013, abs=0.0005)
    assert fits["sway"].a == pytest.approx(56.3, abs=0.05)
    assert fits["heave"].a == pytest.approx(73.6, abs=0.05)
    assert fits["pitch"].a == pytest.approx(0.531, abs=0.0005)
    assert fits["pitch"].b == pytest.approx(0.373, abs=0.0005)
    assert fits["yaw"].a == pytest.approx(0.345, abs=0.0005)
    assert fits["yaw"].b == pytest.approx(0.125, abs=0.0005)


def test_paper_table6_quadratic_only_sway_heave():
    # Table 6 gives sway and heave as pure quadratics: D22 = 56.32 v^2, D33 = 73.58 w^2
    q = fit_paper_tables(terms="quadratic")
    assert q["sway"].a == pytest.approx(56.32, abs=0.005)
    assert q["heave"].a == pytest.approx(73.58, abs=0.005)
    assert q["sway"].b == 0.0 and q["heave"].b == 0.0


def test_roll_fit_left_out_by_table6(fits):
    roll = fits["roll"]
    # the roll row of Table 5 is fitted like the others: dissipative, near-perfect fit
    assert roll.dissipative
    assert roll.a == pytest.approx(0.2931, abs=5e-4)
    assert roll.b == pytest.approx(0.0938, abs=5e-4)
    assert roll.r2 > 0.99999
    assert np.max(np.abs(roll.residuals)) < 1e-3


def test_fit_statistics_match_definitions(fits):
    f = fits["surge"]
    r = f.force - (f.a * f.velocity * np.abs(f.velocity) + f.b * f.velocity)
    assert f.rms == pytest.approx(np.sqrt(np.mean(r**2)), rel=1e-12)
    ss_tot = np.sum((f.force - f.force.mean()) ** 2)
    assert f.r2 == pytest.approx(1 - np.sum(r**2) / ss_tot, rel=1e-12)
    X = np.column_stack([f.velocity * np.abs(f.velocity), f.velocity])
    cov = np.sum(r**2) / (len(r) - 2) * np.linalg.inv(X.T @ X)
    np.testing.assert_allclose(f.stderr, np.sqrt(np.diag(cov)), rtol=1e-10)


def test_exact_synthetic_recovery_and_symmetric_velocities():
    v = np.linspace(-1.0, 1.0, 11)
    f = 3.0 * v * np.abs(v) + 0.5 * v
    fit = fit_damping(v, f, dof="surge")
    assert fit.a == pytest.approx(3.0, abs=1e-12)
    assert fit.b == pytest.approx(0.5, abs=1e-12)
    assert fit.rms < 1e-12 and fit.r2 == pytest.approx(1.0)


def test_non_dissipative_free_fit_warns_and_nonneg_fixes():
    v = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    f = 10.0 * v**2 - 0.3 * v  # a negative linear term: energy injected at low speed
    with pytest.warns(NonDissipativeWarning, match="not dissipative"):
        free = fit_damping(v, f, dof="sway")
    assert free.b < 0 and not free.dissipative and free.warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        con = fit_damping(v, f, dof="sway", nonneg=True)
    assert con.a > 0 and con.b == 0.0 and con.dissipative
    assert np.isnan(con.stderr[1]) and np.isfinite(con.stderr[0])
    assert con.rms > free.rms  # the constraint costs accuracy


def test_linear_only_terms():
    v = np.array([0.1, 0.2, 0.3])
    fit = fit_damping(v, 2.0 * v, terms="linear")
    assert fit.a == 0.0 and fit.b == pytest.approx(2.0)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "no header"),
        ("speed,surge\n0.1,1\n", "no 'velocity' column"),
        ("velocity,surgee\n0.1,1\n0.2,2\n0.3,3\n", "unknown column"),
        ("velocity,surge\n", "no samples"),
        ("velocity,surge\n0.1,1\n0.2,abc\n0.3,3\n", r":3: column 'surge': 'abc' is not a number"),
        ("velocity,surge\n0.1,1\n0.2\n", ":3: 1 values"),
        ("velocity,surge\n0.1,nan\n0.2,1\n0.3,2\n", "not finite"),
        ("velocity,surge,surge\n0.1,1,1\n", "repeated"),
    ],
)
def test_bad_csv_one_line_error(tmp_path, text, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(ConfigError, match=match) as exc:
        fit_damping_csv(p)
    assert "\n" not in str(exc.value) and str(p) in str(exc.value)


def test_too_few_samples_and_missing_file(tmp_path):
    p = tmp_path / "two.csv"
    p.write_text("velocity,surge\n0.1,1\n0.2,4\n")
    with pytest.raises(ConfigError, match="need >= 3"):
        fit_damping_csv(p)
    with pytest.raises(ConfigError, match="no such damping CSV"):
        load_damping_csv(tmp_path / "missing.csv")


def test_figures_are_png(tmp_path, fits):
    lin, ang = plot_damping_fits(fits, tmp_path / "fig4.png", tmp_path / "fig5.png")
    for p in (lin, ang):
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*.tmp"))
