"""``cargo xtask eval --json`` from Python: the same Rust evaluation on the
same paired seeds, the same records."""

from __future__ import annotations

import json
import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

from . import _options
from ._pursuit import evaluate as _evaluate


def evaluate(
    method: Union[str, Sequence[str]],
    *,
    rules: Union[str, "os.PathLike[str]"] = "paper",
    spiders: Union[int, Sequence[int]] = 4,
    flies: Union[int, Sequence[int]] = 10,
    episodes: int = 1000,
    seed: int = 0,
    reward: str = "hungarian",
    threads: Optional[int] = None,
    model: Union[None, str, "os.PathLike[str]", Sequence[Any]] = None,
    stochastic: bool = False,
    depth: Optional[int] = None,
    samples: Optional[int] = None,
    base: Optional[str] = None,
    horizon: Optional[str] = None,
    search: Optional[str] = None,
    params: Optional[Mapping[str, Mapping[str, Any]]] = None,
) -> List[Dict[str, Any]]:
    """Evaluates ``method`` (a name or a list, or a comma-separated string as
    ``--method``: ``random``, ``closest``, ``hungarian-greedy``, ``rollout``,
    ``rollout-joint``, ``optimal``, and ``mappo``/``dqn`` with ``model=``) on
    every ``spiders`` × ``flies`` cell, exactly as ``cargo xtask eval --json``
    with the same arguments: one record per cell, with the fields ``method,
    rules, spiders, flies, episodes, seed, mean_length, ci95_length,
    capture_rate, flies_captured, mean_reward, ci95_reward, planning_ms,
    training_seed`` (``None``: ``cargo xtask eval`` does not know a model's
    training seed).
    ``depth``, ``samples``, ``base``, ``horizon`` and ``search`` are the
    Rollout flags; ``params`` the ``[params]`` tables of an experiment
    configuration (``rollout``, ``exact``, ``mappo``, ``dqn``)."""
    names = [method] if isinstance(method, str) else list(method)
    names = [n.strip() for name in names for n in name.split(",")]
    rollout = {"depth": depth, "samples": samples, "base": base, "horizon": horizon, "search": search}
    lines = _evaluate(
        names,
        _options.rules_spec(rules),
        _options.counts(spiders, "spiders"),
        _options.counts(flies, "flies"),
        episodes,
        seed,
        _options.reward_json(reward, None, None),
        _options.params_json(params, rollout),
        _options.models(model),
        stochastic,
        threads,
    )
    return [json.loads(line) for line in lines]
