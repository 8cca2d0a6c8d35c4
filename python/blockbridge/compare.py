"""One controller diagram on the linear model, the nonlinear model and the ODE plant.

The seed paper designs on the linear model ("without Webots") and then runs
the same controller on the physics ("with Webots"); ``compare`` does both in
one call, with the same disturbances, and says how far the runs drift apart.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _core, models
from .block import Block
from .result import Result
from .simulation import Simulation

if TYPE_CHECKING:
    from matplotlib.figure import Figure

PLANTS = ("linear", "nonlinear", "ode")
PLANT_LABELS = {"linear": "linear model", "nonlinear": "nonlinear model", "ode": "ODE plant"}
AnyBlock = Block | _core.NativeBlock
# A factory makes one controller block, or a cascade's pair (position loop,
# angle loop): the position loop reads "x" and its "phi_ref" is the angle
# loop's "setpoint", as in the case study.
ControllerFactory = Callable[[], AnyBlock | tuple[AnyBlock, AnyBlock]]


@dataclass(frozen=True)
class Comparison:
    """The runs of one controller on each plant, keyed "linear", "nonlinear", "ode".

    A run that failed (the nonlinear model diverging, say) does not take the
    others with it: ``results`` holds its log up to the failure (``stop`` is
    "error") and ``errors`` the exception, by plant.
    """

    results: dict[str, Result]
    errors: dict[str, Exception] = field(default_factory=dict)
    disturbances: tuple[_core.Disturbance, ...] = ()
    sensors: dict[str, _core.Sensor] = field(default_factory=dict)

    def __getitem__(self, plant: str) -> Result:
        return self.results[plant]

    @property
    def failed(self) -> list[str]:
        """The plants whose run raised."""
        return list(self.errors)

    def difference(self, a: str, b: str, signal: str = "phi") -> float:
        """max |a - b| of `signal` over the steps both runs completed."""
        ra, rb = self.results[a], self.results[b]
        n = min(len(ra.t), len(rb.t))
        return float(np.max(np.abs(ra[signal][:n] - rb[signal][:n]))) if n else 0.0

    def differences(self, signal: str = "phi") -> dict[tuple[str, str], float]:
        names = list(self.results)
        return {(a, b): self.difference(a, b, signal) for i, a in enumerate(names) for b in names[i + 1 :]}

    def plot(self, signals: Sequence[str] = ("phi", "x", "force")) -> Figure:
        """One figure: each signal on every plant, overlaid, with the disturbances and sensor noise.

        A pyplot figure, so a notebook shows it; ``fig.savefig(path)`` writes it.
        """
        import matplotlib.pyplot as plt

        from .plots import draw_comparison

        fig = plt.figure(figsize=(11, 1.4 + 2.4 * len(signals)), layout="constrained")
        return draw_comparison(fig, self, signals)


def compare(
    controller: ControllerFactory,
    params: models.ParamsLike = None,
    disturbances: Sequence[_core.Disturbance] = (),
    *,
    duration: float = 10.0,
    dt: float = 1e-3,
    lpf_hz: float | None = None,
    plants: Sequence[str] = PLANTS,
    **plant_options: Any,
) -> Comparison:
    """Runs the controller made by `controller()` on each plant in `plants`.

    Args:
        controller: makes a fresh controller block (a block belongs to one
            simulation), e.g. ``lambda: bb.blocks.PID(kp=100, ki=20, kd=20)``.
            Its inputs are wired to the same-named plant outputs and its
            ``force`` output to the plant (through a low-pass if `lpf_hz`).
            A factory may instead return a cascade's pair (position loop,
            angle loop): the position loop reads ``x`` and its ``phi_ref``
            feeds the angle loop's ``setpoint`` (and is logged as phi_ref).
        params: the plant parameters shared by all three plants.
        disturbances: applied identically to every plant.
        plant_options: more bb.CartPole options (phi0, force_limit, sensors, ...).

    A run that fails while running (it raises with a ``partial_result``) is
    kept as far as it got and its error recorded in ``Comparison.errors``;
    the other plants still run. When every run fails, the first one's error
    is raised (with its ``partial_result``), and a bad diagram or parameter,
    which fails every plant alike, raises at once.
    """
    if isinstance(controller, Block | _core.NativeBlock) or not callable(controller):
        raise TypeError("compare: pass a factory that makes the controller, e.g. lambda: MyController()")
    unknown = [p for p in plants if p not in PLANTS]
    if unknown:
        raise ValueError(f"compare: unknown plants {unknown}; choose from {PLANTS}")
    p = models.params_of(params)
    makers: dict[str, Callable[..., _core.CartPoleBase]] = {
        "linear": lambda **o: models.linear_plant(p, **o),
        "nonlinear": lambda **o: models.nonlinear_plant(p, **o),
        "ode": lambda **o: p.plant(**o),
    }
    results: dict[str, Result] = {}
    errors: dict[str, Exception] = {}
    for name in plants:
        plant = makers[name](dt=dt, disturbances=list(disturbances), name="plant", **plant_options)
        try:
            results[name] = _run(plant, controller(), lpf_hz, duration)
        except Exception as err:
            partial = getattr(err, "partial_result", None)
            if not isinstance(partial, Result):
                raise  # not a run that went wrong but a diagram that cannot run
            results[name], errors[name] = partial, err
    if errors and len(errors) == len(results):
        raise next(iter(errors.values()))  # nothing ran through: a broken controller must not pass silently
    sensors = dict(plant_options.get("sensors") or {})
    return Comparison(results, errors, tuple(disturbances), sensors)


def _input_names(block: AnyBlock) -> list[str]:
    return list(block.input_widths) if isinstance(block, Block) else [n for n, _, _ in block.inputs]


def _run(
    plant: _core.CartPoleBase,
    controller: AnyBlock | tuple[AnyBlock, AnyBlock],
    lpf_hz: float | None,
    duration: float,
) -> Result:
    sim = Simulation(plant)
    outer: AnyBlock | None = None
    if isinstance(controller, tuple):
        outer, controller = controller
    if lpf_hz is None and outer is None:
        sim.close_loop(controller)
    else:
        if outer is not None:
            sim.add(outer)
            for port in _input_names(outer):
                sim.connect(plant.output(port), outer.input(port))
            sim.log(outer.output("phi_ref"), "phi_ref")
        sim.add(controller)
        for port in _input_names(controller):
            if port == "setpoint" and outer is not None:
                sim.connect(outer.output("phi_ref"), controller.input(port))
            else:
                sim.connect(plant.output(port), controller.input(port))
        if lpf_hz is None:
            sim.connect(controller.output("force"), plant.input("force"))
            return sim.run(duration)
        lpf = sim.add(_core.LowPass(lpf_hz))
        sim.connect(controller.output("force"), lpf.input("u"))
        sim.connect(lpf.output("y"), plant.input("force"))
    return sim.run(duration)
