"""Random-action environment steps per second from Python, side by side:
``pursuit.parallel_env`` (one world), ``pursuit.VecEnv`` with 1, 64, 256 and
1,024 worlds (one thread, and all cores for the largest), and PettingZoo's SISL
``pursuit`` at its defaults and at this benchmark's size when it is
installed (``pip install "pettingzoo[sisl]"`` in a bench environment, not in
CI).

One environment step is one joint action of every agent. Actions are drawn
up front, outside the timed loops, so each loop times the environment and
its Python API only. Every figure is the best of ``--repeats`` timed runs of
``--seconds`` each (the least disturbed by other processes), per wall-clock
second and per CPU second of the process (the fairer figure on a shared
machine; with several threads it is the rate per busy core). Beside each row,
the share of the machine's CPU time the hypervisor took away during its runs
(``steal`` in ``/proc/stat``, Linux only): a rate measured while it is high
says more about the host than about the environment.

    python crates/python/benches/bench.py [--seconds 2] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import pursuit

SPIDERS, FLIES = 4, 10


def cpu_ticks():
    """``(steal, total)`` clock ticks of every CPU since boot, from the first
    line of ``/proc/stat``; ``None`` where there is none."""
    try:
        with open("/proc/stat") as stat:
            fields = [int(v) for v in stat.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    # user nice system idle iowait irq softirq steal [guest guest_nice]:
    # guest time is already counted in user and nice.
    return fields[7], sum(fields[:8])


def timed(step_batch, seconds: float, repeats: int) -> tuple:
    """Best rates over repeats of ``step_batch() -> env steps done``: per
    wall-clock second, and per CPU second of this process (all its threads),
    which other processes on a shared machine disturb far less; then the
    share of the machine's CPU time stolen by the hypervisor meanwhile
    (``None`` where ``/proc/stat`` is missing)."""
    best_wall = best_cpu = 0.0
    before = cpu_ticks()
    for _ in range(repeats):
        steps, start, cpu = 0, time.perf_counter(), time.process_time()
        while True:
            steps += step_batch()
            elapsed = time.perf_counter() - start
            if elapsed >= seconds:
                break
        used = time.process_time() - cpu
        best_wall = max(best_wall, steps / elapsed)
        best_cpu = max(best_cpu, steps / used)
    after = cpu_ticks()
    steal = None
    if before is not None and after is not None and after[1] > before[1]:
        steal = (after[0] - before[0]) / (after[1] - before[1])
    return best_wall, best_cpu, steal


def parallel_rate(make_env, seconds: float, repeats: int, batch: int = 200) -> float:
    env = make_env()
    env.reset(seed=0)
    agents = list(env.possible_agents)
    n_actions = env.action_space(agents[0]).n
    rng = np.random.default_rng(0)
    table = rng.integers(0, n_actions, size=(4096, len(agents))).tolist()
    state = {"k": 0, "episode": 0}

    def run() -> int:
        k = state["k"]
        for _ in range(batch):
            if not env.agents:
                state["episode"] += 1
                env.reset(seed=state["episode"])
            row = table[k % 4096]
            env.step({a: row[i] for i, a in enumerate(env.agents)})
            k += 1
        state["k"] = k
        return batch

    return timed(run, seconds, repeats)


def vec_rate(num_envs: int, threads: int, seconds: float, repeats: int) -> float:
    venv = pursuit.VecEnv(num_envs, SPIDERS, FLIES, seed=0, threads=threads)
    rng = np.random.default_rng(0)
    table = rng.integers(0, 4, size=(64, num_envs, SPIDERS), dtype=np.int64)
    batch = max(1, 20_000 // num_envs)
    state = {"k": 0}

    def run() -> int:
        k = state["k"]
        for _ in range(batch):
            venv.step(table[k % 64])
            k += 1
        state["k"] = k
        return batch * num_envs

    return timed(run, seconds, repeats)


def sisl_envs():
    """PettingZoo's SISL pursuit: ``pursuit_v4`` where this PettingZoo has it
    (1.25), else its successor ``pursuit_v6``."""
    import importlib

    for name in ("pursuit_v4", "pursuit_v6"):
        try:
            sisl = importlib.import_module(f"pettingzoo.sisl.{name}")
            sisl.parallel_env().close()  # A deprecated name imports, then refuses to build.
            return name, sisl
        except Exception:
            continue
    return None, None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    s, r = args.seconds, args.repeats
    rows = []
    kwargs = dict(spiders=SPIDERS, flies=FLIES)
    rows.append(("pursuit.parallel_env 4x10 (one world)", parallel_rate(lambda: pursuit.parallel_env(**kwargs), s, r)))
    for n in (1, 64, 256, 1024):
        rows.append((f"pursuit.VecEnv {n} worlds, 1 thread", vec_rate(n, 1, s, r)))
    cores = os.cpu_count() or 1
    if cores > 1:
        rows.append((f"pursuit.VecEnv 1024 worlds, {cores} threads", vec_rate(1024, cores, s, r)))
    name, sisl = sisl_envs()
    if sisl is not None:
        rows.append((f"SISL {name} defaults (8 pursuers, 30 evaders, 16x16)", parallel_rate(sisl.parallel_env, s, r, batch=20)))
        comparable = dict(n_pursuers=4, n_evaders=10, x_size=10, y_size=10, n_catch=1)
        rows.append((f"SISL {name} 4 pursuers, 10 evaders, 10x10, n_catch=1", parallel_rate(lambda: sisl.parallel_env(**comparable), s, r, batch=20)))
    else:
        print("(PettingZoo's SISL environments are not installed: pip install 'pettingzoo[sisl]')")
    width = max(len(label) for label, _ in rows)
    print(f"{'environment':<{width}}  {'env steps/s':>14}  {'per CPU-second':>14}  {'steal':>6}")
    for label, (wall, cpu, steal) in rows:
        stolen = "n/a" if steal is None else f"{steal:.1%}"
        print(f"{label:<{width}}  {wall:>14,.0f}  {cpu:>14,.0f}  {stolen:>6}")
    if sisl is not None:
        ours = rows[0][1]
        for label, theirs in rows[-2:]:
            print(
                f"parallel_env / {label}: {ours[0] / theirs[0]:,.1f}x wall, "
                f"{ours[1] / theirs[1]:,.1f}x CPU"
            )


if __name__ == "__main__":
    main()
