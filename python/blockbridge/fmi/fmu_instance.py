"""One co-simulation FMU instance driven through fmpy's low-level FMI 2.0 / 3.0 calls.

The value-reference and value arrays are made once, when the instance is made; a
step is fmpy's ``fmi2SetReal``/``fmi2DoStep``/``fmi2GetReal`` (``fmi3SetFloat64`` ...)
on those arrays, nothing else. A status past Warning becomes an ``FMUError`` naming
the FMU, the call, the simulation time and the messages the FMU logged. After
``Fatal`` no further call is made on the instance (the standard forbids any, even
freeing it); after ``Error`` or ``Discard`` it is freed without ``Terminate`` (the
state an error leaves allows no more), after a normal run terminated and freed.
"""

from __future__ import annotations

import collections
import ctypes
from abc import ABC, abstractmethod
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .fmu_error import FMUError, status_name
from .fmu_interface import FmuInterface
from .fmu_library import load_slave

# The messages kept for an error's text (the FMU may log every step when asked to).
_LOG_KEPT = 20
_FATAL = 4


def _c_doubles(values: np.ndarray) -> Any:
    return values.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


class FmuInstance(ABC):
    """The FMI calls a block makes, for one FMI version (see Fmi2Instance, Fmi3Instance)."""

    def __init__(
        self,
        interface: FmuInterface,
        unzip_dir: Path,
        instance_name: str,
        call_logger: Callable[[str], None] | None = None,
        logging_on: bool = True,
    ) -> None:
        from fmpy.fmi1 import FMICallException

        self._call_error = FMICallException
        self.interface = interface
        self._fmu_name = str(interface.path)
        self._unzip_dir = unzip_dir
        self._instance_name = instance_name
        self._call_logger = call_logger
        self._logging_on = logging_on  # instantiate's loggingOn: may the FMU log at all
        self.log: collections.deque[str] = collections.deque(maxlen=_LOG_KEPT)
        self.inputs = np.zeros(len(interface.input_refs))
        self.outputs = np.zeros(len(interface.output_refs))
        self._in_ptr = _c_doubles(self.inputs)
        self._out_ptr = _c_doubles(self.outputs)
        self._time = 0.0  # of the call in progress, for an error's text
        self._live = False  # instantiated and not yet freed
        self._initialized = False
        self._failed = False  # a call of this run returned Discard or worse: no Terminate
        self._fatal = False  # a call returned Fatal: no call at all, in this run or a later one
        self._fmu: Any = None

    # -- what a block calls ----------------------------------------------
    def start(self, start_time: float) -> None:
        """Instantiate, set the parameters' start values, initialize at `start_time`."""
        self._time = start_time
        if self._fatal:
            raise FMUError(
                self._fmu_name,
                self._instantiate_call,
                None,
                start_time,
                [
                    "[blockbridge] an earlier call returned Fatal: the standard allows no further call "
                    "to this FMU in this process"
                ],
            )
        self.log.clear()
        self._failed = False
        self._guard("load", self._load)
        self._guard(self._instantiate_call, self._instantiate)
        self._live = True
        for p in self.interface.parameters:
            call = self._name(self._set_calls[p.kind])
            self._guard(call, self._set_parameter, p.kind, p.value_reference, p.value)
        self._guard(self._name("EnterInitializationMode"), self._enter_initialization, start_time)
        self._guard(self._name("ExitInitializationMode"), self._exit_initialization)
        self._initialized = True

    def stop(self) -> None:
        """Terminate (initialized, no error) and free the instance; nothing after a Fatal status."""
        if not self._live or self._fatal:
            self._live = self._initialized = False
            return  # after Fatal the instance is abandoned, not freed
        try:
            if self._initialized and not self._failed:
                self._initialized = False
                self._guard(self._name("Terminate"), self._terminate)
        finally:
            self._live = False
            if not self._fatal:
                self._free()

    def unload(self) -> None:
        """Unload the FMU's shared library (after the last stop; kept after a Fatal status,
        when an abandoned instance may still point into it)."""
        if self._fmu is not None and not self._fatal:
            self._fmu.freeLibrary()
            self._fmu = None

    # -- the per-step calls (subclasses: fmpy's functions on the preallocated arrays) --
    @abstractmethod
    def set_inputs(self, time: float) -> None:
        """Send `inputs` (the block's input values) to the FMU's input variables."""

    @abstractmethod
    def get_outputs(self, time: float) -> None:
        """Read the FMU's output variables into `outputs`."""

    @abstractmethod
    def do_step(self, time: float, step: float) -> bool:
        """Advance time -> time + step; True when the FMU asks to end the simulation."""

    # -- version-specific parts ------------------------------------------
    # The FMI functions' names, for an error's text: the prefix, the instantiation call,
    # the set call of each parameter kind.
    _prefix = ""
    _instantiate_call = ""
    _set_calls: ClassVar[dict[str, str]]

    def _name(self, call: str) -> str:
        return self._prefix + call

    @abstractmethod
    def _slave_class(self) -> Any:
        """fmpy's co-simulation class for this FMI version (FMU2Slave, FMU3Slave)."""

    def _load(self) -> None:
        """Load the FMU's shared library (once per block), the working directory untouched."""
        if self._fmu is None:
            self._fmu = load_slave(
                self._slave_class(),
                self.interface,
                self._unzip_dir,
                instanceName=self._instance_name,
                fmiCallLogger=self._call_logger,
            )

    @abstractmethod
    def _instantiate(self) -> None:
        """Make the co-simulation instance, with a logger that records into `log`."""

    @abstractmethod
    def _set_parameter(self, kind: str, vr: int, value: float | int | bool) -> None:
        """Set one start value before initialization."""

    @abstractmethod
    def _enter_initialization(self, start_time: float) -> None:
        """Set up the experiment at `start_time` and enter initialization mode."""

    def _exit_initialization(self) -> None:
        """Leave initialization mode: the instance is ready to step."""
        self._fmu.exitInitializationMode()

    def _terminate(self) -> None:
        """End the simulation of the instance (before freeing it)."""
        self._fmu.terminate()

    @abstractmethod
    def _free(self) -> None:
        """Free the instance."""

    # -- errors and the log ------------------------------------------------
    def _guard(self, call: str, fn: Callable[..., Any], *args: Any) -> Any:
        """fn(*args); fmpy's exception for a bad status (or any failure) becomes an FMUError."""
        try:
            return fn(*args)
        except self._call_error as e:
            self._fail(e.function, e.status)
        except FMUError:
            raise
        except Exception as e:  # a missing binary, a NULL instance, a missing FMI function
            self.log.append(f"[blockbridge] {type(e).__name__}: {e}")
            raise FMUError(self._fmu_name, call, None, self._time, self._log_for_error()) from None

    def _fail(self, call: str, status: int) -> None:
        self._failed = True
        if status >= _FATAL:
            self._fatal = True
        raise FMUError(self._fmu_name, call, status_name(status), self._time, self._log_for_error())

    def _log_for_error(self) -> list[str]:
        """The messages an error shows: those of status Warning or worse, else (none) all kept."""
        return [m for m in self.log if not m.startswith("[OK]")] or list(self.log)

    def _record(self, status: int, category: bytes | None, message: bytes | None) -> None:
        text = message.decode("utf-8", "replace") if message else ""
        where = category.decode("utf-8", "replace") if category else ""
        self.log.append(f"[{status_name(status)}] {where + ': ' if where else ''}{text}")


