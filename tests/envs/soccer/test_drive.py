"""The omni drive without pybullet: kinematics, Eq. 1, normal loads, variation draws, and the
traction model's physics on a free body integrated in numpy."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from mavsoccer.envs.soccer import traction
from mavsoccer.envs.soccer.drive import (
    GRAVITY,
    RobotConfig,
    RobotVariation,
    VariationConfig,
    body_to_wheel_speeds,
    draw_variation,
    drift_wheel_speeds,
    wheel_normal_loads,
    wheel_to_body_velocity,
)
from mavsoccer.envs.soccer.traction import TractionModel

CONFIG = RobotConfig()


def test_wheel_kinematics_are_an_exact_inverse():
    rng = np.random.default_rng(0)
    body = rng.normal(0.0, 1.0, (50, 3))
    for config in (CONFIG, replace(CONFIG, wheel_angles=(0.3, 2.2, 4.0), wheel_distance=0.07)):
        wheels = body_to_wheel_speeds(body, config)
        np.testing.assert_allclose(wheel_to_body_velocity(wheels, config), body, atol=1e-12)
        np.testing.assert_allclose(body_to_wheel_speeds(wheel_to_body_velocity(wheels, config),
                                                        config), wheels, atol=1e-9)


def test_pure_spin_turns_every_wheel_alike_and_translation_sums_to_zero():
    spin = body_to_wheel_speeds(np.array([0.0, 0.0, 2.0]), CONFIG)
    np.testing.assert_allclose(spin, 2.0 * CONFIG.wheel_distance / CONFIG.wheel_radius)
    # Three wheels 120 degrees apart: any translation turns them with zero sum (no spin).
    move = body_to_wheel_speeds(np.array([[1.3, -0.4, 0.0], [0.0, 2.0, 0.0]]), CONFIG)
    np.testing.assert_allclose(move.sum(axis=1), 0.0, atol=1e-12)


def test_equation_1_is_the_nominal_inverse_kinematics():
    """Pruter et al. Eq. 1 as we read it: r1 = v sin(phi - 60), r2 = v sin(phi +
    60), r3 = v sin(phi + 180) = -r1 - r2, in each of the chapter's 12 directions."""
    for k in range(12):
        phi = 2 * math.pi * k / 12
        eq1 = drift_wheel_speeds(phi, 1.0, CONFIG)
        ik = body_to_wheel_speeds(np.array([math.cos(phi), math.sin(phi), 0.0]), CONFIG)
        np.testing.assert_allclose(eq1, ik, atol=1e-12)
        assert eq1[2] == pytest.approx(-eq1[0] - eq1[1], abs=1e-12)


def test_normal_loads_balance_weight_and_moment():
    offsets = np.array([[0.0, 0.0], [0.01, -0.004], [-0.006, 0.008]])
    loads = wheel_normal_loads(CONFIG, offsets)
    weight = CONFIG.mass * GRAVITY
    np.testing.assert_allclose(loads.sum(axis=1), weight)
    angles = np.asarray(CONFIG.wheel_angles)
    positions = CONFIG.wheel_distance * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    np.testing.assert_allclose(loads @ positions, weight * offsets, atol=1e-12)
    np.testing.assert_allclose(loads[0], weight / 3)


def test_forward_acceleration_moves_load_to_the_rear_wheel():
    loads = wheel_normal_loads(CONFIG, np.zeros((1, 2)), np.array([[3.0, 0.0]]))[0]
    assert loads[2] > CONFIG.mass * GRAVITY / 3 > loads[0]  # wheel 3 is the rear wheel
    assert loads[0] == pytest.approx(loads[1])
    assert loads.sum() == pytest.approx(CONFIG.mass * GRAVITY)


@pytest.mark.parametrize("bad", [
    {"mass": -1.0},
    {"wheel_radius": 0.0},
    {"wheel_angles": (0.0, 0.0, 0.0)},
    {"wheel_distance": 0.1},
    {"max_speed": 10.0},
    {"carpet_mu": float("nan")},
])
def test_impossible_robot_configs_raise(bad):
    with pytest.raises(ValueError):
        replace(CONFIG, **bad)


