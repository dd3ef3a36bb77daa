"""The feed-forward latency predictor of Pruter, Burchardt and Salomon (2007), Sect. 3.3.

A network with one hidden layer of logistic units that predicts the robot's pose ``horizon``
frames ahead (7 frames = 234 ms at 30 fps, Sect. 3.2) from the poses of the two previous frames
and the target pose, all relative to the current pose. Trained by batch gradient descent on
E = 1/2 sum_p sum_i (o_i - t_i)^2 (Eq. 4, 5). The pattern coding helpers and the model's
``.npz`` storage (``save_mlp``, ``load_mlp``) live here too.

Decisions where the chapter (Pruter et al. 2007, Sect. 3.3 and 4.3) leaves a gap: input
scaling, the orientation encoding, the train/test split and the iteration cap:

* Relative coding: every pose is expressed in the frame of the current pose (origin at the
  robot, x along its heading): (dx, dy) rotated by -theta_now and d_theta wrapped to [-pi, pi).
  That is the chapter's "the origin is the robot's current position" plus the rotation, which
  makes the coding invariant to a rigid motion of the whole scene. Orientation is one wrapped
  angle per pose, which keeps the chapter's 9 inputs (sin/cos would make 12).
* Input order: pose at t-1, pose at t-2, target pose (3 values each), then any extra inputs
  (e.g. the commands still in flight, a variant the chapter does not have).
* Output: 3 values, the pose ``horizon`` frames ahead, relative to the current pose.
* Scaling: inputs and targets are standardised per component with the mean and standard
  deviation of the training set (stored in the model). The output units are *linear* by
  default: a relative future pose is signed and unbounded, and a linear output needs no assumed
  target range, whereas the chapter's logistic output would need targets squeezed into (0, 1)
  by a range we would have to guess. ``output="logistic"`` is available: targets are then mapped
  affinely from their training range onto [0.1, 0.9]. Hidden units are logistic as in the
  chapter. Each layer has a bias (a constant-1 unit).
* Training: batch gradient descent with the chapter's eta = 1/2000 on the *summed* error over
  the patterns (so with 800 patterns the step is 0.4 per unit of mean gradient), at most 10,000
  iterations; ``tol`` > 0 stops earlier when the relative drop of E per iteration falls below
  it (the chapter's "until the error stagnates"). With standardised patterns this step is near
  the edge of stability: on our synthetic latency data E falls smoothly for ~1,900 iterations,
  then oscillates (single steps up by as much as 15 %) while still drifting down, so the last
  iterate can be well above the best. So, reading the chapter's "until the error is minimal",
  ``keep_best`` (default) returns the weights of the lowest training error seen. The split
  800 train / 400 test is read from Sect. 3.3's "800 plus 400". Weights start uniform in
  +-1/sqrt(fan_in) (ours).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "MLPPredictor",
    "decode_prediction",
    "encode_input",
    "encode_target",
    "load_mlp",
    "make_patterns",
    "relative_pose",
    "save_mlp",
    "wrap_angle",
]

HORIZON = 7  # Pruter et al. 2007, Sect. 3.2: 7 frames = 234 ms at 30 fps


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Angle wrapped to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def relative_pose(pose: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``pose`` (..., 3) = (x, y, theta) in the frame of ``reference`` (..., 3)."""
    pose = np.asarray(pose, dtype=float)
    reference = np.asarray(reference, dtype=float)
    dx = pose[..., 0] - reference[..., 0]
    dy = pose[..., 1] - reference[..., 1]
    c, s = np.cos(reference[..., 2]), np.sin(reference[..., 2])
    return np.stack([c * dx + s * dy, -s * dx + c * dy,
                     wrap_angle(pose[..., 2] - reference[..., 2])], axis=-1)


