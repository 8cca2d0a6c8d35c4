"""Reference equations of the double inverted pendulum on a cart, independent of the plant.

Lagrange's equations written out by hand for the mechanism in
python/blockbridge/plants/double_pendulum_cart.urdf, its parameters written
out here (a test checks the URDF holds them). Generalized coordinates are the
URDF's joint coordinates: the cart's position x (joint "slider", along +x),
the lower pole's angle q1 from the upright (joint "hinge1") and the upper
pole's angle q2 relative to the lower pole (joint "hinge2"), both positive
tipping the pole towards +x. State ``[x, q1, q2, x_dot, q1_dot, q2_dot]``,
input the force on the cart.

In the absolute angles a1 = q1, a2 = q1 + q2 of two uniform rods (centres of
mass c_i = L_i/2 from their lower ends, inertias I_i = m_i L_i^2/12)::

    T = 1/2 (M + m1 + m2) x'^2 + (m1 c1 + m2 L1) cos(a1) x' a1' + m2 c2 cos(a2) x' a2'
        + 1/2 (m1 c1^2 + I1 + m2 L1^2) a1'^2 + m2 L1 c2 cos(a1 - a2) a1' a2'
        + 1/2 (m2 c2^2 + I2) a2'^2
    V = g ((m1 c1 + m2 L1) cos(a1) + m2 c2 cos(a2))

and the generalized forces of the cart force F, the cart's viscous damping b
and the hinges' d1 (on q1) and d2 (on q2) mapped onto (x, a1, a2).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

Rhs = Callable[[float, np.ndarray], np.ndarray]

# (x, a1, a2) = T (x, q1, q2): the absolute angles from the joint coordinates.
_T = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0]])


@dataclass(frozen=True)
class DoublePendulumCartParams:
    """The URDF's parameters, SI units."""

    M: float = 0.5  # cart mass
    b: float = 0.1  # cart viscous damping, N s/m
    m1: float = 0.2  # lower pole mass
    L1: float = 0.6  # lower pole length
    d1: float = 0.001  # lower hinge damping, N m s/rad
    m2: float = 0.1  # upper pole mass
    L2: float = 0.4  # upper pole length
    d2: float = 0.001  # upper hinge damping, N m s/rad
    g: float = 9.81

    def undamped(self) -> DoublePendulumCartParams:
        """The same mechanism without damping (its energy is conserved)."""
        return DoublePendulumCartParams(self.M, 0.0, self.m1, self.L1, 0.0, self.m2, self.L2, 0.0, self.g)


def _terms(p: DoublePendulumCartParams, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mass matrix and the generalized forces (everything but M qdd) in joint coordinates."""
    c1, c2 = p.L1 / 2.0, p.L2 / 2.0
    i1, i2 = p.m1 * p.L1**2 / 12.0, p.m2 * p.L2**2 / 12.0
    x_dot = qd[0]
    a1, a2 = q[1], q[1] + q[2]
    a1d, a2d = qd[1], qd[1] + qd[2]
    k1 = p.m1 * c1 + p.m2 * p.L1
    k2 = p.m2 * c2
    k12 = p.m2 * p.L1 * c2
    mass = np.array(
        [
            [p.M + p.m1 + p.m2, k1 * np.cos(a1), k2 * np.cos(a2)],
            [k1 * np.cos(a1), p.m1 * c1**2 + i1 + p.m2 * p.L1**2, k12 * np.cos(a1 - a2)],
            [k2 * np.cos(a2), k12 * np.cos(a1 - a2), p.m2 * c2**2 + i2],
        ]
    )
    # Velocity-product terms (moved to the right-hand side) and gravity.
    forces = np.array(
        [
            k1 * np.sin(a1) * a1d**2 + k2 * np.sin(a2) * a2d**2 - p.b * x_dot,
            -k12 * np.sin(a1 - a2) * a2d**2 + p.g * k1 * np.sin(a1),
            k12 * np.sin(a1 - a2) * a1d**2 + p.g * k2 * np.sin(a2),
        ]
    )
    # Hinge damping acts on the joint coordinates themselves.
    joint_forces = np.array([0.0, -p.d1 * qd[1], -p.d2 * qd[2]])
    return _T.T @ mass @ _T, _T.T @ forces + joint_forces


def rhs(p: DoublePendulumCartParams, force: float = 0.0) -> Rhs:
    """d/dt [x, q1, q2, x_dot, q1_dot, q2_dot] at a constant cart force."""

    def f(_t: float, s: np.ndarray) -> np.ndarray:
        q, qd = np.asarray(s[:3]), np.asarray(s[3:])
        mass, forces = _terms(p, q, qd)
        forces = forces + np.array([force, 0.0, 0.0])
        return np.concatenate([qd, np.linalg.solve(mass, forces)])

    return f


def simulate(p: DoublePendulumCartParams, x0: list[float], t: np.ndarray, force: float = 0.0) -> np.ndarray:
    """The constant-force response at times ``t``, rows = states."""
    span = (float(t[0]), float(t[-1]))
    sol = solve_ivp(rhs(p, force), span, list(x0), t_eval=t, rtol=1e-10, atol=1e-12, method="DOP853")
    assert sol.success, sol.message
    return np.asarray(sol.y)


def linearize(p: DoublePendulumCartParams) -> tuple[np.ndarray, np.ndarray]:
    """The exact Jacobians A (6x6) and B (6) at the upright, at rest.

    There the velocity products vanish to first order, so
    M0 qdd = K q - D qd + e_x F with gravity's (destabilizing) stiffness K
    and the damping D.
    """
    c1, c2 = p.L1 / 2.0, p.L2 / 2.0
    k1, k2 = p.m1 * c1 + p.m2 * p.L1, p.m2 * c2
    mass, _ = _terms(p, np.zeros(3), np.zeros(3))
    # d(gravity forces)/d(x, a1, a2) at the upright, then onto joint coordinates.
    stiffness = _T.T @ np.diag([0.0, p.g * k1, p.g * k2]) @ _T
    damping = np.diag([p.b, p.d1, p.d2])
    inv = np.linalg.inv(mass)
    a = np.zeros((6, 6))
    a[:3, 3:] = np.eye(3)
    a[3:, :3] = inv @ stiffness
    a[3:, 3:] = -inv @ damping
    b = np.concatenate([np.zeros(3), inv @ np.array([1.0, 0.0, 0.0])])
    return a, b


def energy(p: DoublePendulumCartParams, s: np.ndarray) -> float:
    """Kinetic + potential energy, J (potential zero at the cart's pivot height)."""
    q, qd = np.asarray(s[:3]), np.asarray(s[3:])
    mass, _ = _terms(p, q, qd)
    c1, c2 = p.L1 / 2.0, p.L2 / 2.0
    a1, a2 = q[1], q[1] + q[2]
    potential = p.g * ((p.m1 * c1 + p.m2 * p.L1) * np.cos(a1) + p.m2 * c2 * np.cos(a2))
    return float(0.5 * qd @ mass @ qd + potential)
