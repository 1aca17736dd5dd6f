import math

import numpy as np
import pytest

from toeid.gait.toe import PivotMotion, ToeModel, simulate_toe
from toeid.robot import ToeSpring


def _still_pivot(height: float):
    def pivot(t):
        z = np.zeros_like(t)
        return PivotMotion(z, z + height, z, z, z, z, z, z, z)

    def at(t):
        return (0.0, height, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

    return pivot, at


def test_eq9_without_gravity_is_a_damped_free_vibration():
    # Lifted toe released from the ground (toe flat, sole flat): no base motion, no gravity,
    # a pre-bent spring: q(t) follows the damped oscillator of J_O·q̈ + C·q̇ + K·(q − q_r) = 0.
    j_o, k, c, rest = 3.0e-4, 0.6938, 0.0004, 0.1
    model = ToeModel(j_o, 0.1, (0.038, 0.0), (0.07, 0.0), ToeSpring(k, c, rest), 0.0)
    t = np.linspace(0.0, 0.5, 2001)
    ground = np.zeros(t.size, dtype=bool)
    ground[0] = True  # the toe starts flat, at rest, then the foot is in the air
    pivot, at = _still_pivot(0.5)
    traj = simulate_toe(model, t, ground, pivot, at)
    wn = math.sqrt(k / j_o)
    zeta = c / (2 * math.sqrt(k * j_o))
    wd = wn * math.sqrt(1 - zeta**2)
    tau = t - t[0]
    # Eq. 9's angle is counter-clockwise: equilibrium at q_t = −rest (URDF rest about +y)
    a0 = 0.0 - (-rest)
    expected = -rest + a0 * np.exp(-zeta * wn * tau) * (
        np.cos(wd * tau) + zeta * wn / wd * np.sin(wd * tau)
    )
    free = traj.state == "free"
    assert free[1:].all()
    assert np.abs(traj.qt[free] - expected[free]).max() < 1e-8


def test_toe_pressed_into_the_ground_stays_on_its_tip_until_the_ground_would_pull():
    # Pivot rises slowly from the ground while the spring pushes the toe down: the tip stays
    # on the ground (q_t = −asin(z/ℓ)) until the contact torque would change sign.
    model = ToeModel(3.0e-4, 0.1, (0.038, 0.0), (0.07, 0.0), ToeSpring(0.6938, 0.0004, 0.0), 9.81)
    t = np.linspace(0.0, 0.4, 801)
    ground = t <= 0.0

    def z_of(tt):
        return 0.05 * np.asarray(tt) ** 2

    def pivot(tt):
        tt = np.asarray(tt, dtype=float)
        zero = np.zeros_like(tt)
        qf = zero - 0.17  # the sole stays pitched nose-down by ~10°
        return PivotMotion(zero, z_of(tt), zero, 0.1 * tt, zero, zero + 0.1, qf, zero, zero)

    def at(tt):
        return (0.0, 0.05 * tt**2, 0.0, 0.1 * tt, 0.0, 0.1, -0.17, 0.0, 0.0)

    traj = simulate_toe(model, t, ground, pivot, at)
    tip = traj.state == "tip"
    assert tip[1:50].all()
    assert np.allclose(z_of(t[tip]) + 0.07 * np.sin(traj.qt[tip]), 0.0, atol=1e-12)
    assert traj.events[0][1] == "toe on tip"
    assert any(e == "toe lifts off" for _, e in traj.events) == bool((traj.state == "free").any())


def test_toe_on_a_still_pivot_droops_tip_down_by_the_static_sag():
    # A toe on a static pivot with gravity droops clockwise (tip down): q_t < 0.
    model = ToeModel(3.0e-4, 0.1, (0.038, 0.0), (0.07, 0.0), ToeSpring(0.6938, 0.05, 0.0), 9.81)
    t = np.linspace(0.0, 1.0, 501)
    ground = t <= 0.0
    pivot, at = _still_pivot(0.5)
    traj = simulate_toe(model, t, ground, pivot, at)
    sag = -0.1 * 9.81 * 0.038 / 0.6938  # small-angle static droop
    assert traj.qt[-1] == pytest.approx(sag, rel=0.02)


def test_toe_bounces_after_heel_strike_do_not_depend_on_the_sample_spacing():
    # After the heel-strike touch-down the ground would have to pull, so the toe bounces
    # off at once with its post-impact rate; the lift-offs and touch-downs are physical
    # instants (Eq. 9 events), the same whatever the planner's step.
    import dataclasses

    from toeid.gait.params import read_gait_file
    from toeid.gait.walk import solve_walk
    from toeid.robot import load_robot

    robot = load_robot()
    base = dataclasses.replace(read_gait_file(None), steps=2, start_time=0.3, stop_time=0.3)
    events = {}
    for dt in (0.004, 0.001):
        walk = solve_walk(robot, dataclasses.replace(base, dt=dt))
        events[dt] = [
            (tt, what) for tt, what in walk.toes["r"].events if what == "toe touches down"
        ]
    assert len(events[0.004]) == len(events[0.001]) >= 2  # lands, bounces, lands again
    np.testing.assert_allclose(
        [tt for tt, _ in events[0.004]], [tt for tt, _ in events[0.001]], atol=1e-6
    )


def test_a_hugely_overdamped_toe_is_integrated_implicitly_and_matches_the_exact_decay():
    # ζ = 1e9 makes Eq. 9 stiff (fast mode 2ζ·ωn ≈ 1e11 /s): an explicit method would take
    # minutes. The exact overdamped response from rest is q − q_eq =
    # a0·(λ1·e^(−λ2·t) − λ2·e^(−λ1·t))/(λ1 − λ2).
    from toeid.gait.toe import _ode_method

    j_o, k, rest, zeta = 3.0e-4, 0.6938, 0.1, 1e9
    c = 2 * zeta * math.sqrt(k * j_o)
    model = ToeModel(j_o, 0.1, (0.038, 0.0), (0.07, 0.0), ToeSpring(k, c, rest), 0.0)
    t = np.linspace(0.0, 0.5, 2001)
    ground = np.zeros(t.size, dtype=bool)
    ground[0] = True
    pivot, at = _still_pivot(0.5)
    assert _ode_method(model, float(t[1] - t[0])) == "Radau"
    traj = simulate_toe(model, t, ground, pivot, at)
    wn = math.sqrt(k / j_o)
    lam1 = wn * (zeta + math.sqrt(zeta**2 - 1))
    lam2 = wn**2 / lam1
    a0 = rest
    expected = -rest + a0 * (lam1 * np.exp(-lam2 * t) - lam2 * np.exp(-lam1 * t)) / (lam1 - lam2)
    free = traj.state == "free"
    assert free[1:].all()
    assert np.abs(traj.qt[free] - expected[free]).max() < 1e-8


@pytest.mark.parametrize(
    ("stiffness", "fix"), [(1.9e12, "a toe this stiff is rigid"), (5e5, r"use dt <= 0\.0000122 s")]
)
def test_a_toe_ringing_faster_than_the_walks_step_shows_is_refused_before_integrating(
    stiffness, fix, monkeypatch
):
    import dataclasses

    from toeid.errors import ParameterError
    from toeid.gait import read_gait_file, toe
    from toeid.gait.walk import solve_walk
    from toeid.robot import load_robot

    def never(*args, **kwargs):
        raise AssertionError("integrated before the refusal")

    monkeypatch.setattr(toe, "dop853", never)
    monkeypatch.setattr(toe, "radau", never)
    robot = dataclasses.replace(load_robot(), toe_stiffness=stiffness)
    # J 1.906e-4 kg·m²: ωn = 5.12e4 rad/s at K 5e5, a tenth of its period 1.227e-5 s
    with pytest.raises(ParameterError, match=rf"a step of 0.001 s is too coarse.*{fix}"):
        solve_walk(robot, read_gait_file(None), dt=1e-3)
