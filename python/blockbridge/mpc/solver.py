"""OSQP on the MPC's QP: set up once per run, warm-started, only x_0's bounds written per sample."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._install import extra_hint
from ..errors import ParameterError
from .qp import MpcQp

# Defaults chosen for a bounded, repeatable solve time:
# - max_iter caps the work per sample (a solve that has not converged by then falls back);
# - termination checked every 5 iterations (OSQP's default, 25, would make 25 the least a
#   warm-started solve can take; the pre-stabilized QP typically converges in 10-40);
# - eps 1e-4 (OSQP: 1e-3): tighter, for a few more iterations;
# - adaptive_rho_interval fixed: OSQP's default (0) times its own setup to pick the interval,
#   which makes the iterates, and so the run, depend on the machine's load;
# - no time_limit (OSQP's default is none) for the same reason: the iteration cap bounds the time;
# - polishing off: it costs a factorization per solve, and the applied move is clipped to the
#   input bounds anyway.
DEFAULT_SETTINGS: dict[str, Any] = {
    "verbose": False,
    "eps_abs": 1e-4,
    "eps_rel": 1e-4,
    "max_iter": 500,
    "check_termination": 5,
    "adaptive_rho_interval": 25,
    "polishing": False,
    "warm_starting": True,
}


def _osqp() -> Any:
    try:
        import osqp
    except ImportError:  # pragma: no cover - the mpc extra is installed by make install
        raise ParameterError(f"design.mpc needs OSQP: {extra_hint('mpc')}") from None
    return osqp


def settings_with(overrides: Mapping[str, Any] | None) -> dict[str, Any]:
    """DEFAULT_SETTINGS with `overrides` (OSQP's setting names; OSQP rejects one it does not know)."""
    out = dict(DEFAULT_SETTINGS)
    for key, value in (overrides or {}).items():
        if not isinstance(key, str):
            raise ParameterError(f"mpc: solver setting {key!r} is not a name")
        out[key] = value
    return out


class QpSolver:
    """The QP's OSQP solver. ``solve(x)`` writes u_0 = v_0 - K x into ``move`` and says whether
    it is usable."""

    def __init__(self, qp: MpcQp, settings: Mapping[str, Any]) -> None:
        self.qp = qp
        self.settings = dict(settings)
        layout = qp.layout
        self._rows = layout.initial_rows
        self._first, self._last = layout.first_input, layout.first_input + layout.m
        # bounds of this sample: the QP's, with x_0's rows rewritten in place
        self._lower = qp.lower.copy()
        self._upper = qp.upper.copy()
        self.move = np.zeros(layout.m)
        self.iterations = 0
        self.status = ""
        osqp = _osqp()
        self._usable = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
        self._solver: Any = None
        self.setup()  # checks the settings now, at design time

    def setup(self) -> None:
        """A fresh solver: the same iterates, so the same bytes, for every run."""
        solver = _osqp().OSQP()
        try:
            solver.setup(self.qp.P, self.qp.q, self.qp.A, self._lower, self._upper, **self.settings)
        except (TypeError, ValueError, _osqp().OSQPException) as err:
            # OSQP has printed which setting; its exception carries only an error code
            raise ParameterError(
                f"mpc: OSQP rejected the problem or its settings {self.settings} "
                f"({type(err).__name__}: {err})"
            ) from None
        self._solver = solver

    def solve(self, x: np.ndarray) -> bool:
        """Solves from the measured state x; True if OSQP solved it (``move`` then holds u_0)."""
        if not np.isfinite(x).all():  # a diverged plant: nothing to solve (OSQP rejects nan bounds)
            self.iterations, self.status = 0, "non-finite state"
            return False
        np.negative(x, out=self._lower[self._rows])
        np.negative(x, out=self._upper[self._rows])
        self._solver.update(l=self._lower, u=self._upper)
        result = self._solver.solve(raise_error=False)
        info = result.info
        self.iterations = int(info.iter)
        self.status = info.status
        if info.status_val not in self._usable:
            return False
        np.matmul(self.qp.gain, x, out=self.move)
        np.subtract(result.x[self._first : self._last], self.move, out=self.move)
        return bool(np.isfinite(self.move).all())
