"""bb.blocks.FMU: an FMI 2.0 or 3.0 co-simulation FMU as a block of a diagram.

Which step's outputs the diagram sees (t_k = k h, h the communication step):

* ``direct_feedthrough=False`` (the default: co-simulation's one-step relation).
  ``outputs`` at t_k reads what the FMU holds at communication point t_k: the result of
  the ``doStep`` over [t_{k-1}, t_k], which ran with the inputs of t_{k-1} (at t_0, the
  values after initialization). ``update`` at t_k sets the inputs of t_k and steps to
  t_{k+1}. So an FMU whose outputs change only in ``doStep`` (a discrete controller)
  answers an input one step later, as in any co-simulation master that steps then reads;
  the block reads no input in ``outputs``, so it breaks algebraic loops.
* ``direct_feedthrough=True``: ``outputs`` at t_k first sets the inputs of t_k, then
  reads. An FMU whose outputs depend on its inputs at the same instant (FMI allows
  reading after setting at one communication point) answers within the step; an FMU
  whose outputs change only in ``doStep`` reads exactly as with False. The block is
  then direct feedthrough on every input (an algebraic loop through it is an error).

Lifecycle: ``initialize`` instantiates (a new instance every run), sets the parameters'
start values, enters and exits initialization at the run's start time; ``update``
calls ``doStep(t_k, h)``; ``terminate`` terminates and frees the instance, also after
an error (not after a Fatal status: the standard allows no call after one). The FMU is
unpacked once, when the block is made, and its library loaded at the first run; both
go when the block is collected.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
import weakref
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._core import ParameterError
from .._install import extra_hint
from ..block import Block, _snake_case
from .fmu_archive import check_archive, unpack
from .fmu_instance import FmuInstance, make_instance
from .fmu_interface import FmuInterface, describe
from .fmu_library import library_path

if TYPE_CHECKING:
    from .._core import Context
    from .._ports import PortMap


def _read_model_description(path: Path) -> Any:
    try:
        import fmpy
    except ImportError as e:
        raise ImportError(f"bb.blocks.FMU needs fmpy: {extra_hint('fmi')}") from e
    if not path.is_file():
        raise ParameterError(f"FMU {str(path)!r}: no such file")
    check_archive(path)  # before fmpy reads from it: a zip bomb is refused unread
    try:
        return fmpy.read_model_description(str(path))
    except Exception as e:  # fmpy raises plain Exceptions for a bad archive or XML
        raise ParameterError(f"FMU {str(path)!r} cannot be read: {e}") from None


def _default_name(path: Path) -> str:
    """The file's stem in snake_case, other characters as '_' ("block.port" names stay parseable)."""
    return re.sub(r"[^A-Za-z0-9_]", "_", _snake_case(path.stem)) or "fmu"


def _check_binary(path: Path, interface: FmuInterface, unzip_dir: Path) -> None:
    """A ParameterError now, not at the first run, when the FMU has no binary for this machine."""
    library = library_path(interface, unzip_dir)
    if not library.is_file():
        binaries = unzip_dir / "binaries"
        have = sorted(p.name for p in binaries.iterdir()) if binaries.is_dir() else []
        raise ParameterError(
            f"FMU {str(path)!r} has no binary for this platform: no "
            f"{library.relative_to(unzip_dir)} (binaries for: {', '.join(have) or 'none'}; "
            "an FMU with sources only is compiled by: fmpy compile FILE.fmu)"
        )


def _remove(unzip_dir: str) -> None:
    """Delete the unpacked FMU, unless the process stands in it: a working directory that
    no longer exists would break every relative path (and later FMUs) of the process."""
    try:
        cwd = Path.cwd()
    except OSError:  # the working directory is already gone: nothing left to protect
        cwd = None
    folder = Path(unzip_dir).resolve()
    if cwd is not None and (cwd == folder or folder in cwd.parents):
        return  # a temporary folder left behind is the lesser harm
    shutil.rmtree(unzip_dir, ignore_errors=True)


def _release(instance: FmuInstance, unzip_dir: str) -> None:
    """The block's finalizer: free a live instance, unload the library, delete the files."""
    with contextlib.suppress(Exception):  # at collection nobody is left to tell
        instance.stop()
    instance.unload()
    _remove(unzip_dir)


