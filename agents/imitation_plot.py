"""The learning curve of an imitation run (``imitation.train_imitation``): each round's
student's goal difference per opponent, in its DAgger matches and, where the run chose among
its rounds (``imitation.select_round``), in the validation matches."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_rounds"]


def plot_rounds(history: Sequence[dict[str, Any]], out: Path,
                selection: dict[str, Any] | None = None) -> Path:
    """Goal difference a match per opponent of each round's student: in the DAgger matches it
    played (round k's matches are played by the student of round k - 1), with ``selection`` on
    the validation matches too (the chosen round marked); the teacher's own level dotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    opponents = sorted({k.removeprefix("teacher vs ") for h in history for k in h["goal_diff"]})
    for opponent in opponents:
        teacher = history[0]["goal_diff"].get(f"teacher vs {opponent}")
        played = [(int(h["round"]) - 1, h["goal_diff"][opponent]) for h in history[1:]
                  if opponent in h["goal_diff"]]
        line, = ax.plot([k for k, _ in played], [v for _, v in played], marker="o",
                        label=f"vs {opponent}: its DAgger matches")
        if teacher is not None:
            ax.axhline(teacher, color=line.get_color(), lw=0.8, ls=":",
                       label=f"vs {opponent}: the teacher")
        if selection:
            rounds = sorted(selection["goal_diff"], key=int)
            ax.plot([int(k) for k in rounds],
                    [selection["goal_diff"][k].get(opponent, np.nan) for k in rounds],
                    ls="--", marker="s", color=line.get_color(),
                    label=f"vs {opponent}: validation matches")
    if selection:
        ax.axvline(selection["round"], color="0.3", lw=0.8, ls="-.",
                   label=f"chosen: round {selection['round']}")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xticks(sorted({int(h["round"]) for h in history}))
    ax.set_xlabel("student after round k (0: behaviour cloning; then DAgger)")
    ax.set_ylabel("goal difference a match")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    ax.set_title("Imitation of scripted_team", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