class Fmi2Instance(FmuInstance):
    """FMI 2.0 co-simulation (fmpy.fmi2.FMU2Slave's fmi2* functions)."""

    _prefix = "fmi2"
    _instantiate_call = "fmi2Instantiate"
    _set_calls: ClassVar[dict[str, str]] = {
        "real": "SetReal",
        "integer": "SetInteger",
        "boolean": "SetBoolean",
    }

    def __init__(
        self,
        interface: FmuInterface,
        unzip_dir: Path,
        instance_name: str,
        call_logger: Callable[[str], None] | None = None,
        logging_on: bool = True,
    ) -> None:
        super().__init__(interface, unzip_dir, instance_name, call_logger, logging_on)
        from fmpy.fmi2 import fmi2ValueReference

        n_in, n_out = len(interface.input_refs), len(interface.output_refs)
        self._in_refs = (fmi2ValueReference * n_in)(*interface.input_refs)
        self._out_refs = (fmi2ValueReference * n_out)(*interface.output_refs)
        self._n_in, self._n_out = n_in, n_out
        self._callbacks: Any = None
        self._component: Any = None

    def set_inputs(self, time: float) -> None:
        if self._n_in:
            try:
                self._fmu.fmi2SetReal(self._component, self._in_refs, self._n_in, self._in_ptr)
            except self._call_error as e:
                self._time = time
                self._fail(e.function, e.status)

    def get_outputs(self, time: float) -> None:
        if self._n_out:
            try:
                self._fmu.fmi2GetReal(self._component, self._out_refs, self._n_out, self._out_ptr)
            except self._call_error as e:
                self._time = time
                self._fail(e.function, e.status)

    def do_step(self, time: float, step: float) -> bool:
        try:
            self._fmu.fmi2DoStep(self._component, time, step, 1)
        except self._call_error as e:
            self._time = time
            self._fail(e.function, e.status)
        return False

    def _slave_class(self) -> Any:
        from fmpy.fmi2 import FMU2Slave

        return FMU2Slave

    def _instantiate(self) -> None:
        from fmpy import calloc, free
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )
        from fmpy.logging import addLoggerProxy

        def logger(_env: Any, _instance: Any, status: int, category: Any, message: Any) -> None:
            self._record(status, category, message)

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # formats the printf-style message in C: ctypes cannot pass the variadic arguments
        addLoggerProxy(ctypes.byref(callbacks))
        self._callbacks = callbacks  # kept alive while the instance lives
        self._fmu.instantiate(visible=False, callbacks=callbacks, loggingOn=self._logging_on)
        self._component = self._fmu.component

    def _set_parameter(self, kind: str, vr: int, value: float | int | bool) -> None:
        if kind == "real":
            self._fmu.setReal([vr], [value])
        elif kind == "integer":
            self._fmu.setInteger([vr], [value])
        else:
            self._fmu.setBoolean([vr], [1 if value else 0])

    def _enter_initialization(self, start_time: float) -> None:
        self._fmu.setupExperiment(startTime=start_time)
        self._fmu.enterInitializationMode()

    def _free(self) -> None:
        self._fmu.fmi2FreeInstance(self._component)
        self._component = None


