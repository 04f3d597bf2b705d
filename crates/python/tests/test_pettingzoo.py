"""PettingZoo's own checks, as its documentation asks of every environment."""

import sys

import pytest
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
)

import pursuit

# PettingZoo's checks report some API faults (an agent given a reward after it
# was done, no agents left without every one finished) as warnings only: here
# every warning is a failure.
pytestmark = pytest.mark.filterwarnings("error")


def test_parallel_api():
    parallel_api_test(pursuit.parallel_env(), num_cycles=1000)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"spiders": 2, "flies": 3, "parity": True, "blocked": True},
        {"rules": "ma-gym", "spiders": 4, "flies": 2, "observation": "local"},
        {"spiders": 1, "flies": 1, "width": 4, "height": 3, "reward": "baseline"},
    ],
)
def test_parallel_api_on_other_scenarios(kwargs):
    parallel_api_test(pursuit.parallel_env(**kwargs), num_cycles=1000)


def test_aec_api():
    # api_test checks, among other things, that observations lie in their spaces.
    api_test(pursuit.env(), num_cycles=1000)


def test_parallel_seed():
    parallel_seed_test(pursuit.parallel_env, num_cycles=500)


def test_max_cycles():
    # max_cycles_test needs a module exposing parallel_env and env.
    max_cycles_test(sys.modules["pursuit"])


def test_render():
    render_test(pursuit.env)
