"""The bounded Levenberg–Marquardt solver reaches the minimum SciPy's solvers reach."""

import itertools
import math

import numpy as np
import pytest
from scipy.optimize import least_squares, lsq_linear

from toeid.vibration.damping import coulomb_decay, fit_coulomb_viscous
from toeid.vibration.dampmodel import TERMS, half_cycle_map, select_damping_model
from toeid.vibration.decay import damped_cosine, fit_free_decay
from toeid.vibration.lsq import solve_least_squares

WN, ZETA = 60.3324, 0.0181


def _scipy(fun, x0, lower, upper, jac="2-point"):
    """SciPy's trust-region reflective solver, run to its tightest tolerances."""
    return least_squares(
        fun, x0, jac=jac, bounds=(lower, upper), x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15
    )


def test_unbounded_linear_problem_gives_the_normal_equations_solution():
    rng = np.random.default_rng(1)
    a = rng.normal(size=(50, 4)) * [1.0, 10.0, 0.1, 1e3]
    b = rng.normal(size=50)
    res = solve_least_squares(lambda x: a @ x - b, np.zeros(4), jac=lambda x: a)
    exact = np.linalg.lstsq(a, b, rcond=None)[0]
    np.testing.assert_allclose(res.x, exact, rtol=1e-8)
    assert res.status in (1, 2, 3)


def test_box_constrained_linear_problem_matches_lsq_linear_with_bounds_active():
    rng = np.random.default_rng(2)
    a = rng.normal(size=(40, 5))
    b = a @ np.array([1.0, -2.0, 0.5, 3.0, -0.2]) + 0.1 * rng.normal(size=40)
    lower = np.array([0.0, -1.0, 0.0, -np.inf, 0.0])
    upper = np.array([2.0, 1.0, np.inf, 2.0, np.inf])
    ref = lsq_linear(a, b, bounds=(lower, upper), tol=1e-14)
    res = solve_least_squares(
        lambda x: a @ x - b, np.full(5, 0.5), jac=lambda x: a, bounds=(lower, upper)
    )
    # The 2nd, 4th and 5th parameters want to leave the box: they sit on its bounds.
    assert res.x[1] == -1.0 and res.x[3] == 2.0 and res.x[4] == 0.0
    np.testing.assert_allclose(res.x, ref.x, atol=1e-8)
    assert res.cost == pytest.approx(ref.cost, rel=1e-10)


def test_residuals_that_bring_their_jacobian_reach_the_same_point_in_fewer_calls():
    t, x = _decay_samples(0.05)
    p0 = np.array([0.0, 0.15, 0.04, 59.0, 0.3])
    lower, upper = (
        np.array([-1.0, 0.0, 0.0, 1.0, -np.inf]),
        np.array([1.0, 1.0, 0.9, 500.0, np.inf]),
    )
    calls = {"apart": 0, "paired": 0}

    def jac(p):
        h = 1e-7 * np.maximum(np.abs(p), 1e-3)
        f0 = damped_cosine(t, *p) - x
        return np.stack(
            [
                (damped_cosine(t, *(p + h * e)) - x - f0) / hi
                for e, hi in zip(np.eye(5), h, strict=True)
            ],
            1,
        )

    def apart(p):
        calls["apart"] += 1
        return damped_cosine(t, *p) - x

    def paired(p):
        calls["paired"] += 1
        return damped_cosine(t, *p) - x, jac(p)

    def counted_jac(p):
        calls["apart"] += 1
        return jac(p)

    one = solve_least_squares(apart, p0, jac=counted_jac, bounds=(lower, upper))
    both = solve_least_squares(paired, p0, jac=True, bounds=(lower, upper))
    np.testing.assert_array_equal(both.x, one.x)
    np.testing.assert_array_equal(both.jac, one.jac)
    assert (both.nfev, both.status) == (one.nfev, one.status)
    assert calls["paired"] < calls["apart"]
    assert both.x[3] == pytest.approx(WN, rel=1e-3)


def test_bad_bounds_are_refused():
    with pytest.raises(ValueError, match="lower bound"):
        solve_least_squares(lambda x: x, np.zeros(2), bounds=(np.ones(2), np.zeros(2)))


def _decay_samples(zeta, noise=1e-3, n=1200, fps=240.0, seed=3):
    t = np.arange(n) / fps
    x = damped_cosine(t, 0.07, 0.17, zeta, WN, 0.4)
    return t, x + noise * np.random.default_rng(seed).normal(size=n)


@pytest.mark.parametrize("zeta", [ZETA, 0.2])
def test_free_decay_fit_reaches_the_minimum_scipy_reaches(zeta):
    t, x = _decay_samples(zeta)
    fit = fit_free_decay(t, x)
    start = np.array([0.07, 0.16, 0.9 * zeta, WN * 1.001, 0.35])
    lower = np.array([-np.inf, 0.0, 0.0, 0.0, -np.inf])
    upper = np.array([np.inf, np.inf, 0.99, np.inf, np.inf])
    ref = _scipy(lambda p: damped_cosine(t, *p) - x, start, lower, upper)
    ours = solve_least_squares(
        lambda p: damped_cosine(t, *p) - x, start, bounds=(lower, upper), xtol=1e-12
    )
    assert ours.cost <= ref.cost * (1 + 1e-10)
    # The same minimum: the parameters agree far inside their standard errors.
    for name, k in (("zeta", 2), ("omega_n", 3)):
        assert abs(ours.x[k] - ref.x[k]) < 1e-3 * fit.sd(name)
        assert abs(getattr(fit, name) - ref.x[k]) < 1e-3 * fit.sd(name)