def absolute_pose(relative: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Inverse of :func:`relative_pose`."""
    relative = np.asarray(relative, dtype=float)
    reference = np.asarray(reference, dtype=float)
    c, s = np.cos(reference[..., 2]), np.sin(reference[..., 2])
    x = reference[..., 0] + c * relative[..., 0] - s * relative[..., 1]
    y = reference[..., 1] + s * relative[..., 0] + c * relative[..., 1]
    return np.stack([x, y, wrap_angle(reference[..., 2] + relative[..., 2])], axis=-1)


def encode_input(previous_poses: np.ndarray, current_pose: np.ndarray, target_pose: np.ndarray,
                 extra: np.ndarray | None = None) -> np.ndarray:
    """The network input: poses at t-1, t-2 and the target, relative to the current pose.

    ``previous_poses`` (..., 2, 3) ordered [t-2, t-1]; ``current_pose`` and ``target_pose``
    (..., 3); ``extra`` (..., E) appended unchanged (the caller makes it frame-free, e.g. body-
    frame commands). Returns (..., 9 + E).
    """
    previous_poses = np.asarray(previous_poses, dtype=float)
    current = np.asarray(current_pose, dtype=float)
    parts = [relative_pose(previous_poses[..., 1, :], current),
             relative_pose(previous_poses[..., 0, :], current),
             relative_pose(target_pose, current)]
    if extra is not None:
        parts.append(np.asarray(extra, dtype=float))
    return np.concatenate(parts, axis=-1)


def encode_target(future_pose: np.ndarray, current_pose: np.ndarray) -> np.ndarray:
    """The training target: the future pose relative to the current pose, (..., 3)."""
    return relative_pose(future_pose, current_pose)


def decode_prediction(output: np.ndarray, current_pose: np.ndarray) -> np.ndarray:
    """The network output (relative future pose) back in the field frame, (..., 3)."""
    return absolute_pose(output, current_pose)


def make_patterns(poses: np.ndarray, targets: np.ndarray, horizon: int = HORIZON,
                  extra: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Sliding-window patterns from one trajectory.

    ``poses`` (T, 3) one per frame, ``targets`` (T, 3) the target pose in force at each frame,
    ``extra`` (T, E) optional. Pattern t (for 2 <= t < T - horizon) codes frames t-2, t-1, t and
    target t, and its target is the pose at t + horizon. Returns X (N, 9 + E), Y (N, 3).
    """
    poses = np.asarray(poses, dtype=float)
    targets = np.asarray(targets, dtype=float)
    t = np.arange(2, poses.shape[0] - horizon)
    if t.size == 0:
        return np.zeros((0, 9 + (0 if extra is None else np.shape(extra)[1]))), np.zeros((0, 3))
    previous = np.stack([poses[t - 2], poses[t - 1]], axis=1)
    x = encode_input(previous, poses[t], targets[t],
                     None if extra is None else np.asarray(extra, dtype=float)[t])
    return x, encode_target(poses[t + horizon], poses[t])


def _logistic(z: np.ndarray) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-np.clip(z, -500.0, 500.0)))


