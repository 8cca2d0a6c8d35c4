"""Reference equations of the rotary inverted pendulum (Furuta), independent of the plant.

The Quanser QUBE-Servo 2 rotary pendulum workbook's nonlinear equations, with
its parameters written out here (not read from blockbridge), state
``[theta, alpha, theta_dot, alpha_dot]``, alpha = 0 upright, input the motor
voltage through ``tau = km (V - km theta_dot) / Rm``::

    (mp Lr^2 + mp Lp^2/4 - mp Lp^2 cos^2(a)/4 + Jr) th'' - (mp Lp Lr cos(a)/2) a''
        + (mp Lp^2 sin(a) cos(a)/2) th' a' + (mp Lp Lr sin(a)/2) a'^2 = tau - Dr th'
    -(mp Lp Lr cos(a)/2) th'' + (Jp + mp Lp^2/4) a''
        - (mp Lp^2 cos(a) sin(a)/4) th'^2 - mp Lp g sin(a)/2 = -Dp a'

These are Lagrange's equations for T = 1/2 M11(a) th'^2 + M12(a) th' a' +
1/2 M22 a'^2, V = mp g Lp/2 cos(a), which fixes the signs: theta > 0
counterclockwise seen from above, alpha > 0 leaning the pendulum back against
the way a positive theta moves the arm's tip (the plant's convention).

The workbook treats the pendulum as a thin rod seen only in its swing plane:
it omits the pendulum's own inertia about the vertical when it leans
(Jp sin^2(a) th'^2 / 2 in T) and about its own axis. ``rigid_body=True`` adds
both (``axial`` is the own-axis inertia), giving the rigid-body model the ODE
plant integrates; the tests show how far apart the two are.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

Rhs = Callable[[float, np.ndarray], np.ndarray]

# The workbook's linear model at the upright (the numbers).
PUBLISHED_A21 = 149.2751
PUBLISHED_A31 = 261.6091
PUBLISHED_B = (0.0, 0.0, 49.7275, 49.1493)


@dataclass(frozen=True)
class FurutaParams:
    """The QUBE-Servo 2's parameters, SI units."""

    Rm: float = 8.4
    km: float = 0.042
    mr: float = 0.095
    Lr: float = 0.085
    Dr: float = 0.0015
    mp: float = 0.024
    Lp: float = 0.129
    Dp: float = 0.0005
    g: float = 9.81

    @property
    def Jr(self) -> float:  # noqa: N802  (the workbook's symbol)
        return self.mr * self.Lr**2 / 12.0

    @property
    def Jp(self) -> float:  # noqa: N802
        return self.mp * self.Lp**2 / 12.0


def rhs(p: FurutaParams, voltage: float = 0.0, *, rigid_body: bool = False, axial: float = 0.0) -> Rhs:
    """d/dt [theta, alpha, theta_dot, alpha_dot] at a constant voltage."""
    a_pp = p.mp * p.Lp**2 / 4.0  # mp (Lp/2)^2
    coupling = p.mp * p.Lp * p.Lr / 2.0
    lean = a_pp + (p.Jp if rigid_body else 0.0)  # inertia about the vertical gained as it leans
    own = axial if rigid_body else 0.0

    def f(_t: float, s: np.ndarray) -> np.ndarray:
        _theta, a, thd, ad = s
        sa, ca = np.sin(a), np.cos(a)
        tau = p.km * (voltage - p.km * thd) / p.Rm
        m11 = p.mp * p.Lr**2 + p.Jr + lean * sa**2 + own * ca**2
        m12 = -coupling * ca
        m22 = p.Jp + a_pp
        dm11 = 2.0 * (lean - own) * sa * ca  # d m11 / d alpha
        r1 = tau - p.Dr * thd - dm11 * thd * ad - coupling * sa * ad**2
        r2 = -p.Dp * ad + 0.5 * dm11 * thd**2 + p.mp * p.Lp * p.g * sa / 2.0
        det = m11 * m22 - m12 * m12
        thdd = (m22 * r1 - m12 * r2) / det
        add = (m11 * r2 - m12 * r1) / det
        return np.array([thd, ad, thdd, add])

    return f


def simulate(
    p: FurutaParams,
    x0: tuple[float, float, float, float],
    t: np.ndarray,
    voltage: float = 0.0,
    *,
    rigid_body: bool = False,
    axial: float = 0.0,
) -> np.ndarray:
    """The free (constant-voltage) response at times ``t``, rows = states."""
    sol = solve_ivp(
        rhs(p, voltage, rigid_body=rigid_body, axial=axial),
        (float(t[0]), float(t[-1])),
        list(x0),
        t_eval=t,
        rtol=1e-10,
        atol=1e-12,
        method="DOP853",
    )
    assert sol.success, sol.message
    return np.asarray(sol.y)


def linearize(
    p: FurutaParams, *, rigid_body: bool = False, axial: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """A (4x4) and B (4) of the equations at the upright, by central differences."""
    h = 1e-6
    f0 = rhs(p, 0.0, rigid_body=rigid_body, axial=axial)
    a = np.zeros((4, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        a[:, j] = (np.asarray(f0(0.0, e)) - np.asarray(f0(0.0, -e))) / (2 * h)
    fu = rhs(p, h, rigid_body=rigid_body, axial=axial)
    fd = rhs(p, -h, rigid_body=rigid_body, axial=axial)
    b = (np.asarray(fu(0.0, np.zeros(4))) - np.asarray(fd(0.0, np.zeros(4)))) / (2 * h)
    return a, b


def energy(p: FurutaParams, s: np.ndarray, *, rigid_body: bool = False, axial: float = 0.0) -> float:
    """Kinetic + potential energy of arm and pendulum, J (potential zero at the pivot)."""
    _theta, a, thd, ad = s
    lean = p.mp * p.Lp**2 / 4.0 + (p.Jp if rigid_body else 0.0)
    own = axial if rigid_body else 0.0
    m11 = p.mp * p.Lr**2 + p.Jr + lean * np.sin(a) ** 2 + own * np.cos(a) ** 2
    m12 = -p.mp * p.Lp * p.Lr * np.cos(a) / 2.0
    m22 = p.Jp + p.mp * p.Lp**2 / 4.0
    kinetic = 0.5 * m11 * thd**2 + m12 * thd * ad + 0.5 * m22 * ad**2
    return float(kinetic + p.mp * p.g * p.Lp / 2.0 * np.cos(a))
