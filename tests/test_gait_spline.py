import numpy as np
import pytest

from toeid.errors import ParameterError
from toeid.gait.spline import Knot, QuinticSpline, fit_quintic_spline


def _one_sided(s: QuinticSpline, t: float, nu: int) -> tuple[float, float]:
    eps = 1e-9
    return float(s(t - eps, nu)), float(s(t + eps, nu))


@pytest.mark.parametrize("shape", ["monotone", "cubic"])
def test_spline_hits_keypoints_and_is_c2_at_every_knot(shape):
    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.05, 0.6, 12))
    y = rng.normal(size=12)
    knots = [Knot(float(a), float(b)) for a, b in zip(t, y, strict=True)]
    knots[4] = Knot(float(t[4]), float(y[4]), 0.0, 0.0)  # a prescribed rest in the middle
    s = fit_quintic_spline(knots, shape=shape)
    assert np.array_equal(s(t), y) or np.max(np.abs(s(t) - y)) < 1e-12
    scale = [1.0, 1.0 / np.diff(t).min(), 1.0 / np.diff(t).min() ** 2]
    for tk in t[1:-1]:
        for nu in (0, 1, 2):
            left, right = _one_sided(s, float(tk), nu)
            assert abs(left - right) < 1e-6 * scale[nu] * 10, (tk, nu, left, right)
    assert s(t[4], 1) == pytest.approx(0.0, abs=1e-12)
    assert s(t[4], 2) == pytest.approx(0.0, abs=1e-12)
    # rest at both ends by default
    assert s(t[0], 1) == pytest.approx(0.0, abs=1e-12)
    assert s(t[-1], 2) == pytest.approx(0.0, abs=1e-12)


def test_quintic_segment_matches_prescribed_end_states():
    s = QuinticSpline([0.0, 0.7], [1.0, -2.0], [0.3, 4.0], [-5.0, 2.0])
    assert s(np.array([0.0, 0.7])) == pytest.approx([1.0, -2.0], abs=1e-13)
    assert s(np.array([0.0, 0.7]), 1) == pytest.approx([0.3, 4.0], abs=1e-12)
    assert s(np.array([0.0, 0.7]), 2) == pytest.approx([-5.0, 2.0], abs=1e-11)


def test_derivatives_agree_with_finite_differences():
    s = fit_quintic_spline([Knot(0, 0), Knot(0.4, 1.0), Knot(1.1, 0.2), Knot(1.5, 0.5)])
    t = np.linspace(0.01, 1.49, 50)
    h = 1e-6
    assert s(t, 1) == pytest.approx((s(t + h) - s(t - h)) / (2 * h), abs=1e-6)
    assert s(t, 2) == pytest.approx((s(t + h, 1) - s(t - h, 1)) / (2 * h), abs=1e-5)


def test_scalar_state_matches_vectorised_evaluation():
    s = fit_quintic_spline([Knot(0, 0), Knot(0.4, 1.0), Knot(1.1, 0.2), Knot(1.5, 0.5)])
    for tt in (0.0, 0.2, 0.4, 0.77, 1.5, 2.0):
        y, v, a = s.state(tt)
        assert (y, v, a) == pytest.approx(
            (float(s(tt)), float(s(tt, 1)), float(s(tt, 2))), abs=1e-12
        )


def test_monotone_shape_does_not_overshoot_a_plateau():
    s = fit_quintic_spline([Knot(0, 0), Knot(1, 0), Knot(2, 1), Knot(3, 1)], shape="monotone")
    y = s(np.linspace(0, 3, 301))
    assert y.min() >= -1e-12 and y.max() <= 1 + 1e-12


def test_knots_out_of_order_are_rejected():
    with pytest.raises(ParameterError, match="increase"):
        fit_quintic_spline([Knot(0, 0), Knot(1, 0), Knot(1, 1)])


@pytest.mark.parametrize("shape", ["monotone", "cubic"])
def test_knot_rates_match_scipys_pchip_and_clamped_cubic_spline(shape):
    """The free knots' velocity and acceleration, against SciPy's interpolators."""
    from scipy.interpolate import CubicSpline, PchipInterpolator

    rng = np.random.default_rng(11)
    for trial in range(60):
        n = int(rng.integers(3, 9))
        t = np.cumsum(rng.uniform(0.05, 1.0, n))
        y = rng.normal(size=n)
        if trial % 3 == 0:
            y = np.cumsum(np.abs(y))  # monotone runs
        if trial % 5 == 0:
            y[1] = y[2]  # a flat chord
        v0, v1 = (0.0, 0.0) if shape == "monotone" else (rng.normal(), rng.normal())
        knots = [Knot(float(t[0]), float(y[0]), v0, 0.0)]
        knots += [Knot(float(a), float(b)) for a, b in zip(t[1:-1], y[1:-1], strict=True)]
        knots.append(Knot(float(t[-1]), float(y[-1]), v1, 0.0))
        s = fit_quintic_spline(knots, shape=shape)
        inner = t[1:-1]
        if shape == "cubic":
            ref = CubicSpline(t, y, bc_type=((1, v0), (1, v1)))
            vel, acc = ref(inner, 1), ref(inner, 2)
        else:
            ref = PchipInterpolator(t, y)
            d2, eps = ref.derivative(2), 1e-9 * (t[-1] - t[0])
            vel, acc = ref(inner, 1), 0.5 * (d2(inner - eps) + d2(inner + eps))
        np.testing.assert_allclose(s.v[1:-1], vel, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(s.a[1:-1], acc, rtol=1e-10, atol=1e-10)


def test_a_spline_that_ends_at_rest_is_exactly_at_rest_at_its_last_knot():
    knots = [Knot(0.0, 0.0, 0.0, 0.0), Knot(0.37, 1.3), Knot(1.1, -0.2), Knot(2.9, 0.8, 0.0, 0.0)]
    s = fit_quintic_spline(knots, shape="cubic")
    end = np.array([2.9])
    assert s(end)[0] == 0.8
    assert s(end, 1)[0] == 0.0
    assert s(end, 2)[0] == 0.0
