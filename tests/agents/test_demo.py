"""The match GIF (moved here from the renderer: playing a match is an agent's business)."""

from __future__ import annotations

import numpy as np

from mavsoccer.agents.demo import record_match_gif


def _still(env):
    def policy(observations: dict, infos: dict) -> dict:
        return {agent: np.zeros(5, dtype=np.float32) for agent in observations}

    return policy


def test_match_gif_is_small(tmp_path) -> None:
    path = record_match_gif(tmp_path / "match.gif", _still, _still, seconds=1.0, seed=0)
    data = path.read_bytes()
    assert data[:6] in (b"GIF87a", b"GIF89a")
    assert len(data) < 2_000_000
    from PIL import Image

    with Image.open(path) as im:
        assert im.n_frames >= 10
