"""The discrete PID both fixture FMUs run (pid_controller.py: FMI 2.0, pid_controller3.py: 3.0).

The equations of bb.blocks.PID (cpp/blocks/include/bb/blocks/pid.hpp) with b = c = 1 and no
output limits, written again here in the same floating-point order, so the two give the
same bits: with Ts the sample period, at each hit
    e = r - y,  D = (D + kd n (e - e_prev)) / (1 + n Ts),  u = kp e + I + D,  I += ki Ts e
(e_prev = e on the first hit). In an FMU, doStep(t_k, h) computes u from the y set at t_k
and the master reads it at t_k+1: the co-simulation's one-step delay.
"""


class PidLaw:
    def __init__(self):
        self.integral = 0.0
        self.derivative = 0.0
        self.prev_e_d = 0.0
        self.started = False

    def step(self, kp, ki, kd, n, r, y, ts):
        """The output of this hit; advances the state to the next."""
        e = r - y
        e_d = r - y
        e_d_prev = self.prev_e_d if self.started else e_d
        d = (self.derivative + kd * n * (e_d - e_d_prev)) / (1.0 + n * ts)
        v = kp * (r - y) + self.integral + d
        self.integral += ki * ts * e
        self.derivative = d
        self.prev_e_d = e_d
        self.started = True
        return v
