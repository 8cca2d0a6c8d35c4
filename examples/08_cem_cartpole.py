"""Solve blockbridge/CartPoleODE-v1 (CartPole-v1's task on the ODE plant) with the cross-entropy method.

The policy is linear, push right when w . obs + b > 0; the cross-entropy
method samples a population of (w, b), scores each by its episode return,
and refits a Gaussian to the best fifth. Every episode of a generation runs
at once: one native vector env of population x episodes copies, stepped in
lockstep in C++ (numpy only, no RL library). Solved is CartPole-v1's
threshold: a mean return >= 475 over 100 episodes.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

import blockbridge.gym  # noqa: F401  (registers the ids)

ENV_ID = "blockbridge/CartPoleODE-v1"
SOLVED = 475.0


def returns(params: np.ndarray, episodes: int, seed: int) -> np.ndarray:
    """Each policy's mean first-episode return over `episodes` episodes, (P,); a row is (w (4), b)."""
    p = params.shape[0]
    env = gym.make_vec(ENV_ID, num_envs=p * episodes)
    obs, _ = env.reset(seed=seed)
    w = np.repeat(params, episodes, axis=0)  # copy j runs policy j // episodes
    total = np.zeros(p * episodes)
    running = np.ones(p * episodes, dtype=bool)
    while running.any():
        actions = (np.einsum("ij,ij->i", obs, w[:, :4]) + w[:, 4] > 0).astype(np.int64)
        obs, reward, terminated, truncated, _ = env.step(actions)
        total += reward * running
        running &= ~(terminated | truncated)  # later episodes (autoreset) are not counted
    env.close()
    return total.reshape(p, episodes).mean(axis=1)


def solve(
    seed: int = 0, population: int = 32, episodes: int = 2, generations: int = 20
) -> tuple[np.ndarray, int]:
    """The cross-entropy method: the mean policy once the best fifth averages 500; the generations used."""
    rng = np.random.default_rng(seed)
    mean, std = np.zeros(5), np.ones(5)
    elite = max(2, population // 5)
    for generation in range(1, generations + 1):
        params = mean + std * rng.standard_normal((population, 5))
        scores = returns(params, episodes, seed=int(rng.integers(2**31)))
        best = params[np.argsort(scores)[-elite:]]
        mean, std = best.mean(axis=0), best.std(axis=0) + 0.05 / generation
        print(
            f"generation {generation:2d}: mean return {scores.mean():6.1f}, "
            f"elite {np.sort(scores)[-elite:].mean():6.1f}"
        )
        if np.sort(scores)[-elite:].mean() >= 500.0:
            return mean, generation
    return mean, generations


def main() -> None:
    start = time.perf_counter()
    policy, generations = solve()
    score = returns(policy[None, :], episodes=100, seed=12345)[0]
    wall = time.perf_counter() - start
    verdict = "solved" if score >= SOLVED else "NOT solved"
    print(
        f"policy w = {np.round(policy[:4], 3).tolist()}, b = {policy[4]:.3f} after {generations} generations"
    )
    print(
        f"mean return over 100 episodes: {score:.1f} ({verdict}, threshold {SOLVED:.0f}); "
        f"wall time {wall:.1f} s"
    )


if __name__ == "__main__":
    main()
