"""DOP853 and Brent's method against closed forms and SciPy's implementations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from toeid.gait.ode import brent_root, dop853


def test_dop853_follows_a_damped_oscillator_to_its_closed_form():
    wn, zeta, q0 = 60.0, 0.02, 0.1
    wd = wn * math.sqrt(1 - zeta**2)

    def rhs(t, s):
        return [s[1], -(wn**2) * s[0] - 2 * zeta * wn * s[1]]

    sol = dop853(rhs, 0.0, [q0, 0.0], 2.0, rtol=1e-10, atol=1e-12, first_step=1e-5)
    t = np.linspace(0.0, 2.0, 2001)
    exact = q0 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    assert sol.status == 0 and sol.t == 2.0
    assert np.abs(sol(t)[0] - exact).max() < 1e-9


def test_dop853_takes_scipys_steps_on_a_forced_pendulum_and_stops_at_the_event():
    from scipy.integrate import solve_ivp

    def rhs(t, s):
        return [s[1], -3600 * s[0] - 0.5 * s[1] - 20 * math.cos(s[0] + 0.3) + 5 * math.sin(7 * t)]

    def low(t, s):
        return 0.02 - 0.01 * t + 0.02 * math.sin(s[0])

    low.terminal = True
    low.direction = -1
    ref = solve_ivp(
        rhs, (0.1, 3.0), [0.01, 0.0], method="DOP853", rtol=1e-10, atol=1e-12,
        first_step=1e-5, dense_output=True, events=low,
    )  # fmt: skip
    sol = dop853(rhs, 0.1, [0.01, 0.0], 3.0, rtol=1e-10, atol=1e-12, first_step=1e-5, event=low)
    assert ref.status == sol.status == 1
    assert sol.steps == len(ref.t) - 1
    assert sol.t == pytest.approx(ref.t[-1], abs=1e-13)
    t = np.linspace(0.1, sol.t, 999)
    assert np.abs(sol(t) - ref.sol(t)).max() < 1e-12


def test_a_falling_point_touches_down_at_the_closed_form_time():
    g, h = 9.81, 0.3

    def ground(t, s):
        return s[0]

    sol = dop853(
        lambda t, s: [s[1], -g], 0.0, [h, 0.0], 5.0, rtol=1e-10, atol=1e-12, first_step=1e-4,
        event=ground,
    )  # fmt: skip
    assert sol.status == 1
    assert sol.t == pytest.approx(math.sqrt(2 * h / g), abs=1e-13)
    assert abs(sol.y[0]) < 1e-12


def test_brent_root_matches_scipys_brentq_and_refuses_a_bracket_without_a_sign_change():
    from scipy.optimize import brentq

    def f(x):
        return math.cos(x) - x

    assert brent_root(f, 0.0, 1.0, xtol=1e-13) == brentq(f, 0.0, 1.0, xtol=1e-13)
    assert brent_root(lambda x: x**3 - 2, 0.0, 3.0) == pytest.approx(2 ** (1 / 3), abs=1e-11)
    with pytest.raises(ValueError, match="same sign"):
        brent_root(f, 2.0, 3.0)
