"""The world as a PettingZoo ``ParallelEnv`` (and, through PettingZoo's own
conversion, an AEC environment). Everything it returns is computed by the
Rust world; this module only arranges it into PettingZoo's dictionaries."""

from __future__ import annotations

import os
from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

import gymnasium
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from . import _options
from ._pursuit import World

#: The PettingZoo environment name.
NAME = "pursuit_spiders_flies_v0"

_RUNNING, _TERMINATED, _TRUNCATED = 0, 1, 2


def _action_index(agent: str, action: Any) -> int:
    """An action as a Python int; anything but an integer is a TypeError."""
    if isinstance(action, (bool, np.bool_)):
        raise TypeError(f"the action of {agent} must be an integer, not a bool")
    if isinstance(action, (int, np.integer)):
        return int(action)
    if isinstance(action, np.ndarray) and action.shape == () and np.issubdtype(action.dtype, np.integer):
        return int(action)
    raise TypeError(f"the action of {agent} must be an integer, not {type(action).__name__}")


class PursuitParallelEnv(ParallelEnv):
    """Spiders chase randomly moving flies on a grid; see :func:`parallel_env`."""

    metadata = {
        "render_modes": ["human", "ansi", "rgb_array"],
        "name": NAME,
        "is_parallelizable": True,
        "render_fps": 5,
    }

    def __init__(
        self,
        spiders: int = 4,
        flies: int = 10,
        rules: Union[str, "os.PathLike[str]"] = "paper",
        *,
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
        render_mode: Optional[str] = None,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode {render_mode!r}: expected one of {self.metadata['render_modes']} or None"
            )
        self.render_mode = render_mode
        self._seeds = np.random.default_rng()
        self.world = World(
            spiders,
            flies,
            _options.rules_spec(rules),
            width,
            height,
            max_cycles,
            _options.obs_json(parity, blocked, max_flies),
            _options.reward_json(reward, reward_weights, baseline_step),
            observation,
            self._draw_seed(),
        )
        self.possible_agents = [f"spider_{i}" for i in range(spiders)]
        self.agents: List[str] = []
        box = spaces.Box(-1.0, 1.0, shape=(self.world.obs_len,), dtype=np.float32)
        self._observation_spaces = {a: box for a in self.possible_agents}
        self._action_spaces = {a: spaces.Discrete(self.world.n_actions) for a in self.possible_agents}
        self.state_space = spaces.Box(0.0, 1.0, shape=(self.world.state_len,), dtype=np.float32)
        self.max_cycles = self.world.max_steps

    def _draw_seed(self) -> int:
        return int(self._seeds.integers(0, 2**63, dtype=np.int64))

    def observation_space(self, agent: str) -> spaces.Box:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._action_spaces[agent]

    def reset(
        self, seed: Optional[int] = None, options: Optional[dict] = None
    ) -> Tuple[Dict[str, np.ndarray], Dict[str, dict]]:
        """Starts an episode. ``seed`` fixes it: the world is reset with that
        very seed (``reset(seed=pursuit.episode_seed(s, k))`` meets episode
        ``k`` of ``pursuit.evaluate(..., seed=s)``), and later resets without
        a seed draw theirs from a generator seeded with it."""
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
                raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
            self._seeds = np.random.default_rng(int(seed))
            world_seed = int(seed) % 2**64
        else:
            world_seed = self._draw_seed()
        self.world.reset(world_seed)
        self.agents = list(self.possible_agents)
        observations = self._observations()
        allocation = self.world.allocation()
        infos = {a: {"target": allocation[i]} for i, a in enumerate(self.agents)}
        return observations, infos

    def _observations(self) -> Dict[str, np.ndarray]:
        rows = self.world.observations()
        return {a: rows[i] for i, a in enumerate(self.possible_agents)}

    def step(self, actions: Mapping[str, Any]):
        if not self.agents:
            raise RuntimeError("the episode has ended (or reset() was never called): call reset() first")
        if not isinstance(actions, Mapping):
            raise TypeError(f"actions must be a dict from agent to action, not {type(actions).__name__}")
        unknown = [a for a in actions if a not in self._action_spaces]
        if unknown:
            raise ValueError(f"actions for unknown agents {unknown}: the agents are {self.agents}")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"no action for {missing}: every live agent acts in each step")
        status = self.world.step([_action_index(a, actions[a]) for a in self.agents])
        observations = self._observations()
        rewards = dict(zip(self.agents, (float(r) for r in self.world.rewards())))
        terminated, truncated = status == _TERMINATED, status == _TRUNCATED
        terminations = {a: terminated for a in self.agents}
        truncations = {a: truncated for a in self.agents}
        allocation = self.world.allocation()
        infos = {
            a: {"event": event, "captures": captures, "target": allocation[i]}
            for i, (a, (event, captures)) in enumerate(zip(self.agents, self.world.events()))
        }
        if status != _RUNNING:
            self.agents = []
        return observations, rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """The global state: every spider, every fly slot with its active flag,
        the allocation and ``t / max_steps``."""
        return self.world.state()

    def render(self) -> Union[None, str, np.ndarray]:
        if self.render_mode is None:
            gymnasium.logger.warn("render() was called without a render_mode; pass render_mode= to parallel_env")
            return None
        if self.render_mode == "ansi":
            return self.world.render_ansi()
        if self.render_mode == "human":
            print(self.world.render_ansi(), flush=True)
            return None
        return _rgb(self.world)

    def close(self) -> None:
        pass


