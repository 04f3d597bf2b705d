"""Many worlds stepped in Rust in one call, writing into NumPy arrays made
once: the vectorised environment for learners that batch their own forward
passes."""

from __future__ import annotations

import os
from typing import Any, Mapping, Optional, Tuple, Union

import numpy as np

from . import _options
from ._pursuit import VecEnv as _NativeVecEnv

# The action type the native step takes without a conversion. Compared by
# identity: NumPy's native-order int64 descriptor is one object, and an
# equality test against the scalar type would build a descriptor per call.
# Any other descriptor, an equal one included, only takes the slower path.
_INT64 = np.dtype(np.int64)


class VecEnv:
    """``num_envs`` worlds, each resetting itself when its episode ends.

    ``step(actions)`` takes integer actions of shape ``[num_envs, spiders]``
    (int64 avoids a conversion) and returns ``(obs, rewards, terminated,
    truncated)``: ``obs`` ``[num_envs, spiders, obs_len]`` float32,
    ``rewards`` ``[num_envs, spiders]`` float32, the flags ``[num_envs]``
    bool. These are the same arrays every step, overwritten in place (copy
    them to keep them). Where an episode ended, ``obs`` already holds the
    next episode's first observation; ``final_obs``, ``episode_return`` and
    ``episode_length`` hold the ended episode's last observation, team
    reward and length.

    Copy ``e``'s episodes are seeded from ``seed``, ``e`` and its episode
    count. ``threads`` > 1 steps copies on that many threads (0: one per
    core); results are bit for bit those of ``threads=1``. The other keyword
    arguments are :func:`pursuit.parallel_env`'s.
    """

    def __init__(
        self,
        num_envs: int,
        spiders: int = 4,
        flies: int = 10,
        rules: Union[str, "os.PathLike[str]"] = "paper",
        *,
        seed: int = 0,
        threads: int = 1,
        width: Optional[int] = None,
        height: Optional[int] = None,
        max_cycles: Optional[int] = None,
        reward: str = "hungarian",
        reward_weights: Optional[Mapping[str, Any]] = None,
        baseline_step: Optional[float] = None,
        observation: str = "agent",
        parity: bool = False,
        blocked: bool = False,
        max_flies: Optional[int] = None,
    ) -> None:
        self._native = _NativeVecEnv(
            num_envs,
            spiders,
            flies,
            _options.rules_spec(rules),
            width,
            height,
            max_cycles,
            _options.obs_json(parity, blocked, max_flies),
            _options.reward_json(reward, reward_weights, baseline_step),
            observation,
            seed,
            threads,
        )
        self.num_envs = num_envs
        self.spiders = spiders
        self.n_actions = self._native.n_actions
        self.obs_len = self._native.obs_len
        # The arrays the native side writes; fetched once.
        self.obs = self._native.obs
        self.rewards = self._native.rewards
        self.terminated = self._native.terminated
        self.truncated = self._native.truncated
        self.final_obs = self._native.final_obs
        self.episode_return = self._native.episode_return
        self.episode_length = self._native.episode_length

    def reset(self) -> np.ndarray:
        """The current observations (every copy was reset when made and
        resets itself after each episode)."""
        return self.obs

    def step(self, actions: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        if not isinstance(actions, np.ndarray) or actions.dtype is not _INT64:
            array = np.asarray(actions)
            if not np.issubdtype(array.dtype, np.integer):
                raise TypeError(f"actions must be integers, got an array of {array.dtype}")
            actions = array.astype(np.int64)
        self._native.step(actions)
        return self.obs, self.rewards, self.terminated, self.truncated

    def episode_seed(self, env: int, episode: int) -> int:
        """The seed of copy ``env``'s episode number ``episode`` (0 is its
        first): ``parallel_env(...).reset(seed=...)`` with it, or a world's
        reset, plays the same episode as the copy does."""
        return self._native.episode_seed(env, episode)

    def states(self) -> np.ndarray:
        """Every copy's global state, ``[num_envs, state_len]`` (a new array)."""
        return self._native.states()
