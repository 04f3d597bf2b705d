"""Bad input raises a Python exception with a message that says what is
wrong; nothing crashes the interpreter."""

import numpy as np
import pytest

import pursuit


@pytest.fixture
def env():
    e = pursuit.parallel_env(spiders=2, flies=2)
    e.reset(seed=0)
    return e


def test_missing_and_unknown_agents(env):
    with pytest.raises(ValueError, match=r"no action for \['spider_1'\]"):
        env.step({"spider_0": 0})
    with pytest.raises(ValueError, match="unknown agents"):
        env.step({"spider_0": 0, "spider_1": 0, "spider_7": 0})


def test_wrong_action_types(env):
    with pytest.raises(TypeError, match="spider_0 must be an integer, not float"):
        env.step({"spider_0": 1.0, "spider_1": 0})
    with pytest.raises(TypeError, match="not str"):
        env.step({"spider_0": "up", "spider_1": 0})
    with pytest.raises(TypeError, match="not a bool"):
        env.step({"spider_0": True, "spider_1": 0})
    with pytest.raises(TypeError, match="dict"):
        env.step([0, 1])


def test_actions_out_of_range(env):
    with pytest.raises(ValueError, match=r"action 4 of spider_1 is out of range: these rules have actions 0\.\.4"):
        env.step({"spider_0": 0, "spider_1": 4})
    with pytest.raises(ValueError, match="action -1 of spider_0"):
        env.step({"spider_0": -1, "spider_1": 0})
    # A refused step changes nothing: the episode goes on from where it was.
    assert env.world.pieces()[3] == 0


def test_unknown_rules_and_keys(tmp_path):
    with pytest.raises(ValueError, match="neither a preset"):
        pursuit.parallel_env(rules="chess")
    path = tmp_path / "rules.toml"
    path.write_text("colour = 3\n")
    with pytest.raises(ValueError, match="colour"):
        pursuit.parallel_env(rules=str(path))
    with pytest.raises(ValueError, match="unknown field `capturee`"):
        pursuit.parallel_env(reward_weights={"capturee": 1.0})
    with pytest.raises(ValueError, match="unknown reward 'greedy'"):
        pursuit.parallel_env(reward="greedy")
    with pytest.raises(ValueError, match="observation \"global\""):
        pursuit.parallel_env(observation="global")
    with pytest.raises(ValueError, match="render_mode"):
        pursuit.parallel_env(render_mode="video")


def test_more_pieces_than_cells():
    with pytest.raises(ValueError, match="cannot start on distinct cells: only 9 start cells"):
        pursuit.parallel_env(spiders=5, flies=5, width=3, height=3)
    with pytest.raises(ValueError, match="only 100 start cells"):
        pursuit.VecEnv(4, spiders=50, flies=51)
    with pytest.raises(ValueError, match="at least one fly"):
        pursuit.parallel_env(flies=0)
    with pytest.raises(OverflowError):
        pursuit.parallel_env(spiders=-1)


def test_stepping_after_the_end():
    env = pursuit.parallel_env(spiders=1, flies=1, max_cycles=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"spider_0": 0})
    env.reset(seed=0)
    env.step({"spider_0": 0})
    _, _, _, truncations, _ = env.step({"spider_0": 0})
    assert truncations == {"spider_0": True} or not env.agents
    with pytest.raises(RuntimeError, match="the episode has ended"):
        env.step({"spider_0": 0})
    # The native world refuses too, with the Rust message.
    with pytest.raises(RuntimeError, match="reset before stepping again"):
        env.world.step([0])


def test_vec_env_bad_actions():
    venv = pursuit.VecEnv(3, spiders=2, flies=2)
    with pytest.raises(ValueError, match=r"expected \[3, 2\]"):
        venv.step(np.zeros((3, 3), dtype=np.int64))
    with pytest.raises(ValueError, match="spider_1 of environment 2 is out of range"):
        venv.step(np.array([[0, 0], [0, 0], [0, 9]]))
    with pytest.raises(TypeError, match="integers"):
        venv.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="num_envs"):
        pursuit.VecEnv(0)


def test_evaluate_bad_input():
    with pytest.raises(ValueError, match="unknown method \"greedy\""):
        pursuit.evaluate("greedy", episodes=1)
    with pytest.raises(ValueError, match="needs model folders"):
        pursuit.evaluate("mappo", episodes=1)
    with pytest.raises(ValueError, match="unknown field `deepth`"):
        pursuit.evaluate("rollout", episodes=1, params={"rollout": {"deepth": 3}})
    with pytest.raises(ValueError, match="1 spiders × 100 flies"):
        pursuit.evaluate("closest", spiders=1, flies=100, episodes=1)
    with pytest.raises(TypeError):
        pursuit.evaluate("closest", spiders="4", episodes=1)
