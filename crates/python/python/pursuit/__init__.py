"""Spiders chase randomly moving flies on a grid: the pursuit benchmark's Rust
world from Python.

- :func:`parallel_env` / :func:`env`: PettingZoo ``ParallelEnv`` / AEC forms;
- :class:`VecEnv`: many worlds stepped in Rust per call, into NumPy arrays;
- :func:`evaluate`: ``cargo xtask eval --json`` on the same paired seeds;
- :mod:`pursuit.policies`: ``closest``, ``rollout`` and every other method as
  per-step policies;
- :func:`kernels`: the SIMD level of Burn's kernels here, which a trained
  model's results depend on (record it beside them).
"""

from . import policies
from ._env import NAME, PursuitParallelEnv, env, parallel_env
from ._eval import evaluate
from ._pursuit import episode_seed, kernels, methods
from ._vec import VecEnv

__all__ = [
    "NAME",
    "PursuitParallelEnv",
    "VecEnv",
    "env",
    "episode_seed",
    "evaluate",
    "kernels",
    "methods",
    "parallel_env",
    "policies",
]
