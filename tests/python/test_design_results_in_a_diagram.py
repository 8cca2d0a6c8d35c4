"""A design result goes straight into a diagram: close_loop and sim.add take anything with a
``.block()`` (the design's controller block) as they take the block itself."""

from __future__ import annotations

import numpy as np
import pytest

import blockbridge as bb
from blockbridge import design


def _balanced(controller: object) -> bb.Result:
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(controller)  # type: ignore[arg-type]
    return sim.run(1.0)


def test_close_loop_takes_a_design_result_as_its_block() -> None:
    d = design.dlqr(dt=0.01)
    direct, via_block = _balanced(d), _balanced(d.block())
    np.testing.assert_array_equal(direct["phi"], via_block["phi"])  # the same controller, run the same
    assert abs(direct["phi"][-1]) < 0.02  # and it is the LQR: it catches the 0.1 rad lean


def test_sim_add_takes_a_design_result_and_returns_its_block() -> None:
    sim = bb.Simulation(bb.CartPole())
    block = sim.add(design.lqr())
    assert isinstance(block, bb.blocks.StateFeedback)
    sim.close_loop(block)  # the block added is the one wired


def test_what_is_neither_a_block_nor_a_design_is_named() -> None:
    sim = bb.Simulation(bb.CartPole())
    with pytest.raises(TypeError, match=r"close_loop takes a bb\.Block, a native block or a design result"):
        sim.close_loop(42)  # type: ignore[arg-type]