class FMU(Block):
    """An FMI 2.0 or 3.0 co-simulation FMU as a block, through fmpy.

    ``bb.blocks.FMU("controller.fmu", inputs=["phi"], outputs=["force"])`` makes a
    block with an input port ``phi`` and an output port ``force`` (width 1 each)
    mapped to the FMU's variables of those names; its sample time is the
    communication step. See the module docstring for which step's outputs the
    diagram sees.

    Args:
        fmu: path of the ``.fmu`` file.
        inputs: the FMU variables (causality input, Real/Float64) fed by the block's
            inputs: a list of names (ports named alike) or a mapping port name ->
            variable name. Default: every Real input of the FMU.
        outputs: the FMU variables (causality output, Real/Float64) the block's
            outputs show, in the same forms. Default: every Real output.
        step_size: the communication step h (s): the block's sample period, a whole
            multiple of the diagram's base step. Default: the FMU's DefaultExperiment
            stepSize. A step other than that is refused for an FMU that declares
            canHandleVariableCommunicationStepSize = false.
        parameters: parameter name -> start value (Real/Float64, Integer/Int32 or
            Boolean), set after instantiation, before initialization, every run.
        direct_feedthrough: False (default) or True, see the module docstring.
        name: the block's name (and the FMU instance's); default: the file's stem in
            snake_case (``PidController.fmu`` -> ``pid_controller``).
        fmi_call_logger: called with each FMI call, its arguments and status as a
            line of text (fmpy's call log), e.g. ``print``; for debugging an FMU.
        fmu_logging: the ``loggingOn`` the FMU is instantiated with. True (default):
            what it logs is kept (the last 20 messages) for an error's text; False
            asks a chatty FMU to keep quiet (its errors then may come without a reason).

    Raises:
        ParameterError: the file is missing or not an FMU, its archive breaks the
            unpacking limits (``blockbridge.fmi.fmu_archive``: 256 MiB, 10,000 files),
            a parameter or step is wrong.
        DiagramError: an input/output names no such variable, one of another
            causality, or one that is not a scalar Real/Float64; the message names
            the FMU file and the variable.

    In a run, an FMU call that returns Discard, Error or Fatal raises
    ``blockbridge.fmi.fmu_error.FMUError`` (a ``bb.Error``) naming the FMU, the
    call, the time and the messages the FMU logged.
    """

    def __init__(
        self,
        fmu: str | os.PathLike[str],
        inputs: Sequence[str] | Mapping[str, str] | None = None,
        outputs: Sequence[str] | Mapping[str, str] | None = None,
        *,
        step_size: float | None = None,
        parameters: Mapping[str, float | int | bool] | None = None,
        direct_feedthrough: bool = False,
        name: str | None = None,
        fmi_call_logger: Callable[[str], None] | None = None,
        fmu_logging: bool = True,
    ) -> None:
        path = Path(fmu)
        model = _read_model_description(path)
        interface = describe(path, model, inputs, outputs, parameters, step_size)
        for flag, value in (("direct_feedthrough", direct_feedthrough), ("fmu_logging", fmu_logging)):
            if not isinstance(value, bool):
                raise ParameterError(
                    f"FMU {str(path)!r}: {flag} = {value!r} is invalid: expected True or False"
                )
        super().__init__(
            inputs={port: 1 for port in interface.input_ports},
            outputs={port: 1 for port in interface.output_ports},
            sample_time=interface.step_size,
            direct_feedthrough=direct_feedthrough,
            name=name if name is not None else _default_name(path),
        )
        self.interface: FmuInterface = interface
        self._sets_inputs_in_outputs = direct_feedthrough
        unzip_dir = tempfile.mkdtemp(prefix=f"bb-fmu-{self.name}-")
        try:
            unpack(path, Path(unzip_dir))
            _check_binary(path, interface, Path(unzip_dir))
        except ParameterError:
            _remove(unzip_dir)
            raise
        self._instance = make_instance(interface, Path(unzip_dir), self.name, fmi_call_logger, fmu_logging)
        self._finalizer = weakref.finalize(self, _release, self._instance, unzip_dir)
        # the engine's port views, fetched once per run (u and y are made once per run)
        self._u: PortMap | None = None
        self._y: PortMap | None = None
        self._u_views: list[np.ndarray] = []
        self._y_pairs: list[tuple[np.ndarray, np.ndarray]] = []
        # one-element views of the FMU's output values, matched with the ports
        self._out_slices = [self._instance.outputs[i : i + 1] for i in range(len(interface.output_ports))]

    # -- callbacks -------------------------------------------------------
    def initialize(self, ctx: Context) -> None:
        """Instantiate, set the parameters, initialize at the run's start time."""
        try:
            self._instance.start(ctx.t)
        except BaseException:
            self._instance.stop()  # the engine calls terminate only after initialize returned
            raise

    def outputs(self, ctx: Context, u: PortMap, y: PortMap) -> None:
        """Read the FMU's outputs at t_k (after setting the inputs of t_k when feedthrough)."""
        if self._sets_inputs_in_outputs:
            self._read_inputs(u)
            self._instance.set_inputs(ctx.t)
        self._instance.get_outputs(ctx.t)
        if y is not self._y:
            self._y = y
            ports = self.interface.output_ports
            self._y_pairs = [(y[p], s) for p, s in zip(ports, self._out_slices, strict=True)]
        for port_view, value in self._y_pairs:
            np.copyto(port_view, value)

    def update(self, ctx: Context, u: PortMap) -> None:
        """Set the inputs of t_k and doStep(t_k, h)."""
        self._read_inputs(u)
        t = ctx.t
        self._instance.set_inputs(t)
        if self._instance.do_step(t, self.interface.step_size):
            ctx.request_stop(f"FMU {str(self.interface.path)!r} asked to terminate at t = {t:.9g} s")

    def resume(self, ctx: Context) -> None:
        """Refused: the instance was freed when the last run ended."""
        raise ParameterError(
            f"block {self.name!r}: an FMU block's instance is freed when its run ends, so the run cannot "
            "be resumed; run without resume"
        )

    def terminate(self, ctx: Context) -> None:
        """Terminate and free the instance (also after an error)."""
        # the port views belong to this run's buffers: none is kept past it
        self._u = self._y = None
        self._u_views, self._y_pairs = [], []
        self._instance.stop()

    def _read_inputs(self, u: PortMap) -> None:
        if not self.interface.input_ports:
            return
        if u is not self._u:
            self._u = u
            self._u_views = [u[p] for p in self.interface.input_ports]
        np.concatenate(self._u_views, out=self._instance.inputs)
