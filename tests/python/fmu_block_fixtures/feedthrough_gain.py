"""y = sign k u (0 when not enabled) as a pythonfmu co-simulation FMU whose output follows
its input at once.

`y`'s getter computes it when read, so after fmiSetReal(u) at a communication point
fmiGetReal(y) already answers with the new input: an FMU with direct feedthrough, the
fixture of bb.blocks.FMU(direct_feedthrough=True). `k` (Real), `sign` (Integer) and
`enabled` (Boolean) are parameters of each type a block sets by name, `label` (String)
one it does not; `steps` counts
doStep calls; `mode` is an Integer output (a type no block port carries).
"""

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String


class FeedthroughGain(Fmi2Slave):
    author = "blockbridge tests"
    description = "y = sign k u, read through at once"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.k = 2.0
        self.sign = 1
        self.enabled = True
        self.label = "gain"
        self.u = 0.0
        self.steps = 0.0
        self.mode = 1
        tunable = {"causality": Fmi2Causality.parameter, "variability": Fmi2Variability.tunable}
        self.register_variable(Real("k", **tunable))
        self.register_variable(Integer("sign", **tunable))
        self.register_variable(Boolean("enabled", **tunable))
        self.register_variable(String("label", **tunable))
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output, getter=self._y))
        self.register_variable(Real("steps", causality=Fmi2Causality.output))
        self.register_variable(
            Integer("mode", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete)
        )

    def _y(self):
        return self.sign * self.k * self.u if self.enabled else 0.0

    def do_step(self, current_time, step_size):
        self.steps += 1.0
        return True
