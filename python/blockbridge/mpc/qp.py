"""The MPC's quadratic program, in OSQP's sparse form, assembled once with scipy.sparse.

The states are variables (OSQP's documented MPC pattern, "sparse" rather than
"condensed"), and the moves are pre-stabilized by the LQR gain K of the same
weights: u_k = v_k - K x_k, and the QP decides the corrections v_k. The
predicted states then evolve by A - B K, which is stable, instead of A (the
cart-pole's is unstable), so the prediction over a long horizon does not blow
up and ADMM converges in a fraction of the iterations; the optimum is the
same QP's in other coordinates (u is a linear change of variables). For the
horizon N, the discrete model x+ = A x + B u and the weights Q, R, QN, the
decision vector is

    z = (x_0, ..., x_N, v_0, ..., v_{N-1}, s)

and the QP is  min 1/2 z' P z + q' z  s.t.  l <= C z <= h  with

    cost         sum_k x_k' Q x_k + x_N' QN x_N + sum_k u_k' R u_k  (+ the slacks' penalty)
    dynamics     -x_{k+1} + (A - B K) x_k + B v_k = 0,  and  -x_0 = -x_init  (equality rows)
    inputs       u_min <= v_k - K x_k <= u_max                             (k = 0 .. N-1)
    states       x_min <= x_k <= x_max, for each bounded state              (k = 1 .. N)

x_0 is pinned by the first n equality rows, so from one sample to the next
only those rows' bounds change (``QpLayout.initial_rows``); nothing else is
rebuilt. With QN the Riccati solution of (Q, R) and no bound active, v = 0 is
optimal: the MPC is the LQR.

Soft state bounds (the default) give each bounded state at each step a slack
s >= 0 and ask only  x_k + s >= x_min,  x_k - s <= x_max; the slacks cost
``slack_weight * (s + s^2)``: the linear term is an exact penalty (with a
weight larger than any constraint's multiplier the QP meets the bound whenever
it can), the quadratic one keeps P positive definite in s. So the QP is
feasible from any state: a start outside the bounds is steered back, not
reported infeasible. The state at k = 0 is measured, not decided, so it has
no bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import scipy.sparse as sparse

SparseMatrix: TypeAlias = sparse.csc_matrix


@dataclass(frozen=True, eq=False)
class QpLayout:
    """Where each quantity sits in z and in the constraint rows."""

    n: int  # states
    m: int  # inputs
    horizon: int
    bounded: np.ndarray  # indices of the states with a finite bound (each gets constraint rows)
    soft: bool

    @property
    def first_input(self) -> int:
        """Index in z of v_0, the correction of the first move (u_0 = v_0 - K x_0)."""
        return self.n * (self.horizon + 1)

    @property
    def slacks(self) -> int:
        return len(self.bounded) * self.horizon if self.soft else 0

    @property
    def variables(self) -> int:
        return self.n * (self.horizon + 1) + self.m * self.horizon + self.slacks

    @property
    def initial_rows(self) -> slice:
        """The constraint rows that pin x_0 (bounds -x_init on both sides)."""
        return slice(0, self.n)


@dataclass(frozen=True, eq=False)
class MpcQp:
    """The assembled QP: OSQP's P (upper triangle), q, A, l, u, the discrete model (a, b) it
    predicts with, the pre-stabilizing gain K (inputs x states), and where things are."""

    P: SparseMatrix
    q: np.ndarray
    A: SparseMatrix
    lower: np.ndarray
    upper: np.ndarray
    a: np.ndarray
    b: np.ndarray
    gain: np.ndarray
    layout: QpLayout


def build_qp(
    a: np.ndarray,
    b: np.ndarray,
    q_weight: np.ndarray,
    r_weight: np.ndarray,
    qn_weight: np.ndarray,
    gain: np.ndarray,
    horizon: int,
    u_min: np.ndarray,
    u_max: np.ndarray,
    x_min: np.ndarray,
    x_max: np.ndarray,
    *,
    soft: bool,
    slack_weight: float,
) -> MpcQp:
    """The QP for the discrete model (a, b), pre-stabilized by `gain` (K, u = v - K x); bounds
    are per input/state, +-inf where there is none.

    The initial-state rows hold x_init = 0; the solver writes the measured state there."""
    n, m = b.shape
    big_n = horizon
    bounded = np.flatnonzero(np.isfinite(x_min) | np.isfinite(x_max))
    layout = QpLayout(n=n, m=m, horizon=big_n, bounded=bounded, soft=soft)
    nb, ns = len(bounded), layout.slacks

    # cost in (x, v), u = v - K x:  x'Qx + u'Ru = x'(Q + K'RK)x - 2 x'K'R v + v'R v
    kk = np.asarray(gain, dtype=float).reshape(m, n)
    eye_n = sparse.eye(big_n)
    states_cost = sparse.block_diag(
        [sparse.kron(eye_n, q_weight + kk.T @ r_weight @ kk), sparse.csc_matrix(qn_weight)], format="csc"
    )
    cross = sparse.vstack([sparse.kron(eye_n, -kk.T @ r_weight), sparse.csc_matrix((n, m * big_n))])
    moves_cost = sparse.kron(eye_n, r_weight)
    blocks = [[states_cost, cross], [cross.T, moves_cost]]
    p = sparse.bmat(blocks, format="csc")
    if ns:
        p = sparse.block_diag([p, slack_weight * sparse.eye(ns)], format="csc")
    p = sparse.triu(p, format="csc")
    q = np.zeros(layout.variables)
    if ns:
        q[-ns:] = slack_weight

    # dynamics: rows k = 0 .. N of  -x_k + A x_{k-1} + B u_{k-1} = 0 (k = 0: -x_0 = -x_init)
    dynamics_x = sparse.kron(sparse.eye(big_n + 1), -sparse.eye(n)) + sparse.kron(
        sparse.eye(big_n + 1, k=-1), a - b @ kk
    )
    dynamics_u = sparse.kron(sparse.vstack([sparse.csc_matrix((1, big_n)), sparse.eye(big_n)]), b)
    rows = [sparse.hstack([dynamics_x, dynamics_u, sparse.csc_matrix((n * (big_n + 1), ns))])]
    lower = [np.zeros(n * (big_n + 1))]
    upper = [np.zeros(n * (big_n + 1))]

    # input bounds on u_k = v_k - K x_k, k = 0 .. N-1
    feedback = sparse.hstack([sparse.kron(eye_n, -kk), sparse.csc_matrix((m * big_n, n))])
    rows.append(sparse.hstack([feedback, sparse.eye(m * big_n), sparse.csc_matrix((m * big_n, ns))]))
    lower.append(np.tile(u_min, big_n))
    upper.append(np.tile(u_max, big_n))

    if nb:
        # select the bounded states of x_1 .. x_N
        pick = sparse.csc_matrix((np.ones(nb), (np.arange(nb), bounded)), shape=(nb, n))
        select = sparse.hstack([sparse.csc_matrix((nb * big_n, n)), sparse.kron(sparse.eye(big_n), pick)])
        no_inputs = sparse.csc_matrix((nb * big_n, m * big_n))
        lo, hi = np.tile(x_min[bounded], big_n), np.tile(x_max[bounded], big_n)
        inf = np.full(nb * big_n, math.inf)
        if soft:
            eye_s = sparse.eye(ns)
            rows.append(sparse.hstack([select, no_inputs, eye_s]))  # x + s >= x_min
            rows.append(sparse.hstack([select, no_inputs, -eye_s]))  # x - s <= x_max
            rows.append(sparse.hstack([sparse.csc_matrix((ns, layout.first_input)), no_inputs, eye_s]))
            lower += [lo, -inf, np.zeros(ns)]
            upper += [inf, hi, inf]
        else:
            rows.append(sparse.hstack([select, no_inputs]))
            lower.append(lo)
            upper.append(hi)

    return MpcQp(
        P=p,
        q=q,
        A=sparse.vstack(rows, format="csc"),
        lower=np.concatenate(lower),
        upper=np.concatenate(upper),
        a=np.array(a, dtype=float),
        b=np.array(b, dtype=float),
        gain=kk,
        layout=layout,
    )
