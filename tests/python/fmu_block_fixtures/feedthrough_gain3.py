"""feedthrough_gain.py's y = sign k u (0 when not enabled) as an FMI 3.0 FMU (pythonfmu3).

`k` (Float64), `sign` (Int32) and `enabled` (Boolean) are the parameter types a block
sets by name through FMI 3.0's own calls; `y`'s getter computes the output when read.
"""

from pythonfmu3 import Boolean, Float64, Fmi3Causality, Fmi3Slave, Fmi3Variability, Int32


class FeedthroughGain3(Fmi3Slave):
    author = "blockbridge tests"
    description = "y = sign k u, read through at once"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time = 0.0
        self.k = 2.0
        self.sign = 1
        self.enabled = True
        self.u = 0.0
        self.register_variable(
            Float64("time", causality=Fmi3Causality.independent, variability=Fmi3Variability.continuous)
        )
        tunable = {"causality": Fmi3Causality.parameter, "variability": Fmi3Variability.tunable}
        self.register_variable(Float64("k", **tunable))
        self.register_variable(Int32("sign", **tunable))
        self.register_variable(Boolean("enabled", **tunable))
        self.register_variable(Float64("u", causality=Fmi3Causality.input))
        self.register_variable(Float64("y", causality=Fmi3Causality.output, getter=self._y))

    def _y(self):
        return self.sign * self.k * self.u if self.enabled else 0.0

    def do_step(self, current_time, step_size):
        self.time = current_time + step_size
        return True
