"""bb.UrdfPlant: any mechanism from a URDF, and port names with a dot."""

from __future__ import annotations

from typing import Any

import numpy as np

import blockbridge as bb


class _Counter(bb.Block):
    """Output 'arm.q' = the step number."""

    def __init__(self) -> None:
        super().__init__(inputs={}, outputs={"arm.q": 1}, name="src")

    def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
        y["arm.q"][0] = ctx.step


class _Sink(bb.Block):
    def __init__(self) -> None:
        super().__init__(inputs={"arm.q": 1}, outputs={}, name="sink")


def test_a_port_name_with_a_dot_logs_by_block_dot_port() -> None:
    sim = bb.Simulation(dt=0.1)
    src = sim.add(_Counter())
    sink = sim.add(_Sink())
    sim.connect(src.output("arm.q"), sink.input("arm.q"))
    result = sim.run(0.3, log=["src.arm.q"])  # split on the first dot: block 'src', port 'arm.q'
    np.testing.assert_array_equal(result["src.arm.q"], [0, 1, 2, 3])
