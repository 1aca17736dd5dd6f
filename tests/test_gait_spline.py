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
