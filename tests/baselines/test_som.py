"""The 1-D extended Kohonen map (Pruter et al. 2007, Sect. 2.3)."""

from __future__ import annotations

import numpy as np
import pytest

from mavsoccer.baselines.som import KohonenMap1D, ring_difference, runtime_wheel_speeds


def _known_factors(phi: np.ndarray) -> np.ndarray:
    """A smooth factor function of the direction: the nominal law plus a direction-dependent
    drift correction (the kind of curve the chapter's Fig. 5 shows)."""
    nominal = np.stack([np.sin(phi - np.pi / 3), np.sin(phi + np.pi / 3), np.sin(phi + np.pi)],
                       axis=-1)
    return nominal + 0.2 * np.stack([np.cos(2 * phi), np.sin(3 * phi), np.cos(phi + 1.0)],
                                    axis=-1)


@pytest.mark.parametrize("n", [1, 4, 32, 256])
def test_nodes_start_equidistant(n):
    som = KohonenMap1D(n)
    assert np.allclose(np.rad2deg(som.angles), np.arange(n) * 360.0 / n)


def test_learning_rate_schedule_and_stop():
    som = KohonenMap1D(32)
    expected = [0.3 * 0.5 ** (i // 30) for i in range(150)]
    assert [som.learning_rate(i) for i in range(150)] == expected
    rng = np.random.default_rng(0)
    phi = rng.uniform(0, 2 * np.pi, 50)
    som.fit(phi, _known_factors(phi), rng)
    assert som.eta_history == expected  # 150 iterations, then stop
    assert sorted(set(som.eta_history), reverse=True) == [0.3, 0.15, 0.075, 0.0375, 0.01875]


def test_one_update_follows_eq2_with_the_ring_neighbourhood():
    som = KohonenMap1D(8, n_iterations=1)
    angles0 = som.angles.copy()
    labels0 = np.zeros((8, 3))
    som.labels = labels0.copy()
    phi = np.deg2rad(3.0)  # winner: node 0 at 0 deg; ring neighbours 7 and 1
    target = np.array([1.0, -2.0, 0.5])
    som.fit(np.array([phi]), target[None, :], np.random.default_rng(0), init_labels=False)
    h = np.zeros(8)
    h[[7, 0, 1]] = [0.5, 1.0, 0.5]
    assert np.allclose(som.labels, 0.3 * h[:, None] * target[None, :])
    moved = (angles0 + 0.3 * h * ring_difference(phi, angles0)) % (2 * np.pi)
    assert np.allclose(som.angles, moved)
    assert som.angles[7] > angles0[7]  # node 7 (315 deg) moves forward across 360 toward 3 deg


def test_the_neighbourhood_shrinks_with_the_learning_rate_unless_held():
    """The chapter: eta and h "have to be decreased"; the neighbours' weight is halved with
    eta (0.5, 0.25, ...), or held at 0.5 with ``shrink_neighbourhood=False``."""
    shrinking, held = KohonenMap1D(32), KohonenMap1D(32, shrink_neighbourhood=False)
    assert [shrinking.neighbour_weight_at(i) for i in (0, 29, 30, 60, 149)] == [
        0.5, 0.5, 0.25, 0.125, 0.03125]
    assert {held.neighbour_weight_at(i) for i in range(150)} == {0.5}
    # A late update moves the winner's neighbours by eta x the shrunk weight.
    som = KohonenMap1D(8, n_iterations=31, train_angles=False)
    som.labels = np.zeros((8, 3))
    phi, target = np.array([np.deg2rad(3.0)]), np.array([[1.0, -2.0, 0.5]])
    som.fit(phi, target, np.random.default_rng(0), init_labels=False)
    winner = 1.0 - (1.0 - 0.3) ** 30 * (1.0 - 0.15)  # 30 steps at 0.3, one at 0.15
    neighbour = 1.0 - (1.0 - 0.15) ** 30 * (1.0 - 0.15 * 0.25)
    assert np.allclose(som.labels[0], winner * target[0])
    assert np.allclose(som.labels[[1, 7]], neighbour * target[0])


def test_a_shrinking_neighbourhood_keeps_a_sharp_correction_that_a_held_one_smooths():
    """Why the neighbourhood must shrink: 36 calibration directions of a correction with a
    bump about two nodes wide (a start that slips in a few directions only); the held weight
    pulls each label toward its neighbours' samples to the end and flattens it. Mean errors at
    the calibration directions and half-way between them (measured: 0.0056 and 0.0082
    shrinking, 0.0146 and 0.0164 held)."""
    phi = np.arange(36) * (2 * np.pi / 36)
    between = phi + np.pi / 36

    def correction(angle: np.ndarray) -> np.ndarray:
        bump = 0.3 * np.exp(-0.5 * (ring_difference(angle, 1.0) / 0.25) ** 2)
        return _known_factors(angle) + bump[..., None]

    errors = {}
    for shrink in (True, False):
        som = KohonenMap1D(32, shrink_neighbourhood=shrink).fit(
            phi, correction(phi), np.random.default_rng(3))
        errors[shrink] = np.array([np.abs(som.factors(a) - correction(a)).mean()
                                   for a in (phi, between)])
    assert np.all(errors[True] < 0.6 * errors[False]), errors


def test_the_map_reproduces_a_smooth_function_better_with_more_nodes():
    rng = np.random.default_rng(1)
    phi = rng.uniform(0, 2 * np.pi, 240)
    targets = _known_factors(phi)
    dense = np.linspace(0, 2 * np.pi, 721)
    errors = []
    for n in (4, 8, 16, 32):
        som = KohonenMap1D(n).fit(phi, targets, np.random.default_rng(2))
        residual = som.factors(dense) - _known_factors(dense)
        errors.append(float(np.sqrt(np.mean(residual**2))))
    # RMS error falls with every doubling of the node count, by an order of magnitude from 4
    # to 32 nodes (measured: 0.50, 0.18, 0.061, 0.018).
    assert errors == sorted(errors, reverse=True) and errors[-1] < errors[0] / 10


def test_wrap_around_at_zero_and_360_degrees():
    som = KohonenMap1D(4)
    som.labels = np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]])
    # 315 deg lies between node 3 (270 deg) and node 0 (360 = 0 deg): the mean of their labels.
    assert np.allclose(som.factors(np.deg2rad(315.0)), [1.5, 0, 0])
    assert np.allclose(som.factors(np.deg2rad(-45.0)), [1.5, 0, 0])
    # A trained map is continuous across 0/360.
    rng = np.random.default_rng(3)
    phi = rng.uniform(0, 2 * np.pi, 200)
    trained = KohonenMap1D(32).fit(phi, _known_factors(phi), rng)
    eps = 1e-6
    assert np.allclose(trained.factors(-eps), trained.factors(eps), atol=1e-4)
    assert np.allclose(trained.factors(2 * np.pi + 0.3), trained.factors(0.3))


