"""The soccer world's two clocks, defined once: the camera's frame rate (one agent step per
frame) and the physics rate."""

__all__ = ["FRAME_HZ", "PHYSICS_HZ"]

# Pruter et al. (2007) Sect. 3.2: 30 camera frames/s, one agent step per frame.
FRAME_HZ = 30
# Physics steps per second, 4 per frame: a rate the traction model is tested stable at
# (``tests/envs/soccer/test_world_physics.py`` runs 120 and 240 Hz).
PHYSICS_HZ = 120
