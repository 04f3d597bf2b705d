"""Keyword arguments shared by every entry point, turned into the JSON that
the Rust configuration types (``ObsConfig``, ``RewardConfig``,
``MethodParams``) deserialise and check themselves."""

from __future__ import annotations

import json
from typing import Any, Mapping, Optional, Sequence, Union

REWARDS = ("hungarian", "closest", "baseline")


def obs_json(parity: bool, blocked: bool, max_flies: Optional[int]) -> str:
    return json.dumps({"parity": bool(parity), "blocked": bool(blocked), "max_flies": max_flies})


def reward_json(
    reward: str,
    reward_weights: Optional[Mapping[str, Any]],
    baseline_step: Optional[float],
) -> str:
    if reward not in REWARDS:
        raise ValueError(f"unknown reward {reward!r}: expected one of {', '.join(REWARDS)}")
    config: dict = {"scheme": reward}
    if reward_weights is not None:
        config["weights"] = dict(reward_weights)
    if baseline_step is not None:
        config["baseline_step"] = baseline_step
    return json.dumps(config)


def rules_spec(rules: Union[str, "os.PathLike[str]"]) -> str:
    import os

    if isinstance(rules, (str, os.PathLike)):
        return os.fspath(rules)
    raise TypeError(f"rules must be a preset name or a TOML path, not {type(rules).__name__}")


def params_json(params: Optional[Mapping[str, Any]], rollout: Mapping[str, Any]) -> str:
    """``MethodParams`` as JSON: ``params`` as given (tables ``rollout``,
    ``exact``, ``mappo``, ``dqn``), with the Rollout flags of ``cargo xtask
    eval`` (``depth``, ``samples``, ``base``, ``horizon``, ``search``) merged
    into its ``rollout`` table."""
    merged = {k: dict(v) for k, v in (params or {}).items()}
    flags = {k: v for k, v in rollout.items() if v is not None}
    if flags:
        merged.setdefault("rollout", {}).update(flags)
    return json.dumps(merged)


def counts(value: Union[int, Sequence[int]], name: str) -> list:
    if isinstance(value, bool):
        raise TypeError(f"{name} must be an int or a list of ints")
    if isinstance(value, int):
        return [value]
    values = list(value)
    if not values or not all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        raise TypeError(f"{name} must be an int or a non-empty list of ints, got {value!r}")
    return values


def models(model: Union[None, str, "os.PathLike[str]", Sequence[Any]]) -> list:
    import os

    if model is None:
        return []
    if isinstance(model, (str, os.PathLike)):
        return [os.fspath(model)]
    return [os.fspath(m) for m in model]
