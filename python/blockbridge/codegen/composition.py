"""Several controller blocks wired as in a Simulation, generated as one step function.

The blocks' unconnected inputs are the module's inputs (inputs of the same name on several
blocks are one input, as one plant output wired to each), their unconnected outputs its
outputs. The blocks run in the engine's order: a block after every block that feeds one of
its direct-feedthrough inputs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import ParameterError


@dataclass
class Composition:
    """Blocks and their connections (``(src.output(port), dst.input(port))`` pairs, the
    PortRefs a Simulation's ``connect`` takes)."""

    blocks: list[Any]
    connections: list[tuple[Any, Any]] = field(default_factory=list)

    def connect(self, src: Any, dst: Any) -> None:
        """Wires an output of one block to an input of another, as ``Simulation.connect``."""
        self.connections.append((src, dst))

    @classmethod
    def of(cls, items: Sequence[Any]) -> Composition:
        """A composition from a list of blocks and ``(src, dst)`` PortRef pairs, in any order."""
        blocks = [item for item in items if not isinstance(item, tuple)]
        pairs = [item for item in items if isinstance(item, tuple)]
        return cls(blocks, pairs)


def execution_order(blocks: Sequence[Any], feeds: dict[int, set[int]]) -> list[int]:
    """Indices of ``blocks`` in execution order: ``feeds[i]`` are the blocks whose outputs reach
    a direct-feedthrough input of block i; ties keep the list's order. ParameterError on an
    algebraic loop (a cycle of direct feedthrough), naming its blocks."""
    order: list[int] = []
    done: set[int] = set()
    while len(order) < len(blocks):
        ready = [i for i in range(len(blocks)) if i not in done and feeds[i] <= done]
        if not ready:
            loop = sorted(blocks[i].name for i in range(len(blocks)) if i not in done)
            raise ParameterError(
                f"codegen: an algebraic loop (direct feedthrough all round) through blocks {loop}: "
                "put a block without direct feedthrough (a LowPass, a StateSpace with D = 0) in it"
            )
        order.append(ready[0])
        done.add(ready[0])
    return order
