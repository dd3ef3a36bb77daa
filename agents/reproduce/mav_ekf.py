"""Beard (2007) Figs. 10–11: actual vs EKF-estimated roll/pitch and north/east/course on the
chapter's test manoeuvre (``mavsoccer reproduce mav-ekf``).

The manoeuvre (Beard 2007, Sect. 3, pp. 181–182: ±20° pitch and ±30° roll commands for 13 s, then
level) is flown by the autopilot on the true state, as the chapter's "full state feedback" does, at
the Aerosonde's 25 m/s instead of the chapter's 10 m/s (the Aerosonde stalls at 10 m/s; Aviones'
airframe is not given). The cascaded EKFs (roll/pitch, then position/course) and the chapter's
model inversion (low-pass filters and the unaccelerated-flight accelerometer inversion) see the
same sensor readings. The paper prints no RMS errors, only the figures and the claims quoted in
the table; our RMS numbers stand beside those claims.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mavsoccer.agents.reproduce import Reproduction, Row
from mavsoccer.envs.mav.manoeuvre import FlightRecord, fly_test_manoeuvre, rms_errors

__all__ = ["run"]

_CLAIM_ATT = ("significant improvement over inversion and gyro integration; adequate for "
              "non-aggressive manoeuvres (Sect. 6.1, Fig. 10)")
_CLAIM_POS = "pn, pe visibly biased by the unmodelled GPS bias (Sect. 6.2, Fig. 11)"
_NO_RMS = "the paper prints no RMS numbers"


def _plot_attitude(rec: FlightRecord, out: Path, title: str) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 5.5), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, name, label in zip(axes, ("phi", "theta"), ("roll φ (deg)", "pitch θ (deg)"),
                               strict=True):
        ax.plot(rec.t, np.degrees(rec.truth[name]), "k-", lw=1.4, label="actual")
        ax.plot(rec.t, np.degrees(rec.estimates["ekf"][name]), "r--", lw=1.2, label="EKF")
        ax.plot(rec.t, np.degrees(rec.estimates["lpf"][name]), color="0.6", lw=0.8,
                label="model inversion")
        ax.set_ylim(-50, 50)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title(title, fontsize=10)
    axes[1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out)
    return out


def _plot_position(rec: FlightRecord, out: Path, title: str) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 7), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    start_n, start_e = rec.truth["pn"][0], rec.truth["pe"][0]
    for ax, name, label, offset, scale in (
        (axes[0], "pn", "north pn (m)", start_n, 1.0),
        (axes[1], "pe", "east pe (m)", start_e, 1.0),
        (axes[2], "chi", "course χ (deg)", 0.0, np.degrees(1.0)),
    ):
        ax.plot(rec.t, (rec.truth[name] - offset) * scale, "k-", lw=1.4, label="actual")
        ax.plot(rec.t, (rec.estimates["ekf"][name] - offset) * scale, "r--", lw=1.2,
                label="EKF")
        ax.plot(rec.t, (rec.estimates["lpf"][name] - offset) * scale, color="0.6", lw=0.8,
                label="low-pass GPS")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=8)
    axes[0].set_title(title, fontsize=10)
    axes[2].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out)
    return out


def _rows(label: str, ekf: dict[str, float], inv: dict[str, float]) -> list[Row]:
    return [
        Row(f"roll RMS, {label} (EKF / inversion)",
            f"{ekf['roll_rms_deg']:.2f}° / {inv['roll_rms_deg']:.1f}°", _CLAIM_ATT, _NO_RMS),
        Row(f"pitch RMS, {label} (EKF / inversion)",
            f"{ekf['pitch_rms_deg']:.2f}° / {inv['pitch_rms_deg']:.1f}°", _CLAIM_ATT, _NO_RMS),
        Row(f"course RMS, {label} (EKF / low-pass GPS)",
            f"{ekf['course_rms_deg']:.2f}° / {inv['course_rms_deg']:.1f}°",
            "χ tracked; plotted wrapped to ±180° (Fig. 11)", _NO_RMS),
        Row(f"north / east RMS, {label} (EKF)",
            f"{ekf['pn_rms_m']:.2f} m / {ekf['pe_rms_m']:.2f} m", _CLAIM_POS,
            _NO_RMS + "; ours carries the GPS Gauss–Markov bias (mavsim legacy noise)"),
        Row(f"north / east RMS, {label} (low-pass GPS)",
            f"{inv['pn_rms_m']:.1f} m / {inv['pe_rms_m']:.1f} m",
            "1 Hz GPS through a low-pass filter: sampled look, significant delay (Fig. 3)",
            _NO_RMS),
    ]


def run(out_dir: Path, quick: bool = False) -> Reproduction:
    """Fly the manoeuvre (30 s; 16 s if ``quick``), draw Figs. 10–11, tabulate RMS errors."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    duration = 16.0 if quick else 30.0
    tag = " [quick]" if quick else ""
    rec = fly_test_manoeuvre(seed=0, duration=duration, wind="none")
    ekf = rms_errors(rec.truth, rec.estimates["ekf"])
    inv = rms_errors(rec.truth, rec.estimates["lpf"])
    figures = [
        _plot_attitude(rec, out_dir / "mav_ekf_fig10_roll_pitch.png",
                       f"Fig. 10 — roll and pitch, actual vs EKF (Aerosonde, 25 m/s){tag}"),
        _plot_position(rec, out_dir / "mav_ekf_fig11_position_course.png",
                       f"Fig. 11 — north, east, course, actual vs EKF{tag}"),
    ]
    rows = [
        Row("manoeuvre", f"chapter schedule at 25 m/s, {duration:.0f} s, autopilot on truth",
            "same schedule at 10 m/s (Aviones)", "the Aerosonde stalls at 10 m/s"),
        *_rows("no wind", ekf, inv),
    ]
    if not quick:
        light = fly_test_manoeuvre(seed=0, duration=duration, wind="light")
        rows += _rows("light wind", rms_errors(light.truth, light.estimates["ekf"]),
                      rms_errors(light.truth, light.estimates["lpf"]))
    return Reproduction(
        name="mav-ekf",
        title="Beard 2007 Figs. 10–11: continuous-discrete EKF vs truth on the test manoeuvre",
        figures=figures,
        rows=rows,
    )
