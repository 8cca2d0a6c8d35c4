"""What a Gymnasium environment on a blockbridge plant is: the task, defined once.

A ``PlantTask`` names the plant (a factory), the plant outputs observed,
the plant inputs acted on (their Box bounds: the actuator limits), the control
period in physics steps, the initial-state distribution, the reward, the
termination and the truncation. ``PlantEnv`` and ``PlantVectorEnv`` run any
task; ``blockbridge.gym.tasks`` has the registered ones.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from .._core import ParameterError

FloatArray = npt.NDArray[np.float64]
# reward(obs, action, terminated) -> (N,) rewards; obs (N, d) after the step, action (N, m) applied
RewardFn = Callable[[FloatArray, FloatArray, npt.NDArray[np.bool_]], FloatArray]
# terminated(obs) -> (N,) bool
TerminatedFn = Callable[[FloatArray], npt.NDArray[np.bool_]]
# initial_state(rng, n) -> (n, states) true plant states in the plant's state order
InitialStateFn = Callable[[np.random.Generator, int], FloatArray]


@dataclass(frozen=True)
class PlantTask:
    """A control task on a plant, for ``PlantEnv`` / ``PlantVectorEnv``.

    Args:
        make_plant: ``make_plant(i) -> plant`` (a C++ plant: ``bb.CartPole``,
            ``bb.UrdfPlant``, ...), copy i of a vector env.
        observations: the plant outputs observed (after its sensor models),
            in this order; each width-1 output is one observation entry.
        actions: the plant inputs the action drives; inputs not named are
            held at 0.
        action_low, action_high: the Box bounds of a continuous action (the
            actuator limits), one per action input.
        discrete: for a Discrete action space instead: the input value of
            each action index (one actuated input), e.g. (-10.0, 10.0).
        control_steps: physics steps per action (the control period is
            control_steps x the plant's dt), >= 1.
        max_steps: actions per episode before truncation (None: never).
        initial_state: draws the true initial states, ``(rng, n) -> (n, states)``;
            None: the plant's own initial state.
        terminate_bounds: observation name -> bound: the episode terminates
            once |that observation| exceeds it.
        terminated: a callable ``obs -> bool array`` (added to the bounds).
        reward: ``(obs, action, terminated) -> rewards``; None: 1 per step.
        observation_sign: observation name -> factor applied to it (a
            different sign convention, e.g. -1 for CartPole-v1's theta).
    """

    make_plant: Callable[[int], Any]
    observations: Sequence[str]
    actions: Sequence[str]
    action_low: Sequence[float] | None = None
    action_high: Sequence[float] | None = None
    discrete: Sequence[float] | None = None
    control_steps: int = 1
    max_steps: int | None = None
    initial_state: InitialStateFn | None = None
    terminate_bounds: Mapping[str, float] = field(default_factory=dict)
    terminated: TerminatedFn | None = None
    reward: RewardFn | None = None
    observation_sign: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if (
            isinstance(self.control_steps, bool)
            or not isinstance(self.control_steps, int)
            or self.control_steps < 1
        ):
            raise ParameterError(
                f"PlantTask: control_steps = {self.control_steps!r}: expected a whole number >= 1"
            )
        if self.max_steps is not None and (not isinstance(self.max_steps, int) or self.max_steps < 1):
            raise ParameterError(
                f"PlantTask: max_steps = {self.max_steps!r}: expected a whole number >= 1 or None"
            )
        if not self.actions:
            raise ParameterError("PlantTask: actions names no plant input")
        if self.discrete is not None:
            if len(self.actions) != 1 or len(self.discrete) < 2:
                raise ParameterError(
                    "PlantTask: discrete= maps action indices onto one input: give one action input and "
                    f"at least two values (got actions={list(self.actions)}, discrete={self.discrete!r})"
                )
        elif self.action_low is None or self.action_high is None:
            raise ParameterError(
                "PlantTask: a continuous action needs action_low and action_high (its limits)"
            )
        elif not (len(self.action_low) == len(self.action_high) == len(self.actions)):
            raise ParameterError(
                f"PlantTask: action_low/action_high need one bound per action input {list(self.actions)}"
            )
        unknown = [k for k in (*self.terminate_bounds, *self.observation_sign) if k not in self.observations]
        if unknown:
            raise ParameterError(f"PlantTask: {unknown} are not observations ({list(self.observations)})")

    def is_terminated(self, obs: FloatArray) -> npt.NDArray[np.bool_]:
        """The bounds, then the callable, on a batch of observations (N, d)."""
        done = np.zeros(obs.shape[0], dtype=bool)
        for name, bound in self.terminate_bounds.items():
            done |= np.abs(obs[:, list(self.observations).index(name)]) > bound
        if self.terminated is not None:
            done |= np.asarray(self.terminated(obs), dtype=bool)
        return done

    def rewards(self, obs: FloatArray, action: FloatArray, terminated: npt.NDArray[np.bool_]) -> FloatArray:
        if self.reward is None:
            return np.ones(obs.shape[0])
        return np.asarray(self.reward(obs, action, terminated), dtype=np.float64)
