"""pid_law.PidLaw as an FMI 3.0 co-simulation FMU (pythonfmu3): phi in, force out.

`stop_at` >= 0 makes doStep ask the master to end the simulation from that time on
(terminateSimulation = true); `raise_at` >= 0 makes it raise a Python exception then
(pythonfmu3 returns fmi3Error and logs the exception).
"""

from pid_law import PidLaw
from pythonfmu3 import DefaultExperiment, Float64, Fmi3Causality, Fmi3Slave, Fmi3StepResult, Fmi3Variability


class PidController3(Fmi3Slave):
    author = "blockbridge tests"
    description = "Discrete PID (bb.blocks.PID's equations), phi in, force out"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time = 0.0
        self.kp = 0.0
        self.ki = 0.0
        self.kd = 0.0
        self.n = 100.0
        self.setpoint = 0.0
        self.stop_at = -1.0
        self.raise_at = -1.0
        self.phi = 0.0
        self.force = 0.0
        self.law = PidLaw()
        self.register_variable(
            Float64("time", causality=Fmi3Causality.independent, variability=Fmi3Variability.continuous)
        )
        for name in ("kp", "ki", "kd", "n", "setpoint", "stop_at", "raise_at"):
            self.register_variable(
                Float64(name, causality=Fmi3Causality.parameter, variability=Fmi3Variability.tunable)
            )
        self.register_variable(Float64("phi", causality=Fmi3Causality.input))
        self.register_variable(Float64("force", causality=Fmi3Causality.output))

    def do_step(self, current_time, step_size):
        if 0.0 <= self.raise_at <= current_time:
            raise RuntimeError(f"raise_at = {self.raise_at} reached at t = {current_time}")
        if 0.0 <= self.stop_at <= current_time:
            return Fmi3StepResult(terminateSimulation=True)
        self.force = self.law.step(self.kp, self.ki, self.kd, self.n, self.setpoint, self.phi, step_size)
        self.time = current_time + step_size
        return True
