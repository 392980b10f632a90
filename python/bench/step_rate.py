"""Raw step rate of the four worlds from Python: actions per wall-clock second of one
`cagecoopt.make` environment and of a `cagecoopt.make_vec` batch, and simulated seconds per
wall-clock second, the figure BENCHMARKS.md gives for the authors' Python environments.

Usage: python python/bench/step_rate.py [--seconds S] [--num-envs N]
"""

import argparse
import time

import numpy as np

import cagecoopt


def single(task, seconds):
    env = cagecoopt.make(task)
    env.reset(seed=1)
    shape = env.action_space.shape
    steps, k = 0, 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            _, _, terminated, truncated, _ = env.step(np.full(shape, np.sin(0.1 * k)))
            k += 1
            if terminated or truncated:
                env.reset(seed=k)
        steps += 100
    return steps / (time.perf_counter() - start), env.seconds_per_action


def batch(task, seconds, n):
    env = cagecoopt.make_vec(task, n)
    env.reset(seed=1)
    shape = env.action_space.shape
    steps, k = 0, 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(10):
            env.step(np.full(shape, np.sin(0.1 * k)))
            k += 1
        steps += 10 * n
    return steps / (time.perf_counter() - start)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="wall time per measurement")
    ap.add_argument("--num-envs", type=int, default=16, help="worlds in the batch")
    a = ap.parse_args()
    print("| task | make: actions/s | sim-s / wall-s | make_vec(%d): actions/s | sim-s / wall-s |" % a.num_envs)
    print("|---|---|---|---|---|")
    for task in cagecoopt.TASKS:
        rate, dt = single(task, a.seconds)
        vec = batch(task, a.seconds, a.num_envs)
        print(f"| {task} | {rate:,.0f} | {rate * dt:,.0f} | {vec:,.0f} | {vec * dt:,.0f} |")


if __name__ == "__main__":
    main()
