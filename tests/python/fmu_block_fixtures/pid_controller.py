"""pid_law.PidLaw as an FMI 2.0 co-simulation FMU (pythonfmu): phi in, force out.

`fail_at` >= 0 makes doStep log an error and return fmi2Error from that time on (the
error-path tests).
"""

from pid_law import PidLaw
from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status


class PidController(Fmi2Slave):
    author = "blockbridge tests"
    description = "Discrete PID (bb.blocks.PID's equations), phi in, force out"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.001)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.kp = 0.0
        self.ki = 0.0
        self.kd = 0.0
        self.n = 100.0
        self.setpoint = 0.0
        self.fail_at = -1.0
        self.phi = 0.0
        self.force = 0.0
        self.law = PidLaw()
        for name in ("kp", "ki", "kd", "n", "setpoint", "fail_at"):
            self.register_variable(
                Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
            )
        self.register_variable(Real("phi", causality=Fmi2Causality.input))
        self.register_variable(Real("force", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        if 0.0 <= self.fail_at <= current_time:
            self.log(f"fail_at = {self.fail_at} reached at t = {current_time}", Fmi2Status.error)
            return False
        self.force = self.law.step(self.kp, self.ki, self.kd, self.n, self.setpoint, self.phi, step_size)
        return True
