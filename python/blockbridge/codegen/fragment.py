"""One block's share of a generated C module: its constants, its state and its two code halves.

An emitter (``emitters``) turns a controller block into a ``Fragment``; ``module`` lays the
fragments of a controller out as one C module. A fragment's code is C with four markers the
module writer resolves: ``$P.name`` (a constant of the block), ``$S.name`` (a state variable),
``$IN[port]`` / ``$OUT[port]`` (a pointer to the first scalar of an input or output port) and
``$R`` (the module's real type).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Field:
    """A constant or a state variable: a scalar (``array`` False, one value) or an array."""

    name: str
    values: tuple[float, ...]
    array: bool = False


@dataclass(frozen=True)
class Port:
    """A port of a block: its name, its width and (inputs) whether ``output`` reads it."""

    name: str
    width: int
    direct_feedthrough: bool = True


@dataclass(frozen=True)
class Fragment:
    """A block as C: ``output_code`` writes the outputs from the state and inputs (reading no
    state it writes); ``update_code`` advances the state from the inputs, recomputing what it
    needs of the output's values (the C++ blocks keep them between the two calls; the C
    module's ``_output`` takes a const state, so ``_update`` derives them again, operation for
    operation)."""

    kind: str
    name: str
    inputs: tuple[Port, ...]
    outputs: tuple[Port, ...]
    period: float  # s; 0: every call of the module (the composition's period)
    output_code: str
    update_code: str = ""
    params: tuple[Field, ...] = ()
    state: tuple[Field, ...] = field(default=())