class Fmi3Instance(FmuInstance):
    """FMI 3.0 co-simulation (fmpy.fmi3.FMU3Slave's fmi3* functions)."""

    _prefix = "fmi3"
    _instantiate_call = "fmi3InstantiateCoSimulation"
    _set_calls: ClassVar[dict[str, str]] = {
        "real": "SetFloat64",
        "integer": "SetInt32",
        "boolean": "SetBoolean",
    }

    def __init__(
        self,
        interface: FmuInterface,
        unzip_dir: Path,
        instance_name: str,
        call_logger: Callable[[str], None] | None = None,
        logging_on: bool = True,
    ) -> None:
        super().__init__(interface, unzip_dir, instance_name, call_logger, logging_on)
        from fmpy.fmi3 import fmi3Boolean, fmi3Float64, fmi3ValueReference

        n_in, n_out = len(interface.input_refs), len(interface.output_refs)
        self._in_refs = (fmi3ValueReference * n_in)(*interface.input_refs)
        self._out_refs = (fmi3ValueReference * n_out)(*interface.output_refs)
        self._n_in, self._n_out = n_in, n_out
        # fmi3DoStep's out-arguments, made once
        self._event_needed = fmi3Boolean(False)
        self._terminate_requested = fmi3Boolean(False)
        self._early_return = fmi3Boolean(False)
        self._last_time = fmi3Float64(0.0)
        self._step_out = tuple(
            ctypes.byref(v)
            for v in (self._event_needed, self._terminate_requested, self._early_return, self._last_time)
        )
        self._instance: Any = None

    def set_inputs(self, time: float) -> None:
        if self._n_in:
            try:
                self._fmu.fmi3SetFloat64(self._instance, self._in_refs, self._n_in, self._in_ptr, self._n_in)
            except self._call_error as e:
                self._time = time
                self._fail(e.function, e.status)

    def get_outputs(self, time: float) -> None:
        if self._n_out:
            try:
                self._fmu.fmi3GetFloat64(
                    self._instance, self._out_refs, self._n_out, self._out_ptr, self._n_out
                )
            except self._call_error as e:
                self._time = time
                self._fail(e.function, e.status)

    def do_step(self, time: float, step: float) -> bool:
        event, terminate, early, last = self._step_out
        try:
            self._fmu.fmi3DoStep(self._instance, time, step, True, event, terminate, early, last)
        except self._call_error as e:
            self._time = time
            self._fail(e.function, e.status)
        return bool(self._terminate_requested.value)

    def _slave_class(self) -> Any:
        from fmpy.fmi3 import FMU3Slave

        return FMU3Slave

    def _instantiate(self) -> None:
        def log_message(_env: Any, status: int, category: Any, message: Any) -> None:
            self._record(status, category, message)

        self._fmu.instantiate(visible=False, loggingOn=self._logging_on, logMessage=log_message)
        self._instance = self._fmu.component

    def _set_parameter(self, kind: str, vr: int, value: float | int | bool) -> None:
        if kind == "real":
            self._fmu.setFloat64([vr], [value])
        elif kind == "integer":
            self._fmu.setInt32([vr], [value])
        else:
            self._fmu.setBoolean([vr], [bool(value)])

    def _enter_initialization(self, start_time: float) -> None:
        self._fmu.enterInitializationMode(startTime=start_time)

    def _free(self) -> None:
        self._fmu.fmi3FreeInstance(self._instance)
        self._instance = None


def make_instance(
    interface: FmuInterface,
    unzip_dir: Path,
    instance_name: str,
    call_logger: Callable[[str], None] | None = None,
    logging_on: bool = True,
) -> FmuInstance:
    """The instance for the FMU's FMI version; `call_logger` gets each FMI call as fmpy logs it,
    `logging_on` is the loggingOn the FMU is instantiated with."""
    cls = Fmi2Instance if interface.fmi_major == 2 else Fmi3Instance
    return cls(interface, unzip_dir, instance_name, call_logger, logging_on)