def test_decay_that_grows_is_held_at_zeta_zero_on_its_bound():
    # A swing that grows slightly: the best ζ ≥ 0 is ζ = 0, on the bound.
    t, x = _decay_samples(-0.002)
    lower = np.array([-np.inf, 0.0, 0.0, 0.0, -np.inf])
    upper = np.array([np.inf, np.inf, 0.99, np.inf, np.inf])
    start = np.array([0.07, 0.17, 0.01, WN, 0.4])
    ours = solve_least_squares(lambda p: damped_cosine(t, *p) - x, start, bounds=(lower, upper))
    ref = _scipy(lambda p: damped_cosine(t, *p) - x, start, lower, upper)
    assert ours.x[2] == 0.0
    assert ref.x[2] == pytest.approx(0.0, abs=1e-9)
    assert ours.cost <= ref.cost * (1 + 1e-10)
    s2 = 2 * ours.cost / (t.size - 5)
    sd = np.sqrt(np.diag(s2 * np.linalg.pinv(ours.jac.T @ ours.jac)))
    np.testing.assert_array_less(np.abs(ours.x - ref.x), 1e-3 * sd)


@pytest.mark.parametrize(("zeta", "friction"), [(0.01, 0.002), (0.03, 0.0)])
def test_coulomb_fit_reaches_at_least_the_minimum_scipy_reaches(zeta, friction):
    t = np.arange(1500) / 240.0
    kw = dict(theta_eq=0.05, x0=0.15, t0=0.0, omega_n=WN, zeta=zeta, friction=friction)
    x = coulomb_decay(t, **kw) + 1e-4 * np.random.default_rng(4).normal(size=t.size)
    start = dict(theta_eq=0.05, x0=0.148, t0=0.001, omega_n=WN * 1.002, zeta=0.02, friction=1e-3)
    fit = fit_coulomb_viscous(t, x, **start)

    def resid(p):
        names = ("theta_eq", "x0", "t0", "omega_n", "zeta", "friction")
        return coulomb_decay(t, **dict(zip(names, p, strict=True))) - x

    p0 = np.array(list(start.values()))
    period = 2 * math.pi / p0[3]
    lower = np.array([-np.inf, -np.inf, p0[2] - period / 4, 0.5 * p0[3], 0.0, 0.0])
    upper = np.array([np.inf, np.inf, p0[2] + period / 4, 2.0 * p0[3], 0.9, abs(p0[1])])
    ref = _scipy(resid, p0, lower, upper)
    ours = np.array([fit.theta_eq, fit.x0, fit.t0, fit.omega_n, fit.zeta, fit.friction])
    cost = 0.5 * float(resid(ours) @ resid(ours))
    assert cost <= ref.cost * (1 + 1e-10)
    if friction > 0:
        for k, name in enumerate(("theta_eq", "x0", "t0", "omega_n", "zeta", "friction")):
            assert abs(ours[k] - ref.x[k]) < 1e-3 * fit.sd[name]
    else:
        # Viscous data: the model's kink at zero friction stops SciPy's solver short
        # (a higher cost); this one's friction is within the noise of the truth.
        assert fit.friction < 2 * fit.sd["friction"]
        assert abs(fit.zeta - zeta) < 3 * fit.sd["zeta"]


def _extrema(seed, **kw):
    """Signed turning points of a decay under the half-cycle map, with noise."""
    a = [0.2]
    for _ in range(24):
        a.append(float(half_cycle_map(np.array([a[-1]]), **kw)[0]))
    signs = (-1.0) ** np.arange(len(a))
    return signs * np.array(a) + 2e-5 * np.random.default_rng(seed).normal(size=len(a))


@pytest.mark.parametrize(
    ("kw", "zero"),
    [
        # Each term's best value is below zero (a loss the other term overstates):
        # held at its bound, zero.
        (dict(zeta=0.02, friction=-0.0005, drag=0.0), "coulomb"),
        (dict(zeta=-0.001, friction=0.002, drag=0.0), "viscous"),
    ],
)
def test_damping_model_term_the_data_push_below_zero_sits_on_its_bound(kw, zero):
    model = select_damping_model(_extrema(5, **kw))
    assert model is not None
    mixed = next(c for c in model.candidates if c.terms == ("viscous", "coulomb"))
    assert mixed.coefficients[zero] == 0.0
    alone = next(
        c for c in model.candidates if c.terms == (({"viscous", "coulomb"} - {zero}).pop(),)
    )
    assert mixed.rss == pytest.approx(alone.rss, rel=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_a_damping_model_never_fits_worse_than_one_it_contains(seed):
    # A model with an extra term can always set it to zero: its least-squares
    # minimum is at most the smaller model's. A solver that stops short breaks this.
    e = _extrema(seed, zeta=0.018, friction=0.0, drag=0.0)
    model = select_damping_model(e)
    assert model is not None
    rss = {c.terms: c.rss for c in model.candidates}
    for small, big in itertools.permutations(rss, 2):
        if set(small) < set(big):
            assert rss[big] <= rss[small] * (1 + 1e-9), (small, big)
    assert set(rss) == {terms for r in range(1, 4) for terms in itertools.combinations(TERMS, r)}
