"""Environment registration for mavsoccer.

Importing this package registers every environment with Gymnasium (and the 5v5 game with
PettingZoo's registry where the installed PettingZoo has one). Entry points are strings, so
this import stays light: pybullet, filterpy and the simulators load only when an env is made.

    import gymnasium as gym
    import mavsoccer.envs  # noqa: F401  (registers the ids)
    env = gym.make("mavsoccer/MAVWaypoint-v0")

or, without the import, ``gym.make("mavsoccer.envs:mavsoccer/MAVWaypoint-v0")``. Use that form
where envs are made in fresh processes that have not imported this package, e.g. SB3's
``make_vec_env("mavsoccer.envs:mavsoccer/OmniGoTo-v0", n_envs=4, vec_env_cls=SubprocVecEnv)``
(Gymnasium's own ``gym.make_vec(..., vectorization_mode="async")`` needs nothing extra).
"""

from __future__ import annotations

import gymnasium as gym

__all__ = [
    "ENV_IDS",
    "GYM_ENV_SPECS",
    "MAV_WAYPOINT",
    "OMNI_DRIVE",
    "OMNI_GOTO",
    "OMNI_NAVIGATE",
    "OMNI_SOCCER_5V5",
    "PARALLEL_ENV_ID",
    "SOCCER_ENV_IDS",
    "VECTOR_ENTRY_POINTS",
]

# The ids, defined here once; code that names an env imports them.
MAV_WAYPOINT = "mavsoccer/MAVWaypoint-v0"
OMNI_DRIVE = "mavsoccer/OmniDrive-v0"
OMNI_GOTO = "mavsoccer/OmniGoTo-v0"
OMNI_NAVIGATE = "mavsoccer/OmniNavigate-v0"
OMNI_SOCCER_5V5 = "mavsoccer/OmniSoccer5v5-v0"
PARALLEL_ENV_ID = "mavsoccer/Soccer5v5-v0"  # the PettingZoo game

# id -> entry point. No ``max_episode_steps``: every env truncates itself at its own time limit,
# which its keyword arguments set (``time_limit_s``, ``match_seconds``, ...) and which it needs
# to know to report episode metrics at the last step. A registry limit would silently cut an
# episode whose limit a user raised. ``gym.make(id, max_episode_steps=N)`` still adds one.
GYM_ENV_SPECS: dict[str, str] = {
    # 10 Hz agent; 300 s mission limit by default.
    MAV_WAYPOINT: "mavsoccer.envs.mav.waypoint_env:MAVWaypointEnv",
    # 30 Hz agent (one step per camera frame).
    OMNI_DRIVE: "mavsoccer.envs.soccer.drive_env:OmniDriveEnv",
    OMNI_GOTO: "mavsoccer.envs.soccer.goto_env:OmniGoToEnv",
    OMNI_NAVIGATE: "mavsoccer.envs.soccer.navigate_env:OmniNavigateEnv",
    OMNI_SOCCER_5V5: "mavsoccer.envs.soccer.soccer5v5_env:OmniSoccer5v5Env",
}

ENV_IDS: tuple[str, ...] = tuple(GYM_ENV_SPECS)
SOCCER_ENV_IDS: tuple[str, ...] = (OMNI_DRIVE, OMNI_GOTO, OMNI_NAVIGATE, OMNI_SOCCER_5V5)

# Envs with a batched implementation: ``gym.make_vec(id, num_envs=N)`` builds it (or with
# ``vectorization_mode="vector_entry_point"``); "sync" and "async" still stack single envs.
VECTOR_ENTRY_POINTS: dict[str, str] = {
    MAV_WAYPOINT: "mavsoccer.envs.mav.vector_env:MAVWaypointVectorEnv",
}

for _env_id, _entry_point in GYM_ENV_SPECS.items():
    if _env_id not in gym.registry:
        gym.register(id=_env_id, entry_point=_entry_point,
                     vector_entry_point=VECTOR_ENTRY_POINTS.get(_env_id))


def _register_pettingzoo() -> None:
    """Register the parallel 5v5 game with PettingZoo's registry (PettingZoo >= 1.27 only)."""
    try:
        import pettingzoo
    except ImportError:  # pragma: no cover - pettingzoo is a hard dependency
        return
    register = getattr(pettingzoo, "register", None)
    registry = getattr(pettingzoo, "parallel_registry", None)
    if register is None:
        return
    try:
        if registry is not None and PARALLEL_ENV_ID in registry:
            return
        register("parallel", PARALLEL_ENV_ID, "mavsoccer.envs.soccer:parallel_env")
    except Exception:  # pragma: no cover - a registry API we do not know; the constructor stays
        return


_register_pettingzoo()
