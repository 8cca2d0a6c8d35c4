"""Type stubs for blockbridge._core, the pybind11 extension."""

import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypedDict

import numpy as np
import numpy.typing as npt
from typing_extensions import Unpack

class Error(Exception): ...
class DiagramError(Error, ValueError): ...
class ParameterError(Error, ValueError): ...
class UrdfError(Error, ValueError): ...

class BlockError(Error, RuntimeError):
    block: str
    callback: str
    time: float

class NonFiniteSignalError(BlockError): ...
class SimulationError(Error, RuntimeError): ...
class SimulationBusyError(SimulationError): ...
class ContextExpiredError(SimulationError): ...

class TransportError(Error, RuntimeError):
    # set when raised inside a run (the block, callback and time it failed in)
    block: str
    callback: str
    time: float

class PortRef:
    def __init__(self, block: Any, port: str, is_output: bool) -> None: ...
    @property
    def block(self) -> Any: ...
    @property
    def port(self) -> str: ...
    @property
    def is_output(self) -> bool: ...

class NativeBlock:
    name: str
    @property
    def inputs(self) -> list[tuple[str, int, bool]]: ...
    @property
    def outputs(self) -> list[tuple[str, int]]: ...
    @property
    def probes(self) -> list[str]: ...
    @property
    def sample_time(self) -> tuple[float, float]: ...
    def input(self, port: str) -> PortRef: ...
    def output(self, port: str) -> PortRef: ...
    @property
    def tunable_parameters(self) -> list[str]: ...
    def tunable_value(self, key: str) -> float: ...
    def tune(self, key: str, value: float) -> None: ...

class PortSpec:
    def __init__(self, name: str, width: int, direct_feedthrough: bool = True) -> None: ...

class PythonBlock(NativeBlock):
    def __init__(
        self,
        impl: Any,
        name: str,
        inputs: Sequence[PortSpec],
        outputs: Sequence[PortSpec],
        period: float,
        offset: float,
        state: Sequence[float],
        port_map_type: type,
    ) -> None: ...
    def set_parameter(self, key: str, value: Sequence[float]) -> None: ...
    @property
    def impl(self) -> Any: ...

class CompiledBlock(NativeBlock):
    def __init__(
        self,
        impl: Any,
        name: str,
        inputs: Sequence[PortSpec],
        outputs: Sequence[PortSpec],
        period: float,
        offset: float,
        state: Sequence[float],
        param_layout: Sequence[tuple[str, int]],
        initialize: int,
        outputs_fn: int,
        update: int,
        terminate: int,
        explain: Any,
        stop_reason: str,
    ) -> None: ...
    def set_parameter(self, key: str, value: Sequence[float]) -> None: ...
    @property
    def impl(self) -> Any: ...

class Ports(dict[str, npt.NDArray[np.float64]]):
    """Port name -> float64 view; by attribute: width-1 ports as floats, wide ports read-only views."""

    def __init__(self, mapping: Mapping[str, npt.NDArray[np.float64]] = ..., /) -> None: ...
    def __getattr__(self, name: str) -> Any: ...
    def __setattr__(self, name: str, value: Any) -> None: ...

