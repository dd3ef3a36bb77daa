"""The genetic-algorithm path planner of Pruter, Burchardt and Salomon (2007), Sect. 5.

A pure numpy core: a (mu + lambda) evolution over variable-length paths of at most three integer
way points, re-planned every camera frame from the previous population, and the agent
:class:`GANavigateAgent` that drives the ``OmniNavigate`` env with it (the core knows no env).

Frame and units. Positions are in metres in the field frame, origin at the field centre,
x along the field length. A chromosome stores its way points as *integers on a grid of*
``resolution`` *metres* (default 1 mm); the chapter used integer camera pixels of unknown size
(Pruter et al. 2007, Sect. 5 gives no pixel scale), so the grid is ours. Start and goal are not part
of the chromosome (Sect. 5.1, Fig. 24).

Cost (Eq. 6, an error to minimise), as implemented in :func:`path_costs`::

    f = sum of segment lengths  +  c_penalty * sum_o ceil( max(0, r_o - d_o) / resolution )

Decisions where Eq. 6 (Pruter et al. 2007, p. 218) leaves a gap:

* ``path_i`` are the lengths of the path's own segments (start -> w1 -> ... -> goal), one to four
  of them; Eq. 6's fixed sum to 4 is read as "up to 4".
* ``d_o`` is the *closest approach* of the whole path to obstacle o's centre (minimum over the
  segments), not a sum over segments. One term per obstacle is what Eq. 6's sum over collisions
  counts, and it makes the cost a property of the path's shape: an insert operator that adds a
  collinear way point (or a delete that removes one) changes nothing, whereas a per-segment sum
  would charge one penetration twice when a way point sits near an obstacle.
* ``r_o`` is the clearance radius: robot radius + obstacle radius + margin (defaults 0.09 +
  0.09 + 0.02 m; the SSL robot radius, RoboCup-SSL/ssl-rules).
* ``c_penalty`` = 2 x field length (Sect. 5.2), in metres per grid unit of penetration. The
  chapter measured the penetration in pixels; we measure it in grid units and round it *up*,
  so that any penetration at all costs at least 2 x field length. That makes the chapter's
  reading "f > 2 x field length means no collision-free path was found" exact for every
  colliding path (with a continuous sub-unit penetration it would not be). The converse needs
  a collision-free path shorter than 2 x field length, which every sensible route is;
  :attr:`GAPathPlanner.best_collision_free` reports collisions directly instead of by threshold.
* Operators: one crossover and six mutations in the spirit of Zheng et al. (IEEE T-RO 21(4),
  2005) as the chapter names them (single-gene change, exchange, insertion, deletion):
  ``perturb`` (move one way point by a Gaussian step), ``reset`` (put one way point anywhere in
  the field), ``exchange`` (swap two way points), ``insert`` (a new way point near the middle of
  a segment), ``delete`` (remove one way point), ``smooth`` (cut the corner at one way point by
  replacing it with two points on its adjacent segments). The operator probabilities, the
  crossover type, the initial population and the generations per frame are not given by the
  chapter; ours are the defaults of :class:`GAPlannerConfig`. Every offspring gets one mutation,
  drawn among the operators applicable to its length; crossover is one-point on each parent
  (cut points drawn independently, so the length may change), truncated to three way points.
* Every individual, parents included, is re-evaluated every frame against the moved obstacles
  and the moved start and goal (Sect. 5.6: otherwise a once-valid path is never changed).
* A start or goal inside an obstacle's clearance disc makes every path collide; the planner
  then still ranks the paths by penetration, which pushes the way points out of the disc.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from mavsoccer.baselines.navigation import NavigateAgentBase

__all__ = [
    "OPERATORS",
    "GANavigateAgent",
    "GAPathPlanner",
    "GAPlannerConfig",
    "applicable_operators",
    "crossover",
    "follow_path",
    "mutate",
    "path_costs",
    "segment_obstacle_distances",
]

# The six mutation operators, in the order of GAPlannerConfig.mutation_weights.
OPERATORS = ("perturb", "reset", "exchange", "insert", "delete", "smooth")
PERTURB, RESET, EXCHANGE, INSERT, DELETE, SMOOTH = range(6)


@dataclass(frozen=True)
class GAPlannerConfig:
    """Parameters of the planner. Lengths in metres."""

    mu: int = 2  # Pruter et al. 2007, Sect. 5.6: (2+20) strategy
    lam: int = 20  # ibid.; Table 1: up to 30 offspring fit a frame, 20 is safer
    max_waypoints: int = 3  # ibid., Sect. 5.1
    field_length: float = 5.0  # ibid., Sect. 1: the 5 m x 4 m field
    field_width: float = 4.0  # ibid.
    # Way points are kept this far inside the field edge (our choice: the robot radius, so that
    # a way point never asks the robot to overlap a wall; RoboCup-SSL/ssl-rules).
    wall_margin: float = 0.09
    resolution: float = 0.001  # our grid: 1 mm (the chapter used pixels of unknown size)
    clearance: float = 0.20  # r_o: robot 0.09 + obstacle 0.09 + margin 0.02 (ours)
    crossover_rate: float = 0.2  # ours (not given by the chapter)
    # perturb, reset, exchange, insert, delete, smooth; ours (not given by the chapter).
    mutation_weights: tuple[float, float, float, float, float, float] = (
        0.35, 0.10, 0.10, 0.20, 0.15, 0.10)
    perturb_sigma: float = 0.15  # ours: Gaussian step of the perturb operator
    insert_sigma: float = 0.30  # ours: scatter of a new way point about the segment midpoint
    generations_per_frame: int = 1  # Fig. 25 reads as one generation per time step

    def __post_init__(self) -> None:
        if self.mu < 1 or self.lam < 1:
            raise ValueError(f"mu and lam must be >= 1, got mu={self.mu}, lam={self.lam}")
        if self.max_waypoints < 1:
            raise ValueError(f"max_waypoints must be >= 1, got {self.max_waypoints}")
        if min(self.field_length, self.field_width, self.resolution) <= 0:
            raise ValueError("field_length, field_width and resolution must be positive")
        if not 0 <= 2 * self.wall_margin < min(self.field_length, self.field_width):
            raise ValueError(f"wall_margin {self.wall_margin} leaves no room in the field")
        if self.clearance < 0:
            raise ValueError(f"clearance must be >= 0, got {self.clearance}")
        if not 0 <= self.crossover_rate <= 1:
            raise ValueError(f"crossover_rate must be in [0, 1], got {self.crossover_rate}")
        weights = np.asarray(self.mutation_weights, dtype=float)
        if weights.shape != (6,) or np.any(weights < 0) or weights[[PERTURB, INSERT]].min() <= 0:
            raise ValueError("mutation_weights: six non-negative weights, perturb and insert > 0")
        if self.generations_per_frame < 1:
            raise ValueError("generations_per_frame must be >= 1")

    @property
    def penalty(self) -> float:
        """c_penalty = 2 x field length (Pruter et al. 2007, Sect. 5.2), metres per grid unit."""
        return 2.0 * self.field_length

    @property
    def grid_bounds(self) -> tuple[int, int, int, int]:
        """Inclusive integer bounds (x_min, x_max, y_min, y_max) of a way point, grid units."""
        hx = int(np.floor((self.field_length / 2 - self.wall_margin) / self.resolution))
        hy = int(np.floor((self.field_width / 2 - self.wall_margin) / self.resolution))
        return -hx, hx, -hy, hy


def segment_obstacle_distances(nodes: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
    """Distance from each obstacle centre to each segment of each polyline.

    ``nodes`` (P, S+1, 2) are P polylines of S segments; ``obstacles`` (K, 2). Returns (P, S, K).
    A zero-length segment is a point.
    """
    p0 = nodes[:, :-1, None, :]  # (P, S, 1, 2)
    seg = nodes[:, 1:, None, :] - p0  # (P, S, 1, 2)
    rel = obstacles[None, None, :, :] - p0  # (P, S, K, 2)
    seg_sq = seg[..., 0] ** 2 + seg[..., 1] ** 2  # (P, S, 1)
    dot = rel[..., 0] * seg[..., 0] + rel[..., 1] * seg[..., 1]  # (P, S, K)
    t = np.clip(dot / np.where(seg_sq > 0, seg_sq, 1.0), 0.0, 1.0)
    dx = rel[..., 0] - t * seg[..., 0]
    dy = rel[..., 1] - t * seg[..., 1]
    return np.sqrt(dx * dx + dy * dy)


def _polylines(start: np.ndarray, goal: np.ndarray, waypoints: np.ndarray,
               n_waypoints: np.ndarray) -> np.ndarray:
    """(P, M+2, 2) nodes start, w_1..w_n, goal, padded with the goal (zero-length segments);
    ``start`` and ``goal`` (2,) or one per path (P, 2)."""
    n_pop, m = waypoints.shape[:2]
    used = np.arange(m)[None, :] < n_waypoints[:, None]
    nodes = np.empty((n_pop, m + 2, 2))
    nodes[:, 0] = start
    nodes[:, 1:-1] = np.where(used[..., None], waypoints,
                              np.asarray(goal, dtype=float).reshape(-1, 1, 2))
    nodes[:, -1] = goal
    return nodes


def path_costs(start: np.ndarray, goal: np.ndarray, waypoints: np.ndarray,
               n_waypoints: np.ndarray, obstacles: np.ndarray, clearance: float | np.ndarray,
               penalty: float, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. 6 for a batch of paths (see the module docstring for the decisions).

    ``waypoints`` (P, M, 2) in metres, of which the first ``n_waypoints[p]`` are used, from
    ``start`` to ``goal`` ((2,), or one per path (P, 2)); ``obstacles`` (K, 2) in metres (K may
    be 0); ``clearance`` r_o, scalar, (K,) or one row per path (P, K) (0: the obstacle does not
    count for that path).
    Returns ``(cost, length, penetration_units)``: (P,), (P,) metres and (P, K) the penetration
    of each obstacle's clearance disc in whole grid units (0 when clear).
    """
    nodes = _polylines(start, goal, waypoints, n_waypoints)
    steps = np.diff(nodes, axis=1)
    length = np.sqrt(steps[..., 0] ** 2 + steps[..., 1] ** 2).sum(axis=1)
    if obstacles.shape[0] == 0:
        return length, length, np.zeros((nodes.shape[0], 0), dtype=np.int64)
    closest = segment_obstacle_distances(nodes, obstacles).min(axis=1)  # (P, K)
    depth = (clearance - closest) / resolution
    # Round up to whole grid units; the tiny tolerance keeps a path that exactly grazes the
    # disc (d == r_o up to rounding) clear.
    units = np.ceil(np.maximum(depth - 1e-9, 0.0)).astype(np.int64)
    return length + penalty * units.sum(axis=1), length, units


