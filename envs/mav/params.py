"""Aerosonde airframe constants as a frozen dataclass.

Every number is from mavsim ``parameters/aerosonde_parameters.py`` (R. W. Beard & T. W. McLain,
*Small Unmanned Aircraft*, 2012, companion code ``randybeard/mavsim_public`` at ``a514cf1``),
The inertia combinations Γ1…Γ8 and the roll/yaw moment
coefficients C_p_*, C_r_* are derived from them with the book's formulas (p. 36, p. 62).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["AEROSONDE", "AerosondeParams"]


@dataclass(frozen=True)
class AerosondeParams:
    """Mass, inertia, aerodynamic and propulsion data of the Aerosonde (mavsim
    ``parameters/aerosonde_parameters.py``)."""

    # Physical parameters (mavsim aerosonde_parameters.py).
    mass: float = 11.0
    Jx: float = 0.8244
    Jy: float = 1.135
    Jz: float = 1.759
    Jxz: float = 0.1204
    S_wing: float = 0.55
    b: float = 2.8956
    c: float = 0.18994
    S_prop: float = 0.2027
    rho: float = 1.2682
    e: float = 0.9
    # mavsim's current files use 9.81 (the legacy ones 9.8); the chap-4/5 check values need 9.81.
    gravity: float = 9.81

    # Longitudinal coefficients.
    C_L_0: float = 0.23
    C_D_0: float = 0.043
    C_m_0: float = 0.0135
    C_L_alpha: float = 5.61
    C_D_alpha: float = 0.03
    C_m_alpha: float = -2.74
    C_L_q: float = 7.95
    C_D_q: float = 0.0
    C_m_q: float = -38.21
    C_L_delta_e: float = 0.13
    C_D_delta_e: float = 0.0135
    C_m_delta_e: float = -0.99
    M: float = 50.0
    alpha0: float = 0.47
    epsilon: float = 0.16
    C_D_p: float = 0.0

    # Lateral coefficients.
    C_Y_0: float = 0.0
    C_ell_0: float = 0.0
    C_n_0: float = 0.0
    C_Y_beta: float = -0.98
    C_ell_beta: float = -0.13
    C_n_beta: float = 0.073
    C_Y_p: float = 0.0
    C_ell_p: float = -0.51
    C_n_p: float = 0.069
    C_Y_r: float = 0.0
    C_ell_r: float = 0.25
    C_n_r: float = -0.095
    C_Y_delta_a: float = 0.075
    C_ell_delta_a: float = 0.17
    C_n_delta_a: float = -0.011
    C_Y_delta_r: float = 0.19
    C_ell_delta_r: float = 0.0024
    C_n_delta_r: float = -0.069

    # Propulsion (McLain addendum motor/prop model).
    D_prop: float = 20.0 * 0.0254
    KV_rpm_per_volt: float = 145.0
    R_motor: float = 0.042
    i0: float = 1.5
    ncells: float = 12.0
    V_cell: float = 3.7
    C_Q2: float = -0.01664
    C_Q1: float = 0.004970
    C_Q0: float = 0.005230
    C_T2: float = -0.1079
    C_T1: float = -0.06044
    C_T0: float = 0.09357

    # Derived quantities, filled in __post_init__.
    AR: float = field(init=False)
    KV: float = field(init=False)
    KQ: float = field(init=False)
    V_max: float = field(init=False)
    gamma: float = field(init=False)
    gamma1: float = field(init=False)
    gamma2: float = field(init=False)
    gamma3: float = field(init=False)
    gamma4: float = field(init=False)
    gamma5: float = field(init=False)
    gamma6: float = field(init=False)
    gamma7: float = field(init=False)
    gamma8: float = field(init=False)
    C_p_0: float = field(init=False)
    C_p_beta: float = field(init=False)
    C_p_p: float = field(init=False)
    C_p_r: float = field(init=False)
    C_p_delta_a: float = field(init=False)
    C_p_delta_r: float = field(init=False)
    C_r_0: float = field(init=False)
    C_r_beta: float = field(init=False)
    C_r_p: float = field(init=False)
    C_r_r: float = field(init=False)
    C_r_delta_a: float = field(init=False)
    C_r_delta_r: float = field(init=False)

    def __post_init__(self) -> None:
        def put(name: str, value: float) -> None:
            object.__setattr__(self, name, value)

        Jx, Jy, Jz, Jxz = self.Jx, self.Jy, self.Jz, self.Jxz
        put("AR", self.b**2 / self.S_wing)
        kv = (1.0 / self.KV_rpm_per_volt) * 60.0 / (2.0 * math.pi)
        put("KV", kv)
        put("KQ", kv)
        put("V_max", self.V_cell * self.ncells)
        g = Jx * Jz - Jxz**2
        put("gamma", g)
        put("gamma1", Jxz * (Jx - Jy + Jz) / g)
        put("gamma2", (Jz * (Jz - Jy) + Jxz**2) / g)
        put("gamma3", Jz / g)
        put("gamma4", Jxz / g)
        put("gamma5", (Jz - Jx) / Jy)
        put("gamma6", Jxz / Jy)
        put("gamma7", ((Jx - Jy) * Jx + Jxz**2) / g)
        put("gamma8", Jx / g)
        for suffix in ("0", "beta", "p", "r", "delta_a", "delta_r"):
            ell = getattr(self, f"C_ell_{suffix}")
            n = getattr(self, f"C_n_{suffix}")
            put(f"C_p_{suffix}", self.gamma3 * ell + self.gamma4 * n)
            put(f"C_r_{suffix}", self.gamma4 * ell + self.gamma8 * n)

    @property
    def weight(self) -> float:
        """m g (N)."""
        return self.mass * self.gravity


AEROSONDE = AerosondeParams()
