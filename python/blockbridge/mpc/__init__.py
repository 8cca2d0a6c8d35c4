"""Linear model predictive control on OSQP: ``blockbridge.design.mpc`` makes the block.

One concept per module:

- ``qp``: the QP (sparse, the states as variables) assembled once with scipy.sparse;
- ``solver``: OSQP on it, set up per run, warm-started, x_0's bounds updated per sample;
- ``block``: ``MpcController``, the block (with its saturated-LQR fallback);
- ``stats``: the per-sample solve times, iterations and fallbacks of a run.
"""

from .block import MpcController
from .qp import MpcQp, QpLayout, build_qp
from .solver import DEFAULT_SETTINGS, QpSolver
from .stats import SolveStats

__all__ = ["DEFAULT_SETTINGS", "MpcController", "MpcQp", "QpLayout", "QpSolver", "SolveStats", "build_qp"]
