"""Type stubs of the native module (``crates/python/src``)."""

from os import PathLike
from typing import List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

class World:
    def __init__(
        self,
        spiders: int,
        flies: int,
        rules: str,
        width: Optional[int],
        height: Optional[int],
        max_steps: Optional[int],
        obs_json: str,
        reward_json: str,
        view: str,
        seed: int,
    ) -> None: ...
    def reset(self, seed: int) -> None: ...
    def step(self, actions: Sequence[int]) -> int: ...
    def observations(self) -> npt.NDArray[np.float32]: ...
    def state(self) -> npt.NDArray[np.float32]: ...
    def rewards(self) -> List[float]: ...
    def events(self) -> List[Tuple[str, int]]: ...
    def allocation(self) -> List[Optional[int]]: ...
    def pieces(self) -> Tuple[List[Tuple[int, int]], List[Tuple[int, int]], List[bool], int]: ...
    def render_ansi(self) -> str: ...
    def status(self) -> int: ...
    def rules_toml(self) -> str: ...
    @property
    def obs_len(self) -> int: ...
    @property
    def state_len(self) -> int: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def spiders(self) -> int: ...
    @property
    def flies(self) -> int: ...
    @property
    def grid(self) -> Tuple[int, int]: ...
    @property
    def max_steps(self) -> int: ...

class VecEnv:
    obs: npt.NDArray[np.float32]
    rewards: npt.NDArray[np.float32]
    terminated: npt.NDArray[np.bool_]
    truncated: npt.NDArray[np.bool_]
    final_obs: npt.NDArray[np.float32]
    episode_return: npt.NDArray[np.float32]
    episode_length: npt.NDArray[np.uint32]
    def __init__(
        self,
        num_envs: int,
        spiders: int,
        flies: int,
        rules: str,
        width: Optional[int],
        height: Optional[int],
        max_steps: Optional[int],
        obs_json: str,
        reward_json: str,
        view: str,
        seed: int,
        threads: int,
    ) -> None: ...
    def step(self, actions: npt.NDArray[np.int64]) -> None: ...
    def states(self) -> npt.NDArray[np.float32]: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_len(self) -> int: ...
    @property
    def n_actions(self) -> int: ...

class Policy:
    def __init__(
        self,
        name: str,
        world: World,
        seed: int,
        params_json: str,
        models: Sequence[str | PathLike[str]],
        stochastic: bool,
    ) -> None: ...
    def reset(self) -> None: ...
    def act(self, world: World) -> List[int]: ...
    @property
    def name(self) -> str: ...

def evaluate(
    methods: Sequence[str],
    rules: str,
    spiders: Sequence[int],
    flies: Sequence[int],
    episodes: int,
    seed: int,
    reward_json: str,
    params_json: str,
    models: Sequence[str | PathLike[str]],
    stochastic: bool,
    threads: Optional[int],
) -> List[str]: ...
def episode_seed(seed: int, episode: int) -> int: ...
def methods() -> List[str]: ...
def kernels() -> str: ...
