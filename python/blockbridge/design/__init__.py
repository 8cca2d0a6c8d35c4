"""Controller design: PID tuning, LQR and observers, from linear models.

Everything numerical comes from python-control (impulse responses, feedback,
margins, Riccati equations, pole placement, ZOH discretization); this module
only sets up the problems, checks the arguments and packs the results, each
with a ``block()`` that builds the matching ``bb.blocks`` controller::

    from blockbridge import design
    pid = design.tune_pid(peak_phi=0.05, settling_time=2.0)
    sim.close_loop(pid.block())
    lqr = design.lqr()                 # the Control Tutorials' K and Nbar
    obs = design.observer()            # estimates x_dot, phi_dot from x and phi
    mpc = design.mpc(None, R=0.1, dt=0.02, horizon=50, u_min=-15, u_max=15)  # OSQP (blockbridge.mpc)

``tune_pid``, ``pid_metrics``, ``lqr``, ``dlqr`` and ``observer`` take a
linear system, any ``control.StateSpace`` (e.g. ``models.linearize_plant(plant)``
of any plant; its state, input and output names name the blocks' ports), or,
as a convenience for the cart-pole, ``params``: a ``models.CartPoleParams``, a
``bb.CartPole`` (its parameters are read) or None (the defaults), which means
``models.linearize(params)`` with the cart-pole's defaults (the Control
Tutorials' Q, the cart and tip disturbances); or any other plant at its operating
point. Every design (``mpc``, ``tune_cascade`` too) takes ``at=`` an operating point
(``plant.equilibrium(...)``, ``blockbridge.operating_point``): it linearizes there and its
block regulates to it, u = u* - K (x - x*). The system comes first, then the weights, and
``dt`` (and mpc's ``horizon``) by keyword. The cascade is the cart-pole's own. Sign
convention on the cart-pole: the plant's, i.e. the Control Tutorials' (phi = 0 upright,
phi > 0 leaning to -x), so their numbers hold unchanged.

One concept per module: ``pid_tuning`` (PID), ``cascade`` (the cart-pole's cascade),
``state_feedback`` (LQR), ``estimation`` (observer, Kalman), ``predictive`` (the MPC front
door), ``targets`` (what a design is made for, and the argument checks they share). The
package re-exports each one's public names: ``design.lqr(...)``.
"""

from ..closed_loop import DISTURBANCE_INPUTS, PidGains
from ..comparison import Comparison, compare
from ..linearization import port_names
from ..margins import LoopMargins, loop_margins
from ..models import ParamsLike
from ..settling import SETTLE_BAND_RAD, settling_time
from ..siso_loop import SisoPlant
from .cascade import CASCADE_KI_RATIOS, CASCADE_Q_X, CascadeDesign, cascade_metrics, tune_cascade
from .estimation import OBSERVER_INPUTS, OBSERVER_OUTPUTS, ObserverDesign, observer
from .pid_tuning import PidDesign, pid_metrics, tune_pid
from .predictive import MPC_SLACK_WEIGHT, mpc
from .state_feedback import DEFAULT_Q, LqrDesign, dlqr, lqr
from .targets import DEFAULT_SETTLE_BAND, RESPONSE_DT, SYSTEM_DISTURBANCE, Designable

__all__ = [
    "CASCADE_KI_RATIOS",
    "CASCADE_Q_X",
    "DEFAULT_Q",
    "DEFAULT_SETTLE_BAND",
    "DISTURBANCE_INPUTS",
    "MPC_SLACK_WEIGHT",
    "OBSERVER_INPUTS",
    "OBSERVER_OUTPUTS",
    "RESPONSE_DT",
    "SETTLE_BAND_RAD",
    "SYSTEM_DISTURBANCE",
    "CascadeDesign",
    "Comparison",
    "Designable",
    "LoopMargins",
    "LqrDesign",
    "ObserverDesign",
    "ParamsLike",
    "PidDesign",
    "PidGains",
    "SisoPlant",
    "cascade_metrics",
    "compare",
    "dlqr",
    "loop_margins",
    "lqr",
    "mpc",
    "observer",
    "pid_metrics",
    "port_names",
    "settling_time",
    "tune_cascade",
    "tune_pid",
]
