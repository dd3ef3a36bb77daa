"""The omni drive without pybullet: kinematics, Eq. 1, normal loads, variation draws, and the
traction model's physics on a free body integrated in numpy."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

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
    """Integrate a robot body with no contacts in numpy (robot frame, no turning: the
    commands here have no spin), with the model's firmware ramp. Returns the body
    velocities (steps, n, 3) and the body's travel (n, 2) with the rims' travel (n, 3)."""
    velocities = []
    travel = np.zeros((model.n, 2))
    body = np.zeros((3, model.n))
    for _ in range(int(round(seconds / dt))):
        model.body_in[...] = body
        model.command = model.ramp_one(setpoints.T)
        body = model.step().copy()
        velocities.append(body.T.copy())
        travel += body[0:2].T * dt
    return np.array(velocities), travel, model.rim_travel.T * dt


def test_ideal_wheels_reach_the_commanded_velocity_within_one_percent_without_pybullet():
    dt = 1 / 120
    variation = RobotVariation.identical(3)
    model = TractionModel(CONFIG, variation, dt)
    commands = np.array([[0.8, 0.0, 0.0], [0.0, -1.2, 0.0], [0.6, 0.6, 0.0]])
    velocities, _, _ = _drive_free_body(model, body_to_wheel_speeds(commands, CONFIG), 2.0, dt)
    final = velocities[-1]
    np.testing.assert_allclose(final[:, :2], commands[:, :2],
                               atol=0.01 * np.abs(commands[:, :2]).max())
    assert np.all(np.abs(model.impulses) < np.abs(model._l0))  # gripping, not sliding


def test_traction_never_exceeds_mu_n_and_a_hard_start_slips():
    """|F_i| <= mu N_i at every step, N_i from drive.wheel_normal_loads with the load transfer
    of the previous step's traction acceleration; and a hard start slips."""
    dt = 1 / 120
    config = replace(CONFIG, max_acceleration=50.0)  # no firmware ramp to speak of
    model = TractionModel(config, RobotVariation.identical(1), dt)
    setpoints = body_to_wheel_speeds(np.array([[3.0, 0.0, 0.0]]), config)
    angles = np.asarray(config.wheel_angles)
    rolling = np.stack([-np.sin(angles), np.cos(angles)], axis=1)  # t_i
    body = np.zeros((3, 1))
    previous = np.zeros(3)
    saturated = 0
    for _ in range(60):
        model.body_in[...] = body
        model.command = model.ramp_one(setpoints.T)
        body = model.step().copy()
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


class _ReferenceDrive:
    """The traction model's documented step (module docstring, steps 2-6) as plain per-wheel
    array arithmetic, one robot per column: what the block-diagonal products must equal."""

    def __init__(self, config: RobotConfig, variation: RobotVariation, dt: float) -> None:
        from mavsoccer.envs.soccer.drive import wheel_jacobian

        m, j, r0 = config.mass, config.wheel_inertia, config.wheel_radius
        g_mat = wheel_jacobian(config)
        m_inv = np.diag([1.0 / m, 1.0 / m, 1.0 / config.inertia])
        a = np.asarray(config.wheel_angles, dtype=float)
        d_lat = np.stack([np.cos(a), np.sin(a), np.zeros(3)], axis=1)
        self.lat = np.eye(3) - config.roller_damping * dt * (m_inv @ d_lat.T @ d_lat)
        a_mat = g_mat @ m_inv @ g_mat.T + (r0**2 / (j + config.motor_gain * dt)) * np.eye(3)
        self.a_inv, self.g, self.push = np.linalg.inv(a_mat), g_mat, m_inv @ g_mat.T
        self.load = -(2 * config.com_height / (config.wheel_distance * GRAVITY * m * dt)) * (
            d_lat[:, :2] @ g_mat[:, :2].T)
        self.r = (r0 * variation.wheel_radius).T
        kp = config.motor_gain * variation.motor_gain.T
        j_eff = j + kp * dt
        self.keep, self.j, self.kp, self.j_eff, self.dt = j / j_eff, j, kp, j_eff, dt
        self.ki = config.motor_integral_gain * variation.motor_gain.T
        self.tau = config.motor_torque_limit * variation.motor_gain.T
        self.f0 = (1.0 + (2.0 / config.wheel_distance) * (variation.com_offset
                                                          @ d_lat[:, :2].T)).T
        self.l0 = (config.carpet_mu * variation.mu * (m * GRAVITY / 3) * dt).T
        n = variation.wheel_radius.shape[0]
        self.rims, self.integral, self.impulses = (np.zeros((3, n)) for _ in range(3))

    def step(self, body: np.ndarray, wheel_command: np.ndarray) -> np.ndarray:
        dt, r = self.dt, self.r
        c = wheel_command * r
        error = c - self.rims
        free = c - self.keep * error + self.integral  # the loop's free rim speed
        stick = self.a_inv @ (free - self.g @ (self.lat @ body))  # zero slip at the end
        limit = np.maximum(self.l0 * (self.f0 + self.load @ self.impulses), 0.0)
        impulse = np.clip(stick, -limit, limit)
        asked = (self.kp * dt / self.j_eff) * error + (
            self.kp * r * r * dt / (self.j * self.j_eff)) * impulse + self.integral
        rise_max = self.tau * r * dt / self.j
        rise = np.clip(asked, -rise_max, rise_max)
        rims = rise - (r * r / self.j) * impulse + self.rims
        self.integral = (self.integral - self.keep * (asked - rise)
                         + (self.ki * dt * dt / self.j_eff) * (c - rims))
        self.rims, self.impulses = rims, impulse
        return self.lat @ body + self.push @ impulse


@pytest.mark.parametrize("n", [2, 10])
def test_the_drive_products_equal_the_per_wheel_equations(n):
    """The model's two block-diagonal products (every robot's own radii, gains, grip and CoM
    folded in) give what the per-wheel equations give, step after step, through slip, the
    torque limit and the integral term, for robots that all differ."""
    dt = 1 / 120
    # A fast ramp and a weaker motor, so that both the carpet's bound and the torque limit act.
    config = replace(CONFIG, max_acceleration=50.0, motor_torque_limit=0.12)
    variation = draw_variation(replace(VariationConfig(), com_offset_std=0.003), n,
                               np.random.default_rng(n), config)
    model = TractionModel(config, variation, dt)
    reference = _ReferenceDrive(config, variation, dt)
    rng = np.random.default_rng(1)
    body = np.zeros((3, n))
    saturated = clipped = 0
    for k in range(240):
        if k % 40 == 0:
            setpoints = rng.uniform(-config.max_wheel_speed, config.max_wheel_speed, (3, n))
        model.body_in[...] = body
        model.advance_ramp(setpoints)
        command = model.wheel_command.copy()
        new = model.step().copy()
        expected = reference.step(body, command)
        np.testing.assert_allclose(new, expected, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(model.rim_speeds, reference.rims, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(model.impulses, reference.impulses, rtol=1e-9, atol=1e-15)
        saturated += int(np.any(np.abs(reference.impulses) >= 0.999 * reference.l0))
        clipped += int(np.any(np.abs(model._rises) >= 0.999 * model._rise_max))
        body = new + rng.normal(0.0, 0.01, (3, n))  # as if a contact had pushed the robots
    assert saturated > 10 and clipped > 10  # the clips were exercised
