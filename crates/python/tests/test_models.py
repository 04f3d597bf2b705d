"""Saved models from Python: ``pursuit.evaluate`` and ``pursuit.policies``
load the folders that ``cargo xtask train`` writes, a fixed-slot MAPPO model
(one spider count) and a set model (``--architecture set``: any spider and
fly count), and play them exactly as the Rust evaluation does.

The suite (``cargo xtask test --suite python``) trains both models first, a
few thousand steps each, and names their folder in ``PURSUIT_TEST_MODELS``
and its own binary in ``PURSUIT_XTASK``. Untrained-looking play is fine
here: what is checked is that Python gets the same model, the same
episodes and the same greedy actions as ``cargo xtask eval``, so every
comparison is exact."""

import json
import os
import subprocess

import numpy as np
import pytest

import pursuit

# The records' fields that do not depend on the clock.
FIELDS = [
    "method",
    "spiders",
    "flies",
    "episodes",
    "seed",
    "mean_length",
    "ci95_length",
    "capture_rate",
    "flies_captured",
    "mean_reward",
    "ci95_reward",
]


def _env_path(name):
    value = os.environ.get(name)
    if not value:
        pytest.fail(
            f"{name} is not set: run these tests with `cargo xtask test --suite python`, "
            "which trains the models they load"
        )
    return value


@pytest.fixture(scope="module")
def models():
    return _env_path("PURSUIT_TEST_MODELS")


def _fixed(records):
    return [{k: r[k] for k in FIELDS} for r in records]


def _xtask_eval(model, spiders, flies, episodes, seed):
    """``cargo xtask eval --json``'s records for the same arguments."""
    done = subprocess.run(
        [
            _env_path("PURSUIT_XTASK"),
            "eval",
            "--method",
            "mappo",
            "--model",
            model,
            "--spiders",
            spiders,
            "--flies",
            flies,
            "--episodes",
            str(episodes),
            "--seed",
            str(seed),
            "--json",
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    return [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]


def test_one_set_model_serves_every_cell_as_the_rust_evaluation(models):
    folder = os.path.join(models, "set")
    got = pursuit.evaluate("mappo", model=folder, spiders=[1, 3], flies=[1, 4], episodes=30, seed=5)
    assert [(r["spiders"], r["flies"]) for r in got] == [(1, 1), (1, 4), (3, 1), (3, 4)]
    assert _fixed(got) == _fixed(_xtask_eval(folder, "1,3", "1,4", 30, 5))


def test_a_fixed_slot_model_as_the_rust_evaluation_and_only_for_its_spider_count(models):
    folder = os.path.join(models, "slots")
    got = pursuit.evaluate("mappo", model=folder, spiders=2, flies=[1, 2], episodes=30, seed=5)
    assert _fixed(got) == _fixed(_xtask_eval(folder, "2", "1,2", 30, 5))
    with pytest.raises(ValueError, match="3 spiders"):
        pursuit.evaluate("mappo", model=folder, spiders=3, flies=2, episodes=2)


def test_a_set_model_as_a_policy_plays_the_evaluations_episodes(models):
    """The greedy set model as ``pursuit.policies.Policy`` on a
    ``parallel_env`` reset to the evaluation's episode seeds: the same
    episode lengths, so the same mean as ``pursuit.evaluate``."""
    folder = os.path.join(models, "set")
    episodes, seed = 6, 5
    env = pursuit.parallel_env(spiders=3, flies=1)
    policy = pursuit.policies.Policy("mappo", env, model=folder)
    lengths = []
    for k in range(episodes):
        env.reset(seed=pursuit.episode_seed(seed, k))
        policy.reset()
        steps = 0
        while env.agents:
            actions = policy(env)
            assert set(actions) == set(env.agents)
            env.step(actions)
            steps += 1
        lengths.append(steps)
    (record,) = pursuit.evaluate(
        "mappo", model=folder, spiders=3, flies=1, episodes=episodes, seed=seed
    )
    # Episodes of different lengths, so that equal means say something (the
    # model trained for seconds; on larger cells every episode hits the limit).
    assert len(set(lengths)) > 1, lengths
    assert np.mean(lengths) == pytest.approx(record["mean_length"], abs=1e-9), lengths


def test_kernels_name_the_level_the_test_models_were_trained_at(models):
    """``pursuit.kernels()`` is the label ``cargo xtask train`` recorded in
    its training folder on this machine (``timing.json``), so a Python user
    can record beside their results what a model's numbers depend on."""
    with open(os.path.join(models, "slots", "timing.json")) as f:
        recorded = json.load(f)["kernels"]
    assert pursuit.kernels() == recorded
    assert recorded.split()[0] in ("x86_64", "aarch64", "x86", "arm", "loongarch64", "wasm32")