def crossover(pts_a: np.ndarray, n_a: np.ndarray, pts_b: np.ndarray, n_b: np.ndarray,
              rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """One-point crossover of variable-length paths: the head of a, the tail of b.

    Cut points ``c_a`` in [0, n_a] and ``c_b`` in [0, n_b] are drawn independently; the child
    is a[:c_a] + b[c_b:], truncated to the chromosome's M slots. Arrays (B, M, 2) int, (B,).
    """
    batch, m = pts_a.shape[:2]
    u = rng.random((2, batch))
    cut_a = np.floor(u[0] * (n_a + 1)).astype(np.int64)
    cut_b = np.floor(u[1] * (n_b + 1)).astype(np.int64)
    slot = np.arange(m)[None, :]
    idx_b = np.clip(cut_b[:, None] + slot - cut_a[:, None], 0, m - 1)
    tail = np.take_along_axis(pts_b, idx_b[..., None], axis=1)
    child = np.where((slot < cut_a[:, None])[..., None], pts_a, tail)
    return child, np.minimum(cut_a + n_b - cut_b, m)


def _shift_in(pts: np.ndarray, at: np.ndarray, count: int) -> np.ndarray:
    """Copy of ``pts`` with ``count`` empty slots opened at slot ``at`` (later slots move on)."""
    slot = np.arange(pts.shape[1])[None, :]
    idx = np.where(slot < at[:, None], slot, np.maximum(slot - count, 0))
    return np.take_along_axis(pts, idx[..., None], axis=1)


def mutate(pts: np.ndarray, n: np.ndarray, ops: np.ndarray, start: np.ndarray, goal: np.ndarray,
           rng: np.random.Generator, config: GAPlannerConfig) -> tuple[np.ndarray, np.ndarray]:
    """Apply operator ``ops[i]`` (an index into :data:`OPERATORS`) to path i.

    ``pts`` (B, M, 2) integer grid coordinates, ``n`` (B,) way-point counts, ``start`` and
    ``goal`` (2,) in grid units (floats). Every operator must be applicable to its path
    (see :func:`applicable_operators`). Returns new arrays; the results are clipped to the
    field's grid bounds.
    """
    batch, m = pts.shape[:2]
    res = config.resolution
    x_lo, x_hi, y_lo, y_hi = config.grid_bounds
    u = rng.random((4, batch))
    g = rng.standard_normal((batch, 2))
    rows = np.arange(batch)
    slot = np.minimum(np.floor(u[0] * n).astype(np.int64), np.maximum(n - 1, 0))
    out = pts.copy()
    n_out = n.copy()

    sel = ops == PERTURB
    out[rows[sel], slot[sel]] += np.rint(g[sel] * (config.perturb_sigma / res)).astype(np.int64)

    sel = ops == RESET
    if sel.any():
        out[rows[sel], slot[sel], 0] = np.floor(x_lo + u[1, sel] * (x_hi - x_lo + 1))
        out[rows[sel], slot[sel], 1] = np.floor(y_lo + u[2, sel] * (y_hi - y_lo + 1))

    sel = ops == EXCHANGE
    if sel.any():
        first = slot[sel]
        nn = n[sel]
        second = (first + 1 + np.floor(u[1, sel] * (nn - 1)).astype(np.int64)) % np.maximum(nn, 1)
        r = rows[sel]
        out[r, first], out[r, second] = pts[r, second], pts[r, first]

    # Nodes of each path as floats: node 0 = start, node k = w_k, node n+1 = goal.
    nodes = np.empty((batch, m + 2, 2))
    nodes[:, 0] = start
    nodes[:, 1:-1] = pts
    nodes[rows, n + 1] = goal

    sel = ops == INSERT
    if sel.any():
        r = rows[sel]
        seg = np.minimum(np.floor(u[1, sel] * (n[sel] + 1)).astype(np.int64), n[sel])
        mid = 0.5 * (nodes[r, seg] + nodes[r, seg + 1])
        new = np.rint(mid + g[sel] * (config.insert_sigma / res)).astype(np.int64)
        shifted = _shift_in(pts[sel], seg, 1)
        shifted[np.arange(r.size), seg] = new
        out[r] = shifted
        n_out[r] += 1

    sel = ops == DELETE
    if sel.any():
        r = rows[sel]
        k = np.arange(m)[None, :]
        idx = np.where(k < slot[sel, None], k, np.minimum(k + 1, m - 1))
        out[r] = np.take_along_axis(pts[sel], idx[..., None], axis=1)
        n_out[r] -= 1

    sel = ops == SMOOTH
    if sel.any():
        r = rows[sel]
        j = slot[sel]
        corner = nodes[r, j + 1]
        before = nodes[r, j]
        after = nodes[r, j + 2]  # the next way point, or the goal when j is the last one
        # Cut points a quarter to a half of the way along each adjacent segment (ours).
        fa = 0.25 + 0.25 * u[2, sel, None]
        fb = 0.25 + 0.25 * u[3, sel, None]
        cut_a = np.rint(corner + fa * (before - corner)).astype(np.int64)
        cut_b = np.rint(corner + fb * (after - corner)).astype(np.int64)
        # Open one slot after the corner, then write the two cut points over corner and slot.
        shifted = _shift_in(pts[sel], j + 1, 1)
        ii = np.arange(r.size)
        shifted[ii, j] = cut_a
        shifted[ii, j + 1] = cut_b
        out[r] = shifted
        n_out[r] += 1

    np.clip(out[..., 0], x_lo, x_hi, out=out[..., 0])
    np.clip(out[..., 1], y_lo, y_hi, out=out[..., 1])
    return out, n_out


def applicable_operators(n: np.ndarray, max_waypoints: int) -> np.ndarray:
    """(B, 6) mask of the operators that can act on paths of ``n`` way points."""
    has = n >= 1
    room = n < max_waypoints
    return np.stack([has, has, n >= 2, room, has, has & room], axis=1)


class GAPathPlanner:
    """(mu + lambda) GA path planner, re-planning every frame from its previous population.

    ``rng`` is the only source of randomness: the same seed and the same calls give the same
    paths. Call :meth:`step` once per camera frame; it runs ``generations_per_frame``
    generations and returns the best path.
    """

    def __init__(self, config: GAPlannerConfig | None = None,
                 rng: np.random.Generator | None = None) -> None:
        self.config = config if config is not None else GAPlannerConfig()
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        self.rng = rng if rng is not None else np.random.default_rng()
        cfg = self.config
        weights = np.asarray(cfg.mutation_weights, dtype=float)
        self._weights = weights / weights.sum()
        self._pts = np.zeros((0, cfg.max_waypoints, 2), dtype=np.int64)
        self._n = np.zeros(0, dtype=np.int64)
        self._costs = np.zeros(0)
        self._penetration = np.zeros((0, 0), dtype=np.int64)
        self._start = np.zeros(2)
        self._goal = np.zeros(2)

    # -- state -------------------------------------------------------------------------------
    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Forget the population (the next :meth:`step` starts afresh); optionally reseed."""
        if rng is not None:
            self.rng = rng
        self._pts = self._pts[:0]
        self._n = self._n[:0]
        self._costs = self._costs[:0]

    @property
    def population(self) -> list[np.ndarray]:
        """The current parents' way points, best first, each (n, 2) in metres."""
        res = self.config.resolution
        return [self._pts[i, : self._n[i]] * res for i in range(self._n.size)]

    @property
    def costs(self) -> np.ndarray:
        """The parents' costs (Eq. 6) at the last frame, best first."""
        return self._costs.copy()

    @property
    def best_cost(self) -> float:
        return float(self._costs[0])

    @property
    def best_collision_free(self) -> bool:
        """Whether the best path keeps every obstacle's clearance at the last frame."""
        return bool(self._penetration.shape[1] == 0 or not self._penetration[0].any())

    @property
    def best_path(self) -> np.ndarray:
        """The best path at the last frame, (n+2, 2) metres: start, way points, goal."""
        way = self._pts[0, : self._n[0]] * self.config.resolution
        return np.vstack([self._start, way, self._goal])

    # -- planning ----------------------------------------------------------------------------
    def step(self, start: np.ndarray, goal: np.ndarray, obstacles: np.ndarray,
             clearance: float | np.ndarray | None = None) -> np.ndarray:
        """One frame: evolve from the previous population against the current scene.

        ``start``, ``goal`` (2,) and ``obstacles`` (K, 2) in metres, K <= anything (the chapter
        has at most 9); ``clearance`` overrides the config's r_o (scalar or (K,)). Returns the
        best path, (n+2, 2) metres, start and goal included.
        """
        cfg = self.config
        start = np.asarray(start, dtype=float).reshape(2)
        goal = np.asarray(goal, dtype=float).reshape(2)
        obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
        r_o = cfg.clearance if clearance is None else np.asarray(clearance, dtype=float)
        if not (np.all(np.isfinite(start)) and np.all(np.isfinite(goal))
                and np.all(np.isfinite(obstacles))):
            raise ValueError("GAPathPlanner.step: start, goal and obstacles must be finite")
        self._start, self._goal = start, goal
        if self._n.size == 0:
            self._initialise()
        for _ in range(cfg.generations_per_frame):
            self._generation(start, goal, obstacles, r_o)
        return self.best_path

    def _initialise(self) -> None:
        """The straight line plus mu - 1 one-way-point paths drawn uniformly (ours)."""
        cfg = self.config
        x_lo, x_hi, y_lo, y_hi = cfg.grid_bounds
        pts = np.zeros((cfg.mu, cfg.max_waypoints, 2), dtype=np.int64)
        n = np.ones(cfg.mu, dtype=np.int64)
        n[0] = 0
        pts[:, 0, 0] = self.rng.integers(x_lo, x_hi + 1, size=cfg.mu)
        pts[:, 0, 1] = self.rng.integers(y_lo, y_hi + 1, size=cfg.mu)
        pts[0] = 0
        self._pts, self._n = pts, n

    def _generation(self, start: np.ndarray, goal: np.ndarray, obstacles: np.ndarray,
                    r_o: float | np.ndarray) -> None:
        cfg, rng = self.config, self.rng
        res = cfg.resolution
        n_par = self._n.size
        parents = rng.integers(n_par, size=(2, cfg.lam))
        child, n_child = self._pts[parents[0]], self._n[parents[0]]
        if cfg.crossover_rate > 0:
            do_cross = rng.random(cfg.lam) < cfg.crossover_rate
            if do_cross.any():
                mixed, n_mixed = crossover(child[do_cross], n_child[do_cross],
                                           self._pts[parents[1, do_cross]],
                                           self._n[parents[1, do_cross]], rng)
                child[do_cross], n_child[do_cross] = mixed, n_mixed
        # One mutation per child, drawn among the operators applicable to its length.
        weights = self._weights[None, :] * applicable_operators(n_child, cfg.max_waypoints)
        cum = np.cumsum(weights, axis=1)
        ops = (rng.random(cfg.lam)[:, None] * cum[:, -1:] >= cum).sum(axis=1)
        child, n_child = mutate(child, n_child, ops, start / res, goal / res, rng, cfg)

        pts = np.concatenate([self._pts, child])
        n = np.concatenate([self._n, n_child])
        costs, _, units = path_costs(start, goal, pts * res, n, obstacles, r_o, cfg.penalty, res)
        keep = np.argsort(costs, kind="stable")[: cfg.mu]
        self._pts, self._n = pts[keep], n[keep]
        self._costs, self._penetration = costs[keep], units[keep]


# -- the OmniNavigate agent -----------------------------------------------------------------------


class GANavigateAgent(NavigateAgentBase):
    """``ga_navigate``: the planner as an agent for ``OmniNavigate-v0``.

    Every frame (one generation of the (2+20) planner, Sect. 5.6) the population evolves from
    the previous frame's against the camera's obstacles (``info["vision"]["others"]``, never
    the truth), from the own pose predicted through the latency to the goal. The path follower
    drives at the cruise speed towards the first node of the best path farther than ``reach_m``
    and slows down along the rest of the path to stop at the goal (``NavigateAgentBase``).

    Seeing through the latency: the own pose is predicted as ``NavigateAgentBase`` predicts it
    (the chapter's dead reckoning); each obstacle is placed where its camera velocity carries it
    by the time the new command acts, plus a second disc where it will be ``lookahead_s`` later
    (while we pass). ``clearance_m`` is r_o: robot + obstacle radius (0.18 m) plus a margin for
    what the prediction gets wrong. The planner's generator is seeded by ``reset(seed)``.
    """

    # What a gain schedule scales (``NavigateAgentBase.command``): the cruise speed, the
    # clearance r_o the planner keeps, and how far ahead the obstacles' second discs sit.
    gain_groups = (("cruise_speed",), ("clearance_m",), ("lookahead_s",))

    def __init__(self, env: Any, config: GAPlannerConfig | None = None,
                 clearance_m: float = 0.30, lookahead_s: float = 0.4, reach_m: float = 0.15,
                 **kwargs: Any) -> None:
        super().__init__(env, **kwargs)
        field = env.unwrapped.config.field
        if config is None:
            config = GAPlannerConfig(field_length=field.length, field_width=field.width,
                                     clearance=clearance_m)
        if lookahead_s < 0 or reach_m < 0:
            raise ValueError("lookahead_s and reach_m must be >= 0")
        self.config = config
        self.clearance_m = float(config.clearance)
        self.lookahead_s = float(lookahead_s)
        self.reach_m = float(reach_m)
        self.planner = GAPathPlanner(config, np.random.default_rng(0))
        self.path = np.zeros((2, 2))

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.planner.reset(np.random.default_rng(seed))

    def velocity(self, position: np.ndarray, goal: np.ndarray,
                 obstacles: np.ndarray) -> np.ndarray:
        if self.lookahead_s > 0 and obstacles.shape[0]:
            ahead = obstacles + self.last_obstacle_velocities * self.lookahead_s
            obstacles = np.vstack([obstacles, ahead])
        path = self.planner.step(position, goal, obstacles, self.clearance_m)
        self.path = path
        return follow_path(path, self.reach_m, self.speed_limit)


def follow_path(path: np.ndarray, reach_m: float, speed_limit: Any) -> np.ndarray:
    """World velocity (2,) towards the first node of ``path`` (start first) farther than
    ``reach_m`` from the start, at ``speed_limit(remaining path length)``."""
    position = path[0]
    nodes = path[1:]
    gaps = np.hypot(nodes[:, 0] - position[0], nodes[:, 1] - position[1])
    far = gaps > reach_m
    k = int(np.argmax(far)) if far.any() else nodes.shape[0] - 1
    legs = np.hypot(*np.diff(nodes[k:], axis=0).T) if nodes.shape[0] - k > 1 else np.zeros(0)
    remaining = float(gaps[k] + legs.sum())
    if gaps[k] < 1e-9:
        return np.zeros(2)
    return (nodes[k] - position) * (speed_limit(remaining) / float(gaps[k]))
