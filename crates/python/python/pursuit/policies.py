"""The project's methods as per-step policies on a :func:`pursuit.parallel_env`:
each call reads the world's current state in Rust and returns every spider's
action, ready for ``env.step``.

>>> import pursuit
>>> env = pursuit.parallel_env(spiders=2, flies=3)
>>> obs, infos = env.reset(seed=1)
>>> actions = pursuit.policies.closest(env)
>>> sorted(actions)
['spider_0', 'spider_1']
"""

from __future__ import annotations

import os
from typing import Any, Dict, Mapping, Optional, Sequence, Union

from . import _options
from ._pursuit import Policy as _NativePolicy

__all__ = ["Policy", "closest", "hungarian_greedy", "rollout", "make"]


def _world(env: Any):
    world = getattr(getattr(env, "unwrapped", env), "world", None)
    if world is None:
        raise TypeError("expected an environment made by pursuit.parallel_env or pursuit.env")
    return world


class Policy:
    """A registered method (``closest``, ``hungarian-greedy``, ``random``,
    ``rollout``, ``rollout-joint``, ``optimal``, or ``mappo``/``dqn`` with
    ``model=``) acting on ``env``'s scenario; call it with the environment
    to get ``{agent: action}``. Its own randomness is seeded with ``seed``.
    Call :meth:`reset` after each ``env.reset`` for methods with memory."""

    def __init__(
        self,
        name: str,
        env: Any,
        *,
        seed: int = 0,
        params: Optional[Mapping[str, Mapping[str, Any]]] = None,
        model: Union[None, str, "os.PathLike[str]", Sequence[Any]] = None,
        stochastic: bool = False,
        **rollout: Any,
    ) -> None:
        self._native = _NativePolicy(
            name,
            _world(env),
            seed,
            _options.params_json(params, rollout),
            _options.models(model),
            stochastic,
        )
        self.name = name

    def reset(self) -> None:
        self._native.reset()

    def actions(self, env: Any) -> list:
        """Every spider's action index, in identity order."""
        return self._native.act(_world(env))

    def __call__(self, env: Any) -> Dict[str, int]:
        agents = getattr(env.unwrapped, "possible_agents", None) or env.possible_agents
        return dict(zip(agents, self.actions(env)))


def make(name: str, env: Any, **kwargs: Any) -> Policy:
    """``Policy(name, env, **kwargs)``."""
    return Policy(name, env, **kwargs)


def _stateless(name: str, env: Any) -> Dict[str, int]:
    # closest and hungarian-greedy keep no memory and draw nothing: one
    # policy per environment serves every call; it is kept on the environment.
    base = getattr(env, "unwrapped", env)
    _world(env)
    cache = base.__dict__.setdefault("_pursuit_policies", {})
    if name not in cache:
        cache[name] = Policy(name, env)
    return cache[name](env)


def closest(env: Any) -> Dict[str, int]:
    """Every spider steps greedily towards its closest free fly (ties: lowest action index)."""
    return _stateless("closest", env)


def hungarian_greedy(env: Any) -> Dict[str, int]:
    """Every spider steps greedily towards the fly the Hungarian allocation assigns it."""
    return _stateless("hungarian-greedy", env)


def rollout(env: Any, *, seed: int = 0, **config: Any) -> Policy:
    """The Rollout planner on ``env``'s scenario (keyword arguments: ``depth``,
    ``samples``, ``base``, ``horizon``, ``search``): a :class:`Policy` to call
    once per step, since it carries its sampling generator from step to step."""
    return Policy("rollout", env, seed=seed, **config)