#: Pixels per cell side in ``rgb_array`` frames.
CELL = 16
_BACKGROUND, _GRID = (250, 250, 250), (210, 210, 210)
_SPIDER, _FLY = (200, 40, 40), (40, 90, 200)


def _rgb(world: World) -> np.ndarray:
    """A frame of the current state: spiders as red squares, free flies as
    blue dots, ``y`` growing upwards as in the text picture."""
    width, height = world.grid
    frame = np.empty((height * CELL, width * CELL, 3), dtype=np.uint8)
    frame[:] = _BACKGROUND
    frame[::CELL, :] = _GRID
    frame[:, ::CELL] = _GRID
    spiders, flies, active, _ = world.pieces()

    def box(x: int, y: int, margin: int, colour) -> None:
        row = (height - 1 - y) * CELL
        frame[row + margin : row + CELL - margin, x * CELL + margin : (x + 1) * CELL - margin] = colour

    for (x, y), free in zip(flies, active):
        if free:
            box(x, y, 5, _FLY)
    for x, y in spiders:
        box(x, y, 2, _SPIDER)
    return frame


def parallel_env(**kwargs: Any) -> PursuitParallelEnv:
    """The world as a PettingZoo ``ParallelEnv``.

    Keyword arguments: ``spiders`` (4), ``flies`` (10), ``rules`` (a preset,
    ``"paper"``, ``"contact"`` or ``"ma-gym"``, or a rules TOML path, as
    ``--rules``), ``width``/``height`` (override the rules' grid),
    ``max_cycles`` (override the step limit), ``reward`` (``"hungarian"``,
    ``"closest"``, ``"baseline"``), ``reward_weights`` (a dict of SPEC
    section 4's weights), ``baseline_step``, ``observation`` (``"agent"``:
    the actor's view; ``"local"``: own cell and flies), ``parity``,
    ``blocked``, ``max_flies`` (observation switches), ``render_mode``
    (``"ansi"``: the text picture; ``"rgb_array"``: an RGB frame;
    ``"human"``: the text picture printed)."""
    return PursuitParallelEnv(**kwargs)


def env(**kwargs: Any):
    """The AEC form of :func:`parallel_env` (PettingZoo's ``parallel_to_aec``)."""
    return parallel_to_aec(parallel_env(**kwargs))
