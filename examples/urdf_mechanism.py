"""Your own mechanism: a URDF of a few lines, simulated on ODE, held by a Python PD block.

The arm below is a 0.5 kg link on a shoulder joint about y, its centre 0.3 m
out along x; its <transmission> makes "shoulder" actuated, so the plant has
the input "shoulder.effort" (N m, clamped to the URDF's effort limit) and the
outputs "shoulder.q" (rad) and "shoulder.qd" (rad/s).
"""

from __future__ import annotations

import math

import blockbridge as bb

ARM = """
<robot name="arm">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <origin xyz="0.3 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0 -1 0"/>
    <limit effort="5" velocity="10" lower="-1.5" upper="1.5"/>
    <dynamics damping="0.01"/>
  </joint>
  <transmission name="shoulder_drive">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder"/>
    <actuator name="shoulder_motor"/>
  </transmission>
</robot>
"""


class HoldAngle(bb.Block):
    """PD on the shoulder plus gravity compensation: torque = m g d cos q + kp (ref - q) - kd qd."""

    def __init__(self, ref: float) -> None:
        # its own port names are identifiers, so u.q and y.torque read them; the wiring
        # below connects them to the plant's dotted names (shoulder.q, shoulder.effort)
        super().__init__(inputs={"q": 1, "qd": 1}, outputs={"torque": 1}, name="hold")
        self.ref = ref

    def outputs(self, ctx: bb.Context, u: bb.Ports, y: bb.Ports) -> None:
        gravity = 0.5 * 9.81 * 0.3 * math.cos(u.q)
        y.torque = gravity + 20.0 * (self.ref - u.q) - 2.0 * u.qd


def main() -> None:
    plant = bb.UrdfPlant(ARM, dt=1e-3, q0={"shoulder": 0.0})  # the XML text itself, or a path
    print(f"joints {plant.joints}, links {plant.links}")
    print(f"outputs {plant.state_names}, inputs {plant.input_names}")
    sim = bb.Simulation(plant, dt=1e-3)
    hold = sim.add(HoldAngle(ref=0.8))
    sim.connect(plant.output("shoulder.q"), hold.input("q"))
    sim.connect(plant.output("shoulder.qd"), hold.input("qd"))
    sim.connect(hold.output("torque"), plant.input("shoulder.effort"))
    result = sim.run(3.0, log=["plant.shoulder.q", "plant.shoulder.effort_applied"])
    q = result["plant.shoulder.q"]
    effort = result["plant.shoulder.effort_applied"]
    print(f"shoulder.q: {q[0]:.3f} -> {q[-1]:.4f} rad (asked 0.8)")
    print(f"peak effort {abs(effort).max():.2f} N m (the URDF's limit: 5)")


if __name__ == "__main__":
    main()