@dataclass(eq=False)
class MLPPredictor:
    """n_inputs - n_hidden (logistic) - n_outputs (linear or logistic) network."""

    n_inputs: int = 9  # Pruter et al. 2007, Sect. 3.3
    n_hidden: int = 3  # ibid., Fig. 15: 3 hidden units suffice
    n_outputs: int = 3  # ibid.
    eta: float = 1.0 / 2000.0  # ibid.
    max_iterations: int = 10_000  # ibid.
    output: str = "linear"  # our decision, see the module docstring
    tol: float = 0.0  # relative drop of E per iteration below which training stops (0: never)
    keep_best: bool = True  # return the weights of the lowest training error (ours)
    w1: np.ndarray = field(init=False, repr=False)
    w2: np.ndarray = field(init=False, repr=False)
    error_history: list[float] = field(init=False, default_factory=list, repr=False)
    test_error_history: list[float] = field(init=False, default_factory=list, repr=False)

    def __post_init__(self) -> None:
        if self.n_inputs < 1 or self.n_outputs < 1:
            raise ValueError("n_inputs and n_outputs must be >= 1")
        if not 1 <= self.n_hidden <= 1000:
            raise ValueError(f"n_hidden must be >= 1, got {self.n_hidden}")
        if self.output not in ("linear", "logistic"):
            raise ValueError(f"output must be 'linear' or 'logistic', got {self.output!r}")
        if self.eta <= 0 or self.max_iterations < 0:
            raise ValueError("eta must be > 0 and max_iterations >= 0")
        # Weights with the bias in the last row; zero until init_weights/fit.
        self.w1 = np.zeros((self.n_inputs + 1, self.n_hidden))
        self.w2 = np.zeros((self.n_hidden + 1, self.n_outputs))
        self.x_mean = np.zeros(self.n_inputs)
        self.x_scale = np.ones(self.n_inputs)
        self.y_mean = np.zeros(self.n_outputs)  # linear: mean; logistic: offset
        self.y_scale = np.ones(self.n_outputs)

    # -- parameters --------------------------------------------------------------------------
    def init_weights(self, rng: np.random.Generator) -> None:
        """Uniform in +-1/sqrt(fan_in) (ours)."""
        self.w1 = rng.uniform(-1, 1, self.w1.shape) / np.sqrt(self.n_inputs + 1)
        self.w2 = rng.uniform(-1, 1, self.w2.shape) / np.sqrt(self.n_hidden + 1)

    def get_params(self) -> np.ndarray:
        return np.concatenate([self.w1.ravel(), self.w2.ravel()])

    def set_params(self, flat: np.ndarray) -> None:
        k = self.w1.size
        self.w1 = np.asarray(flat[:k], dtype=float).reshape(self.w1.shape).copy()
        self.w2 = np.asarray(flat[k:], dtype=float).reshape(self.w2.shape).copy()

    def fit_scaling(self, x: np.ndarray, y: np.ndarray) -> None:
        """Standardise inputs (and targets for a linear output; [0.1, 0.9] for a logistic one)."""
        self.x_mean = x.mean(axis=0)
        std = x.std(axis=0)
        self.x_scale = np.where(std > 1e-12, std, 1.0)
        if self.output == "linear":
            self.y_mean = y.mean(axis=0)
            std = y.std(axis=0)
            self.y_scale = np.where(std > 1e-12, std, 1.0)
        else:
            lo, hi = y.min(axis=0), y.max(axis=0)
            span = np.where(hi - lo > 1e-12, hi - lo, 1.0)
            # t_scaled = 0.1 + 0.8 (y - lo) / span  <=>  y = y_mean + y_scale * t_scaled
            self.y_scale = span / 0.8
            self.y_mean = lo - 0.1 * self.y_scale

    def scale_inputs(self, x: np.ndarray) -> np.ndarray:
        return (x - self.x_mean) / self.x_scale

    def scale_targets(self, y: np.ndarray) -> np.ndarray:
        return (y - self.y_mean) / self.y_scale

    # -- network -----------------------------------------------------------------------------
    def _forward(self, xs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Scaled inputs (N, n_inputs) -> hidden activations (N, h), scaled outputs (N, o)."""
        hidden = _logistic(xs @ self.w1[:-1] + self.w1[-1])
        out = hidden @ self.w2[:-1] + self.w2[-1]
        if self.output == "logistic":
            out = _logistic(out)
        return hidden, out

    def error(self, x: np.ndarray, y: np.ndarray) -> float:
        """E = 1/2 sum_p sum_i (o - t)^2 in the scaled target units (Eq. 4)."""
        _, out = self._forward(self.scale_inputs(np.asarray(x, dtype=float)))
        return 0.5 * float(np.sum((out - self.scale_targets(np.asarray(y, dtype=float))) ** 2))

    def gradient(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """dE/dw for all weights (flat, as :meth:`get_params`), by back-propagation."""
        xs = self.scale_inputs(np.asarray(x, dtype=float))
        ts = self.scale_targets(np.asarray(y, dtype=float))
        g1, g2, _ = self._backprop(xs, ts)
        return np.concatenate([g1.ravel(), g2.ravel()])

    def _backprop(self, xs: np.ndarray, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """(dE/dw1, dE/dw2, E) on scaled patterns."""
        hidden, out = self._forward(xs)
        diff = out - ts
        delta_out = diff * out * (1.0 - out) if self.output == "logistic" else diff
        g2 = np.vstack([hidden.T @ delta_out, delta_out.sum(axis=0)])
        delta_hidden = (delta_out @ self.w2[:-1].T) * hidden * (1.0 - hidden)
        g1 = np.vstack([xs.T @ delta_hidden, delta_hidden.sum(axis=0)])
        return g1, g2, 0.5 * float(np.sum(diff * diff))

    def fit(self, x: np.ndarray, y: np.ndarray, rng: np.random.Generator,
            x_test: np.ndarray | None = None, y_test: np.ndarray | None = None) -> MLPPredictor:
        """Batch gradient descent w <- w - eta grad E (Eq. 5) from fresh weights.

        Records the training error per iteration, before that iteration's step (and the test
        error, when test patterns are given) in ``error_history`` / ``test_error_history``.
        With ``keep_best`` the weights of the lowest training error are kept.
        """
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if x.ndim != 2 or x.shape[1] != self.n_inputs or y.shape != (x.shape[0], self.n_outputs):
            raise ValueError(f"MLPPredictor.fit: expected x (N, {self.n_inputs}) and y "
                             f"(N, {self.n_outputs}), got {x.shape} and {y.shape}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError("MLPPredictor.fit: patterns must be finite")
        self.fit_scaling(x, y)
        self.init_weights(rng)
        xs, ts = self.scale_inputs(x), self.scale_targets(y)
        test = None
        if x_test is not None and y_test is not None:
            test = (self.scale_inputs(np.asarray(x_test, dtype=float)),
                    self.scale_targets(np.asarray(y_test, dtype=float)))
        self.error_history, self.test_error_history = [], []
        previous = np.inf
        best = (np.inf, self.w1.copy(), self.w2.copy())
        for _ in range(self.max_iterations):
            g1, g2, err = self._backprop(xs, ts)
            self.error_history.append(err)
            if err < best[0]:
                best = (err, self.w1.copy(), self.w2.copy())
            if test is not None:
                _, out = self._forward(test[0])
                self.test_error_history.append(0.5 * float(np.sum((out - test[1]) ** 2)))
            if self.tol > 0 and previous - err < self.tol * previous:
                break
            previous = err
            self.w1 -= self.eta * g1
            self.w2 -= self.eta * g2
        if self.keep_best and self.max_iterations > 0:
            final = self._backprop(xs, ts)[2]
            if final > best[0]:
                self.w1, self.w2 = best[1], best[2]
        return self

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Outputs in target units for inputs (..., n_inputs) -> (..., n_outputs)."""
        x = np.asarray(x, dtype=float)
        flat = x.reshape(-1, self.n_inputs)
        _, out = self._forward(self.scale_inputs(flat))
        return (out * self.y_scale + self.y_mean).reshape(*x.shape[:-1], self.n_outputs)


def save_mlp(model: MLPPredictor, path: str | Path, **meta: Any) -> None:
    """Weights and scaling as a plain ``.npz`` (no pickle); ``meta`` adds scalar fields."""
    np.savez(Path(path), w1=model.w1, w2=model.w2, x_mean=model.x_mean, x_scale=model.x_scale,
             y_mean=model.y_mean, y_scale=model.y_scale, output=np.array(model.output),
             **{k: np.array(v) for k, v in meta.items()})


def load_mlp(path: str | Path) -> MLPPredictor:
    """The model ``save_mlp`` wrote."""
    data = np.load(Path(path), allow_pickle=False)
    w1, w2 = data["w1"], data["w2"]
    model = MLPPredictor(n_inputs=w1.shape[0] - 1, n_hidden=w1.shape[1],
                         n_outputs=w2.shape[1], output=str(data["output"]))
    model.w1, model.w2 = w1.copy(), w2.copy()
    for key in ("x_mean", "x_scale", "y_mean", "y_scale"):
        setattr(model, key, data[key].copy())
    return model