def test_variation_draws_are_seeded_and_none_is_identical_robots():
    a = draw_variation(VariationConfig(), 4, np.random.default_rng(3), CONFIG)
    b = draw_variation(VariationConfig(), 4, np.random.default_rng(3), CONFIG)
    for field in ("wheel_radius", "motor_gain", "mu", "com_offset"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert a.mu.std() > 0 and np.abs(a.com_offset).max() > 0
    none = draw_variation(VariationConfig.none(), 4, np.random.default_rng(3), CONFIG)
    np.testing.assert_array_equal(none.wheel_radius, 1.0)
    np.testing.assert_array_equal(none.mu, 1.0)
    np.testing.assert_array_equal(none.com_offset, 0.0)
    # A wider spread scales the same draws: the same robot, more different.
    wide = draw_variation(replace(VariationConfig(), mu_std=0.1), 4, np.random.default_rng(3))
    np.testing.assert_allclose(wide.mu - 1.0, 0.1 / VariationConfig().mu_std * (a.mu - 1.0))
    with pytest.raises(ValueError):
        VariationConfig(mu_std=-0.1)


def _drive_free_body(model: TractionModel, setpoints: np.ndarray, seconds: float,
                     dt: float):
    """Integrate robot bodies with no contacts, in the robot frame (``traction.drive_step``
    without the world's frame rotation; the commands here have no spin). Returns the body
    velocities (steps, n, 3) and the bodies' travel (n, 2) with the rims' travel (n, 3)."""
    velocities = []
    travel = np.zeros((model.n, 2))
    out = np.zeros(3 * model.n)
    for _ in range(int(round(seconds / dt))):
        traction.drive_step(model.matrices, model.params, model.wheels, model.body, setpoints,
                            out, model.constants)
        body = out.reshape(-1, 3)
        model.body[:, traction.UX:traction.UY + 1] = body[:, 0:2]
        model.body[:, traction.OMEGA] = body[:, 2]
        velocities.append(body.copy())
        travel += body[:, 0:2] * dt
    return np.array(velocities), travel, model.rim_travel.T * dt


def test_ideal_wheels_reach_the_commanded_velocity_within_one_percent_without_pybullet():
    dt = 1 / 120
    model = TractionModel(CONFIG, RobotVariation.identical(3), dt)
    commands = np.array([[0.8, 0.0, 0.0], [0.0, -1.2, 0.0], [0.6, 0.6, 0.0]])
    velocities, _, _ = _drive_free_body(model, body_to_wheel_speeds(commands, CONFIG), 2.0, dt)
    final = velocities[-1]
    np.testing.assert_allclose(final[:, :2], commands[:, :2],
                               atol=0.01 * np.abs(commands[:, :2]).max())
    grip = model.params[:, traction.GRIP].T
    assert np.all(np.abs(model.impulses) < 0.9 * grip)  # gripping, not sliding


def test_traction_never_exceeds_mu_n_and_a_hard_start_slips():
    """|F_i| <= mu N_i at every step, N_i from drive.wheel_normal_loads with the load transfer
    of the previous step's traction acceleration; and a hard start slips."""
    dt = 1 / 120
    config = replace(CONFIG, max_acceleration=50.0)  # no firmware ramp to speak of
    model = TractionModel(config, RobotVariation.identical(1), dt)
    setpoints = body_to_wheel_speeds(np.array([[3.0, 0.0, 0.0]]), config)
    angles = np.asarray(config.wheel_angles)
    rolling = np.stack([-np.sin(angles), np.cos(angles)], axis=1)  # t_i
    out = np.zeros(3)
    previous = np.zeros(3)
    saturated = 0
    for _ in range(60):
        traction.drive_step(model.matrices, model.params, model.wheels, model.body, setpoints,
                            out, model.constants)
        model.body[0, [traction.UX, traction.UY, traction.OMEGA]] = out
        forces = model.impulses[:, 0] / dt
        acceleration = (previous / dt) @ rolling / config.mass
        loads = wheel_normal_loads(config, np.zeros((1, 2)), acceleration[None])[0]
        assert np.all(np.abs(forces) <= config.carpet_mu * loads + 1e-9)
        saturated += int(np.any(np.abs(forces) > 0.999 * config.carpet_mu * loads))
        previous = model.impulses[:, 0].copy()
    assert saturated > 5  # the carpet's limit was reached: the wheels slid
    _, travel, rims = _drive_free_body(
        TractionModel(config, RobotVariation.identical(1), dt), setpoints, 0.3, dt)
    # Wheels 1 and 2 drive forward travel; their rims run ahead of the ground (slip).
    ground = travel[0, 0] * math.cos(math.radians(30))
    assert np.abs(rims[0, :2]).min() > 1.05 * ground


def _reference_step(config: RobotConfig, variation: RobotVariation, dt: float, k: int,
                    state: dict, setpoint: np.ndarray) -> np.ndarray:
    """The traction module docstring's steps 0-7 for robot ``k``, written out with numpy from
    the configs alone (independent of ``traction.robot_matrices``). ``state`` holds the
    robot's command, rims, integral, impulses (3,) and body velocity q (3,), updated in
    place; returns q'."""
    m, j, big_r = config.mass, config.wheel_inertia, config.wheel_distance
    a = np.asarray(config.wheel_angles) + variation.wheel_angle[k]
    delta = variation.wheel_angle[k]
    g_rows = np.stack([-np.sin(a), np.cos(a), big_r * np.cos(delta)], axis=1)
    d_rows = np.stack([np.cos(a), np.sin(a), big_r * np.sin(delta)], axis=1)
    m_inv = np.diag([1 / m, 1 / m, 1 / config.inertia])
    r = config.wheel_radius * variation.wheel_radius[k]
    kp = config.motor_gain * variation.motor_gain[k]
    ki = config.motor_integral_gain * variation.motor_gain[k]
    tau_max = config.motor_torque_limit * variation.motor_gain[k]
    j_eff = j + kp * dt
    weight_share = m * GRAVITY / 3
    # 0. ramp
    change = setpoint - state["command"]
    largest = np.abs(change).max()
    ramp_step = config.max_acceleration / config.wheel_radius * dt
    state["command"] = (setpoint.copy() if largest <= ramp_step
                        else state["command"] + change * ramp_step / largest)
    # 1. loads: the share of m g / 3 with the CoM offset and the last traction's acceleration
    acceleration = (state["impulses"] @ g_rows[:, :2]) / (m * dt)
    loads = wheel_normal_loads(config, variation.com_offset[k][None], acceleration[None])[0]
    share = loads / weight_share
    # 2. rollers
    q = state["q"]
    s = d_rows @ q
    bound = (config.roller_friction * variation.roller_friction[k] * loads * dt
             + config.roller_damping * dt * np.abs(s))
    lam = -np.clip((m / 3) * s, -bound, bound)
    q_f = q + m_inv @ d_rows.T @ lam
    # 3. motor's free rim speed
    c = r * state["command"]
    e = c - state["rims"]
    keep = j / j_eff
    free = c - keep * e + state["integral"]
    # 4. traction
    a_mat = g_rows @ m_inv @ g_rows.T + np.diag(r**2 / j_eff)
    stick = np.linalg.solve(a_mat, free - g_rows @ q_f)
    limit = config.carpet_mu * variation.mu[k] * weight_share * share * dt
    impulse = np.clip(stick, -limit, limit)
    state["slid"] = bool(np.any(np.abs(stick) > limit))
    # 5. torque limit
    asked = (kp * dt / j_eff) * e + (kp * r**2 * dt / (j * j_eff)) * impulse + state["integral"]
    rise_max = tau_max * r * dt / j
    rise = np.clip(asked, -rise_max, rise_max)
    state["torque_limited"] = bool(np.any(np.abs(asked) > rise_max))
    # 6. rims and integral
    rims = state["rims"] + rise - (r**2 / j) * impulse
    state["integral"] = (state["integral"] - keep * (asked - rise)
                         + (ki * dt**2 / j_eff) * (c - rims))
    state["rims"], state["impulses"] = rims, impulse
    # 7. body
    state["q"] = q_f + m_inv @ g_rows.T @ impulse
    return state["q"]


@pytest.mark.parametrize("n", [1, 6])
def test_the_compiled_step_equals_a_straightforward_evaluation_over_random_states(n):
    """``traction.drive_step`` against ``_reference_step`` (numpy, from the configs): random
    robots (every variation wider than the default, CoM offsets of a few mm), random states
    (wheel commands, rim speeds, integral terms, last impulses, body velocities) and random
    set-points, then a run of steps through slip, the torque limit and the rollers' Coulomb
    friction, with random pushes between the steps as a contact would give."""
    dt = 1 / 120
    config = replace(CONFIG, max_acceleration=30.0, motor_torque_limit=0.12,
                     roller_friction=0.2)
    spreads = replace(VariationConfig(), com_offset_std=0.003, wheel_angle_std=0.05,
                      roller_friction_std=0.25)
    variation = draw_variation(spreads, n, np.random.default_rng(10 + n), config)
    model = TractionModel(config, variation, dt)
    rng = np.random.default_rng(n)
    states = []
    for k in range(n):
        state = {"command": rng.uniform(-100, 100, 3), "rims": rng.uniform(-2.5, 2.5, 3),
                 "integral": rng.normal(0.0, 0.02, 3), "impulses": rng.normal(0.0, 0.02, 3),
                 "q": np.array([*rng.uniform(-2, 2, 2), rng.uniform(-5, 5)])}
        model.wheels[k, traction.COMMAND] = state["command"]
        model.wheels[k, traction.RIM] = state["rims"]
        model.wheels[k, traction.INTEGRAL] = state["integral"]
        model.wheels[k, traction.IMPULSE] = state["impulses"]
        model.body[k, [traction.UX, traction.UY, traction.OMEGA]] = state["q"]
        states.append(state)
    out = np.zeros(3 * n)
    slid = limited = 0
    for step in range(200):
        if step % 25 == 0:
            setpoints = rng.uniform(-config.max_wheel_speed, config.max_wheel_speed, (n, 3))
        traction.drive_step(model.matrices, model.params, model.wheels, model.body, setpoints,
                            out, model.constants)
        for k, state in enumerate(states):
            expected = _reference_step(config, variation, dt, k, state, setpoints[k])
            np.testing.assert_allclose(out[3 * k:3 * k + 3], expected, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(model.wheels[k, traction.RIM], state["rims"], rtol=1e-9,
                                       atol=1e-12)
            np.testing.assert_allclose(model.wheels[k, traction.INTEGRAL], state["integral"],
                                       rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(model.wheels[k, traction.IMPULSE], state["impulses"],
                                       rtol=1e-9, atol=1e-15)
            slid += state["slid"]
            limited += state["torque_limited"]
            push = rng.normal(0.0, 0.05, 3)  # as if a contact had pushed the robot
            state["q"] = state["q"] + push
            model.body[k, [traction.UX, traction.UY, traction.OMEGA]] = out[3 * k:3 * k + 3] + push
    assert slid > 10 and limited > 10  # the clips were exercised


def test_the_ramp_keeps_the_command_direction_and_lands_on_the_set_points():
    dt = 1 / 120
    model = TractionModel(CONFIG, RobotVariation.identical(2), dt)
    setpoints = np.array([[60.0, -30.0, -30.0], [-10.0, 5.0, 2.0]])
    step = CONFIG.max_acceleration / CONFIG.wheel_radius * dt
    previous = model.wheel_command.T.copy()
    for _ in range(60):
        model.step(setpoints)
        command = model.wheel_command.T
        moved = command - previous
        assert np.abs(moved).max() <= step * (1 + 1e-12)
        for k in range(2):
            if np.abs(moved[k]).max() > 0 and not np.array_equal(command[k], setpoints[k]):
                np.testing.assert_allclose(np.cross(moved[k], setpoints[k]), 0.0, atol=1e-9)
        previous = command.copy()
    np.testing.assert_array_equal(model.wheel_command.T, setpoints)  # exactly, once reached


def test_registering_the_envs_loads_neither_numba_nor_pybullet():
    """``import mavsoccer.envs`` stays light: the compiled drive loads with a soccer world."""
    import subprocess
    import sys

    code = ("import sys, mavsoccer.envs; "
            "print(sorted({'numba', 'pybullet'} & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"
