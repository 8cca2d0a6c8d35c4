"""Gymnasium environments on any blockbridge plant: one (``PlantEnv``) or N (``PlantVectorEnv``).

``PlantVectorEnv`` is a native ``gymnasium.vector.VectorEnv``: its N copies
step in lockstep on one ``bb.Batch`` in C++, not one environment after the
other. It autoresets in Gymnasium 1.x's NEXT_STEP mode: the step that ends
an episode returns its last observation with terminated or truncated set;
the next ``step`` resets that copy (its action ignored), returning the reset
observation with reward 0 and terminated = truncated = False.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .rollouts import Rollouts
from .task import FloatArray, PlantTask


def _spaces(task: PlantTask) -> tuple[spaces.Box, spaces.Space[Any]]:
    d = len(task.observations)
    observation = spaces.Box(-np.inf, np.inf, shape=(d,), dtype=np.float64)
    if task.discrete is not None:
        return observation, spaces.Discrete(len(task.discrete))
    low = np.asarray(task.action_low, dtype=np.float64)
    high = np.asarray(task.action_high, dtype=np.float64)
    return observation, spaces.Box(low, high, dtype=np.float64)


class _Actions:
    """An action (batch) as the plant input values it applies, (N, len(actions))."""

    def __init__(self, task: PlantTask, space: spaces.Space[Any]) -> None:
        self.task = task
        self.space = space
        self.table = None if task.discrete is None else np.asarray(task.discrete, dtype=np.float64)

    def values(self, actions: Any, n: int) -> FloatArray:
        a = np.asarray(actions)
        if self.table is not None:
            index = a.astype(np.int64).reshape(n)
            if index.min() < 0 or index.max() >= self.table.size:
                raise ValueError(f"action {a.tolist()} outside Discrete({self.table.size})")
            return self.table[index].reshape(n, 1)
        values = a.astype(np.float64).reshape(n, len(self.task.actions))
        if not np.isfinite(values).all():
            raise ValueError(f"action {a.tolist()} is not finite")
        assert isinstance(self.space, spaces.Box)
        return np.clip(values, self.space.low, self.space.high)


def _initial(task: PlantTask, rng: np.random.Generator, n: int) -> FloatArray | None:
    return None if task.initial_state is None else np.asarray(task.initial_state(rng, n), dtype=np.float64)


class PlantVectorEnv(VectorEnv):  # type: ignore[type-arg]
    """N copies of a task, stepped in lockstep by the C++ batch engine.

    Args:
        task: the ``PlantTask``.
        num_envs: N.
        threads: threads the copies step on (results do not depend on it).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}  # noqa: RUF012 (Gymnasium's)

    def __init__(self, task: PlantTask, num_envs: int = 1, *, threads: int = 1) -> None:
        self.task = task
        self.num_envs = int(num_envs)
        self._rollouts = Rollouts(task, self.num_envs, threads)
        self.single_observation_space, self.single_action_space = _spaces(task)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._actions = _Actions(task, self.single_action_space)
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._started = False

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[FloatArray, dict[str, Any]]:
        """Resets every copy (seeded: the same seed gives the same episodes)."""
        if isinstance(seed, list):
            seed = seed[0]
        super().reset(seed=seed)
        if self._started:
            self._rollouts.close()
        obs = self._rollouts.start(_initial(self.task, self.np_random, self.num_envs))
        self._started = True
        self._steps[:] = 0
        self._autoreset[:] = False
        return obs, {}

    def step(self, actions: Any) -> tuple[FloatArray, FloatArray, Any, Any, dict[str, Any]]:
        if not self._started:
            raise RuntimeError("PlantVectorEnv.step before reset()")
        self._rollouts.act(self._actions.values(actions, self.num_envs))
        resetting = np.flatnonzero(self._autoreset)
        if resetting.size:
            states = _initial(self.task, self.np_random, resetting.size)
            self._rollouts.restart([int(i) for i in resetting], states)
        obs = self._rollouts.observe()
        self._steps += 1
        stopped = ~self._rollouts.active()  # a copy the plant itself stopped (diverged, its limits)
        terminated = self.task.is_terminated(obs) | stopped
        truncated = np.zeros(self.num_envs, dtype=bool)
        if self.task.max_steps is not None:
            truncated = (self._steps >= self.task.max_steps) & ~terminated
        applied = self._actions.values(actions, self.num_envs)
        rewards = self.task.rewards(obs, applied, terminated)
        # NEXT_STEP: the copies reset in this call return the reset observation, reward 0, not done
        rewards[resetting] = 0.0
        terminated[resetting] = False
        truncated[resetting] = False
        self._steps[resetting] = 0
        self._autoreset = terminated | truncated
        return obs, rewards, terminated, truncated, {}

    def close_extras(self, **kwargs: Any) -> None:
        if self._started:
            self._rollouts.close()
            self._started = False


class PlantEnv(gym.Env):  # type: ignore[type-arg]
    """One copy of a task as a ``gymnasium.Env`` (the same engine as ``PlantVectorEnv``)."""

    metadata = {"render_modes": []}  # noqa: RUF012 (Gymnasium's attribute)

    def __init__(self, task: PlantTask) -> None:
        self.task = task
        self._rollouts = Rollouts(task, 1)
        self.observation_space, self.action_space = _spaces(task)
        self._actions = _Actions(task, self.action_space)
        self._steps = 0
        self._started = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[FloatArray, dict[str, Any]]:
        super().reset(seed=seed)
        if self._started:
            self._rollouts.close()
        obs = self._rollouts.start(_initial(self.task, self.np_random, 1))
        self._started = True
        self._steps = 0
        return obs[0], {}

    def step(self, action: Any) -> tuple[FloatArray, float, bool, bool, dict[str, Any]]:
        if not self._started:
            raise RuntimeError("PlantEnv.step before reset()")
        values = self._actions.values(action, 1)
        self._rollouts.act(values)
        obs = self._rollouts.observe()
        self._steps += 1
        terminated = bool(self.task.is_terminated(obs)[0] or not self._rollouts.active()[0])
        truncated = self.task.max_steps is not None and self._steps >= self.task.max_steps and not terminated
        reward = float(self.task.rewards(obs, values, np.array([terminated]))[0])
        return obs[0], reward, terminated, bool(truncated), {}

    def close(self) -> None:
        if self._started:
            self._rollouts.close()
            self._started = False
