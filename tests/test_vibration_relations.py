import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from toeid.vibration.relations import ZETA_ROOT_FLOOR, damped_omega, zeta_from_decrement


def _ring(omega_n: float, zeta: float, periods: float) -> tuple[np.ndarray, np.ndarray]:
    """θ(t) of J·θ̈ + C·θ̇ + K·θ = 0 from θ = 1, θ̇ = 0, by an ODE solver."""

    def rhs(_: float, y: np.ndarray) -> list[float]:
        return [y[1], -2 * zeta * omega_n * y[1] - omega_n**2 * y[0]]

    t_end = periods * 2 * math.pi / omega_n
    t = np.linspace(0.0, t_end, 20001)
    sol = solve_ivp(rhs, (0.0, t_end), [1.0, 0.0], t_eval=t, rtol=1e-11, atol=1e-13)
    return sol.t, sol.y[0]


def _peaks(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Maxima by a parabola through each local maximum and its two neighbours."""
    i = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1
    a, b, c = x[i - 1], x[i], x[i + 1]
    off = 0.5 * (a - c) / (a - 2 * b + c)
    dt = t[1] - t[0]
    return t[i] + off * dt, b - 0.25 * (a - c) * off


@pytest.mark.parametrize("zeta", [0.0181, 0.1, 0.4])
def test_decrement_and_period_of_a_solved_ode_give_zeta_and_omega_d(zeta: float) -> None:
    omega_n = 60.3324
    t, x = _ring(omega_n, zeta, periods=6)
    tp, xp = _peaks(t, x)
    assert tp.size >= 3
    delta = math.log(xp[0] / xp[1])
    assert zeta_from_decrement(delta) == pytest.approx(zeta, rel=1e-5)
    assert 2 * math.pi / (tp[1] - tp[0]) == pytest.approx(damped_omega(omega_n, zeta), rel=1e-6)


def test_zeta_from_decrement_inverts_the_decrement_of_eq1() -> None:
    zeta = np.array([0.0, 1e-4, 0.0181, 0.3, 0.9])
    delta = 2 * np.pi * zeta / np.sqrt(1 - zeta**2)
    np.testing.assert_allclose(zeta_from_decrement(delta), zeta, rtol=1e-12, atol=1e-15)
    assert isinstance(zeta_from_decrement(float(delta[2])), float)
    # The scalar and array forms agree.
    assert zeta_from_decrement(float(delta[3])) == pytest.approx(float(zeta[3]), rel=1e-12)


def test_zeta_from_decrement_stays_below_one_for_any_decrement() -> None:
    delta = np.geomspace(1e-6, 1e6, 25)
    zeta = zeta_from_decrement(delta)
    assert np.all((zeta > 0) & (zeta < 1))
    assert np.all(np.diff(zeta) > 0)


def test_damped_omega_is_floored_as_zeta_reaches_one() -> None:
    omega_n = 10.0
    assert damped_omega(omega_n, 0.0) == omega_n
    floor = omega_n * math.sqrt(ZETA_ROOT_FLOOR)
    assert damped_omega(omega_n, 1.0) == pytest.approx(floor)
    assert damped_omega(omega_n, 2.0) == pytest.approx(floor)
    # Just below the floor's reach the exact formula still holds.
    zeta = math.sqrt(1 - 1e-8)
    assert damped_omega(omega_n, zeta) == pytest.approx(omega_n * 1e-4, rel=1e-6)