def test_output_at_a_node_equals_its_label():
    rng = np.random.default_rng(4)
    phi = rng.uniform(0, 2 * np.pi, 200)
    som = KohonenMap1D(32).fit(phi, _known_factors(phi), rng)
    assert np.array_equal(som.factors(som.angles), som.labels)
    assert som.factors(np.zeros((5, 7))).shape == (5, 7, 3)


def test_runtime_law_and_determinism():
    rng = np.random.default_rng(5)
    phi = rng.uniform(0, 2 * np.pi, 100)
    a = KohonenMap1D(16).fit(phi, _known_factors(phi), np.random.default_rng(9))
    b = KohonenMap1D(16).fit(phi, _known_factors(phi), np.random.default_rng(9))
    assert np.array_equal(a.labels, b.labels) and np.array_equal(a.angles, b.angles)
    direction = np.array([0.1, 2.0])
    speed = np.array([1.5, 0.5])
    rotation = np.array([[0.2, 0.2, 0.2], [-0.1, -0.1, -0.1]])
    wheels = runtime_wheel_speeds(a, direction, speed, rotation)
    assert np.allclose(wheels, a.factors(direction) * speed[:, None] + rotation)


def test_bad_input_is_rejected():
    with pytest.raises(ValueError):
        KohonenMap1D(0)
    with pytest.raises(ValueError):
        KohonenMap1D(8).fit(np.array([np.nan]), np.zeros((1, 3)), np.random.default_rng(0))
