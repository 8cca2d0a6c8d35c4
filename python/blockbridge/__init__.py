"""blockbridge: controller blocks driving a physics plant on ODE, in lockstep.

    import blockbridge as bb
    plant = bb.CartPole(phi0=0.1)
    sim = bb.Simulation(plant)
    sim.close_loop(bb.blocks.PID(kp=100, ki=1, kd=20))
    result = sim.run(10.0)

Sign convention: phi = 0 upright, phi > 0 leaning towards -x (the Control
Tutorials'); a positive force first drives phi positive.
"""

from importlib.metadata import PackageNotFoundError, version

from . import blocks, design, models, plants
from ._core import (
    REALTIME_MAX,
    REALTIME_MIN,
    CartPole,
    Context,
    Disturbance,
    NativeBlock,
    Plant,
    PortRef,
    Ports,
    RotaryPendulum,
    Sensor,
    UrdfPlant,
    linearize_numerically,
)
from ._install import DISTRIBUTION
from .batch import Batch, BatchResult
from .block import Block
from .compare import Comparison, compare
from .compiled import CompiledBlock
from .disturbances import force_step, impulse
from .errors import (
    BlockError,
    BlockReferenceError,
    CompileError,
    ConfigError,
    ContextExpiredError,
    DiagramError,
    DiagramRenderError,
    Error,
    NonFiniteSignalError,
    ParameterError,
    SimulationBusyError,
    SimulationError,
    TransportError,
    UrdfError,
)
from .result import Result
from .simulation import Simulation
from .view import Viewer

try:
    __version__ = version(DISTRIBUTION)
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+source"

__all__ = [
    "REALTIME_MAX",
    "REALTIME_MIN",
    "Batch",
    "BatchResult",
    "Block",
    "BlockError",
    "BlockReferenceError",
    "CartPole",
    "Comparison",
    "CompileError",
    "CompiledBlock",
    "ConfigError",
    "Context",
    "ContextExpiredError",
    "DiagramError",
    "DiagramRenderError",
    "Disturbance",
    "Error",
    "NativeBlock",
    "NonFiniteSignalError",
    "ParameterError",
    "Plant",
    "PortRef",
    "Ports",
    "Result",
    "RotaryPendulum",
    "Sensor",
    "Simulation",
    "SimulationBusyError",
    "SimulationError",
    "TransportError",
    "UrdfError",
    "UrdfPlant",
    "Viewer",
    "__version__",
    "blocks",
    "compare",
    "design",
    "force_step",
    "impulse",
    "linearize_numerically",
    "models",
    "plants",
]
