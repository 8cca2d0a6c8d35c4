"""LQR state feedback written in Python: u = nbar r - K x on all four states.

The same arithmetic as the C++ ``bb.blocks.StateFeedback``, so the two give
bit-identical trajectories. Written in the recommended fast style (``u.phi`` a
float, ``y.force = value``). The gain is the Control Tutorials' (Q = diag(5000, 0,
100, 0), R = 1), valid as is in blockbridge's sign convention.

    python examples/python_lqr.py
"""

from __future__ import annotations

from collections.abc import Sequence

import blockbridge as bb

TUTORIAL_K = (-70.7107, -37.8345, 105.5298, 20.9238)
STATES = ("x", "x_dot", "phi", "phi_dot")


class PythonLQR(bb.Block):
    """u = nbar * reference - sum(k_i * x_i)."""

    def __init__(
        self,
        k: Sequence[float],
        *,
        nbar: float = 0.0,
        reference: float = 0.0,
        name: str | None = None,
    ) -> None:
        if len(k) != len(STATES):
            raise bb.ParameterError(f"PythonLQR: k needs {len(STATES)} gains, got {len(k)}")
        super().__init__(inputs=dict.fromkeys(STATES, 1), outputs={"force": 1}, name=name)
        self.k0, self.k1, self.k2, self.k3 = (float(v) for v in k)
        self.nbar, self.reference = nbar, reference

    def outputs(self, ctx: bb.Context, u: bb.Ports, y: bb.Ports) -> None:
        # StateFeedback's order of operations (nbar r, then minus each k_i x_i): bit-identical results.
        y.force = (
            self.nbar * self.reference
            - self.k0 * u.x
            - self.k1 * u.x_dot
            - self.k2 * u.phi
            - self.k3 * u.phi_dot
        )


def main() -> None:
    plant = bb.CartPole(phi0=0.1, x0=0.2)
    sim = bb.Simulation(plant)
    sim.close_loop(PythonLQR(TUTORIAL_K))
    result = sim.run(5.0)
    print(
        f"LQR: final x = {result['x'][-1]:.2e} m, final phi = {result['phi'][-1]:.2e} rad, "
        f"max |force| = {abs(result['force']).max():.2f} N"
    )


if __name__ == "__main__":
    main()