class Context:
    @property
    def t(self) -> float: ...
    @property
    def step(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def sample_period(self) -> float: ...
    @property
    def state(self) -> npt.NDArray[np.float64]: ...
    @property
    def params(self) -> dict[str, npt.NDArray[np.float64]]: ...
    def request_stop(self, reason: str) -> None: ...

class Diagram:
    def __init__(self) -> None: ...
    def add(self, block: NativeBlock) -> None: ...
    def connect(self, src: NativeBlock, output: str, dst: NativeBlock, input: str) -> None: ...
    def contains(self, block: NativeBlock) -> bool: ...
    def check_connected(self) -> None: ...
    def execution_order(self) -> list[str]: ...
    def connections(self) -> list[tuple[str, str, str, str]]: ...

REALTIME_MIN: float  # the pacing factors a run may have (0: unpaced)
REALTIME_MAX: float

class Engine:
    def __init__(self, diagram: Diagram, dt: float, flush_denormals: bool = True) -> None: ...
    def log_output(self, block: NativeBlock, port: str, name: str) -> None: ...
    def log_input(self, block: NativeBlock, port: str, name: str) -> None: ...
    def log_probe(self, block: NativeBlock, probe: str, name: str) -> None: ...
    @property
    def has_python_blocks(self) -> bool: ...
    def run(
        self, duration: float, realtime: float = 0.0, progress: bool = False, live: LiveLink | None = None
    ) -> dict[str, Any]: ...
    def run_steps(self, steps: int, realtime: float = 0.0, progress: bool = False) -> dict[str, Any]: ...
    def last_result(self) -> dict[str, Any]: ...
    def check_log(self, steps: int) -> None: ...
    def log_channels(self) -> list[tuple[str, int, int]]: ...
    def log_array(self) -> npt.NDArray[np.float64]: ...
    def set_log_every(self, every: int) -> None: ...
    def stream_to(self, path: str | None) -> None: ...
    def steps_for(self, duration: float) -> int: ...

class BatchSlot(NativeBlock):
    def __init__(
        self, name: str, inputs: Sequence[PortSpec], outputs: Sequence[PortSpec], period: float, offset: float
    ) -> None: ...

class BatchLogFiles:
    def __init__(self, folder: str, copies: int, chunk_bytes: int) -> None: ...
    def attach(self, engines: Sequence[Engine]) -> None: ...
    def open(self, first: Engine, times: Sequence[float]) -> None: ...
    def close(self) -> None: ...

class BatchEngine:
    def __init__(self, engines: Sequence[Engine], threads: int, flush_denormals: bool = True) -> None: ...
    @property
    def size(self) -> int: ...
    def add_stage(self, slots: Sequence[BatchSlot], hook: Callable[[str, int, float], None]) -> int: ...
    def input_array(self, stage: int, port: int) -> npt.NDArray[np.float64]: ...
    def output_array(self, stage: int, port: int) -> npt.NDArray[np.float64]: ...
    def active(self) -> npt.NDArray[np.bool_]: ...
    def request_stop(self, stage: int, copies: Sequence[int], reason: str) -> None: ...
    def run_steps(self, steps: int) -> None: ...
    def start(self, max_steps: int) -> None: ...
    def advance(self, steps: int) -> None: ...
    def restart(self, copy: int) -> None: ...
    def observe(self) -> None: ...
    def finish(self) -> None: ...
    def results(self) -> list[dict[str, Any]]: ...
    def raise_copy_error(self, copy: int) -> None: ...

class Sensor:
    def __init__(self, noise_std: float = 0.0, quantum: float = 0.0) -> None: ...
    @property
    def noise_std(self) -> float: ...
    @property
    def quantum(self) -> float: ...

class Disturbance:
    def __init__(
        self,
        kind: str,
        time: float,
        value: float,
        duration: float = ...,
        *,
        at: str | None = None,
        offset: Sequence[float] = (0.0, 0.0, 0.0),
        direction: Sequence[float] = (1.0, 0.0, 0.0),
    ) -> None: ...
    @property
    def kind(self) -> str: ...
    @property
    def time(self) -> float: ...
    @property
    def value(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def at(self) -> str: ...
    @property
    def offset(self) -> tuple[float, float, float]: ...
    @property
    def direction(self) -> tuple[float, float, float]: ...

class Plant(NativeBlock):
    """What every C++ plant shares (the plant shell): state, step, port names."""

    @property
    def state_names(self) -> tuple[str, ...]: ...
    @property
    def input_names(self) -> tuple[str, ...]: ...
    @property
    def dt(self) -> float: ...
    @property
    def substeps(self) -> int: ...
    @property
    def initial_state(self) -> tuple[float, ...]: ...
    @property
    def disturbances(self) -> list[Disturbance]: ...
    def state(self) -> tuple[float, ...]: ...
    def set_state(self, state: Sequence[float]) -> None: ...
    def step(self, u: float | Sequence[float]) -> None: ...

class UrdfPlant(Plant):
    """Any mechanism from a URDF (a path or the XML text), on ODE."""

    def __init__(
        self,
        urdf: str | os.PathLike[str],
        actuated: Sequence[str] | None = None,
        dt: float = 1e-3,
        substeps: int = 1,
        q0: Mapping[str, float] | None = None,
        qd0: Mapping[str, float] | None = None,
        *,
        gravity: float | Sequence[float] = 9.81,
        sensors: Mapping[str, Sensor] | None = None,
        seed: int = 0,
        disturbances: Sequence[Disturbance] | None = None,
        stops: Mapping[str, float | tuple[float, float]] | None = None,
        effort_limits: Mapping[str, float] | None = None,
        name: str = "plant",
    ) -> None: ...
    @property
    def joints(self) -> tuple[str, ...]: ...
    @property
    def links(self) -> tuple[str, ...]: ...
    @property
    def urdf(self) -> str: ...
    def energy(self) -> float: ...

class RotaryPendulumOptions(TypedDict, total=False):
    """bb.RotaryPendulum's keywords; defaults and units: help(bb.RotaryPendulum)."""

    Rm: float
    km: float
    mr: float
    Lr: float
    Dr: float
    mp: float
    Lp: float
    Dp: float
    g: float
    voltage_limit: float
    dt: float
    substeps: int
    alpha_limit: float
    theta0: float
    alpha0: float
    theta_dot0: float
    alpha_dot0: float
    sensors: Mapping[str, Sensor] | None
    seed: int
    disturbances: Sequence[Disturbance] | None
    name: str

class RotaryPendulum(UrdfPlant):
    """The rotary inverted pendulum (QUBE-Servo 2): voltage in; theta, alpha, theta_dot, alpha_dot out."""

    def __init__(self, **options: Unpack[RotaryPendulumOptions]) -> None: ...
    @property
    def params(self) -> dict[str, float]: ...
    @property
    def alpha_limit(self) -> float: ...

def rotary_pendulum_schema() -> list[dict[str, str | float]]: ...
def rotary_pendulum_linear_model(
    params: Mapping[str, float] | None = None,
) -> tuple[tuple[list[float], ...], list[float]]: ...

class CartPoleBase(Plant):
    """What every cart-pole plant shares (parameters, force limit, ports)."""

    @property
    def params(self) -> dict[str, float]: ...
    @property
    def force_limit(self) -> float: ...
    @property
    def track_limit(self) -> float: ...
    @property
    def urdf(self) -> str: ...
    def step(self, force: float | Sequence[float]) -> None: ...

class PlantOptions(TypedDict, total=False):
    """The keywords every cart-pole plant takes; defaults: help(bb.CartPole)."""

    M: float
    m: float
    b: float
    l: float
    I: float
    g: float
    dt: float
    substeps: int
    force_limit: float
    track_limit: float
    phi_limit: float
    x0: float
    x_dot0: float
    phi0: float
    phi_dot0: float
    sensors: Mapping[str, Sensor] | None
    seed: int
    disturbances: Sequence[Disturbance] | None
    name: str

def plant_defaults() -> dict[str, Any]: ...
def cartpole_schema() -> list[dict[str, Any]]: ...

class CartPole(CartPoleBase):
    def __init__(self, **options: Unpack[PlantOptions]) -> None: ...
    def energy(self) -> float: ...
    def momentum_x(self) -> float: ...

class CartPoleNonlinearModel(CartPoleBase):
    def __init__(self, **options: Unpack[PlantOptions]) -> None: ...

class CartPoleLinearModel(CartPoleBase):
    def __init__(
        self, ad: Sequence[Sequence[float]], bd: Sequence[Sequence[float]], **options: Unpack[PlantOptions]
    ) -> None: ...

def linearize_numerically(
    params: Mapping[str, float],
    op: Sequence[float] = ...,
    force: float = 0.0,
    eps: float = 1e-06,
    h: float = 1e-06,
) -> tuple[list[list[float]], list[float]]: ...
def _bench_bare_ode_steps(plant: CartPole, steps: int) -> float: ...
def _bench_bare_ode_lockstep(plants: Sequence[CartPole], steps: int, threads: int = 1) -> float: ...

class PID(NativeBlock):
    def __init__(
        self,
        kp: float = 0.0,
        ki: float = 0.0,
        kd: float = 0.0,
        n: float = 100.0,
        b: float = 1.0,
        c: float = 1.0,
        u_min: float = ...,
        u_max: float = ...,
        setpoint: float = 0.0,
        setpoint_input: bool = False,
        sample_time: float | None = None,
        input: str = "phi",
        output: str = "force",
        name: str = "pid",
    ) -> None: ...

class StateFeedback(NativeBlock):
    def __init__(
        self,
        k: Sequence[float],
        nbar: float = 0.0,
        reference: float = 0.0,
        reference_input: bool = False,
        states: Sequence[str] = ...,
        sample_time: float | None = None,
        output: str = "force",
        name: str = "state_feedback",
    ) -> None: ...

class LowPass(NativeBlock):
    def __init__(
        self,
        cutoff_hz: float,
        width: int = 1,
        initial: float = 0.0,
        sample_time: float | None = None,
        input: str = "u",
        output: str = "y",
        name: str = "low_pass",
    ) -> None: ...

class StateSpace(NativeBlock):
    def __init__(
        self,
        A: Sequence[Sequence[float]],
        B: Sequence[Sequence[float]],
        C: Sequence[Sequence[float]],
        D: Sequence[Sequence[float]],
        inputs: Sequence[str],
        outputs: Sequence[str],
        x0: Sequence[float] | None = None,
        sample_time: float | None = None,
        name: str = "state_space",
    ) -> None: ...

class Saturation(NativeBlock):
    def __init__(self, lower: float, upper: float, width: int = 1, name: str = "saturation") -> None: ...

class Gain(NativeBlock):
    def __init__(self, k: float, width: int = 1, name: str = "gain") -> None: ...

class Sum(NativeBlock):
    def __init__(self, signs: str, width: int = 1, name: str = "sum") -> None: ...

class Constant(NativeBlock):
    def __init__(self, value: Sequence[float], name: str = "constant") -> None: ...

class Step(NativeBlock):
    def __init__(self, time: float, initial: float = 0.0, final: float = 1.0, name: str = "step") -> None: ...

class Pulse(NativeBlock):
    def __init__(
        self, amplitude: float, period: float, width: float, delay: float = 0.0, name: str = "pulse"
    ) -> None: ...

class Sine(NativeBlock):
    def __init__(
        self, amplitude: float, frequency_hz: float, phase: float = 0.0, bias: float = 0.0, name: str = "sine"
    ) -> None: ...

# -- transport (bind_transport.cpp) -------------------------------------------

class ExternalController(NativeBlock):
    """A controller in another process, over UDP or shared memory, in lockstep."""

    @property
    def counters(self) -> dict[str, int]: ...
    @property
    def peer(self) -> str: ...
    @property
    def sensors(self) -> tuple[str, ...]: ...
    @property
    def actuators(self) -> tuple[str, ...]: ...
    @property
    def round_trips_ns(self) -> npt.NDArray[np.float64]: ...
    @property
    def sample_period(self) -> float: ...

class UdpController(ExternalController):
    def __init__(
        self,
        remote: str | tuple[str, int],
        local_port: int = 0,
        framed: bool = True,
        timeout_ms: float = 1000.0,
        on_timeout: str = "abort",
        sample_time: float | None = None,
        local_host: str = "127.0.0.1",
        startup_timeout_ms: float = 5000.0,
        max_missed: int = 0,
        accept_any_port: bool = False,
        record_round_trips: int = 0,
        name: str = "udp_controller",
        *,
        sensors: Sequence[str] = ("x", "x_dot", "phi", "phi_dot"),
        actuators: Sequence[str] = ("force",),
    ) -> None: ...
    @property
    def local_port(self) -> int: ...

class ShmController(ExternalController):
    def __init__(
        self,
        segment: str,
        timeout_ms: float = 1000.0,
        on_timeout: str = "abort",
        sample_time: float | None = None,
        startup_timeout_ms: float = 5000.0,
        max_missed: int = 0,
        spin_us: float = 50.0,
        record_round_trips: int = 0,
        name: str = "shm_controller",
        *,
        sensors: Sequence[str] = ("x", "x_dot", "phi", "phi_dot"),
        actuators: Sequence[str] = ("force",),
    ) -> None: ...
    @property
    def segment(self) -> str: ...

def _transport_encode_request(
    kind: int,
    flags: int,
    seq: int,
    step: int,
    t: float,
    period: float,
    dt: float,
    sensors: Sequence[float],
    framed: bool,
    actuators: int = 1,
) -> bytes: ...
def _transport_encode_reply(
    flags: int, seq: int, actuators: Sequence[float], framed: bool, period: float = 0.0, sensors: int = 4
) -> bytes: ...
def _transport_decode_request(
    data: bytes, framed: bool, sensors: int = 4, actuators: int = 1
) -> tuple[str, tuple[Any, ...] | None]: ...
def _transport_decode_reply(
    data: bytes, framed: bool, sensors: int = 4, actuators: int = 1
) -> tuple[str, tuple[int, int, list[float], float] | None]: ...
def _transport_shm_layout() -> dict[str, int]: ...
def _transport_wire_layout() -> dict[str, Any]: ...

_transport_default_sensors: tuple[str, ...]
_transport_default_actuators: tuple[str, ...]

def _bench_udp_pingpong(count: int) -> npt.NDArray[np.float64]: ...
def _bench_shm_pingpong(count: int, spin_us: float = 50.0) -> npt.NDArray[np.float64]: ...

class _NativePeer:
    def __init__(self, kind: str, where: str, framed: bool = True, spin_us: float = 50.0) -> None: ...
    @property
    def port(self) -> int: ...
    def close(self) -> None: ...

class _StepClock(NativeBlock):
    def __init__(self, capacity: int, name: str = "step_clock") -> None: ...
    @property
    def step_ns(self) -> npt.NDArray[np.float64]: ...

def fmi_model_description(
    resources: str,
    fmi_version: int,
    model_identifier: str,
    model_name: str,
    generation_tool: str,
    stop_time: float,
) -> str: ...
LiveChangeTuple = tuple[int, str, NativeBlock, str, float, tuple[float, float, float]]

class LiveLink:
    """The engine side of a viewer (see cpp/bindings/live_link.hpp)."""

    realtime: float
    paused: bool
    def __init__(
        self,
        engine: Engine,
        sources: Sequence[tuple[NativeBlock, str]],
        publish_every: int,
        capacity: int = 4096,
    ) -> None: ...
    @property
    def row_width(self) -> int: ...
    def read(self) -> np.ndarray: ...
    def queue_tune(self, block: NativeBlock, key: str, value: float) -> None: ...
    def queue_tunes(self, tunes: Sequence[tuple[NativeBlock, str, float]]) -> None: ...
    def queue_kick(
        self, plant: NativeBlock, at: str, value: float, direction: tuple[float, float, float]
    ) -> None: ...
    def schedule(self, changes: Sequence[LiveChangeTuple]) -> None: ...
    def applied(self) -> list[LiveChangeTuple]: ...
    def take_errors(self) -> list[str]: ...
    def request_reset(self) -> None: ...
    def request_stop(self) -> None: ...
