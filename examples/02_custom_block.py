"""2. a controller block in ten lines of Python, on the linear model and on the ODE plant.

python examples/02_custom_block.py
"""

from __future__ import annotations

import blockbridge as bb
from blockbridge import models


class Balance(bb.Block):
    """A PD on the pendulum angle: force = -kp phi - kd phi_dot."""

    def __init__(self, kp: float = 100.0, kd: float = 20.0) -> None:
        super().__init__(inputs={"phi": 1, "phi_dot": 1}, outputs={"force": 1})
        self.kp, self.kd = kp, kd

    def outputs(self, ctx: bb.Context, u: bb.Ports, y: bb.Ports) -> None:
        y.force = -self.kp * u.phi - self.kd * u.phi_dot


def main() -> None:
    kick = [bb.impulse(1.0, 0.3)]
    for plant in (models.linear_plant(phi0=0.1, disturbances=kick), bb.CartPole(phi0=0.1, disturbances=kick)):
        sim = bb.Simulation(plant)
        sim.close_loop(Balance())  # plant outputs -> same-named inputs; force -> plant
        result = sim.run(5.0)
        peak, final = abs(result["phi"]).max(), result["phi"][-1]
        print(f"{plant.name:>12}: peak |phi| {peak:.4f} rad, final phi {final:+.2e}")


if __name__ == "__main__":
    main()
