"""y = k u as a pythonfmu co-simulation FMU whose output follows its input at once.

`y`'s getter computes k u when read, so after fmiSetReal(u) at a communication point
fmiGetReal(y) already answers with the new input: an FMU with direct feedthrough, the
fixture of bb.blocks.FMU(direct_feedthrough=True). `steps` counts doStep calls; `mode`
is an Integer output (a type no block port carries).
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class FeedthroughGain(Fmi2Slave):
    author = "blockbridge tests"
    description = "y = k u, read through at once"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 2.0
        self.u = 0.0
        self.steps = 0.0
        self.mode = 1
        self.register_variable(
            Real("k", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
        )
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output, getter=lambda: self.k * self.u))
        self.register_variable(Real("steps", causality=Fmi2Causality.output))
        self.register_variable(
            Integer("mode", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete)
        )

    def do_step(self, current_time, step_size):
        self.steps += 1.0
        return True
