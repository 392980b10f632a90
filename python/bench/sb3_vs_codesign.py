"""Stable-Baselines3's PPO against `codesign train` on the same world (not run in CI).

Both learn Catch (or VPush) without disturbance for the same number of environment steps with
SB3's batch shape (1 environment x 2,048 steps, minibatches of 64, 10 epochs, learning rate
3e-4); both deterministic policies are then scored on the very same episodes (the seeds of
`codesign evaluate --seed 12345`, `cagecoopt.evaluation_seed`). Prints success with a Wilson
95 % interval and steps per second of training, per seed, as a Markdown table.

Needs `pip install ./python stable-baselines3` and a release `codesign` (`--codesign`).
Usage: python python/bench/sb3_vs_codesign.py [--task catch] [--steps 100352] [--seeds 1,2,3]
       [--learners sb3,codesign]
"""

import argparse
import json
import math
import os
import subprocess
import tempfile
import time

import numpy as np

import cagecoopt

EVAL_SEED = 12345

# SB3's PPO defaults, as codesign's configuration (rollout_len x num_envs = n_steps,
# minibatches = n_steps / batch_size), everything else codesign's own (observation and reward
# normalisation, value clipping, annealed learning rate: the differences the benchmark asks
# about).
SB3_SHAPE = {"ppo": {"num_envs": 1, "rollout_len": 2048, "minibatches": 32, "epochs": 10,
                     "learning_rate": 3e-4}}


def wilson(k, n, z=1.96):
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return p, c - h, c + h


def evaluate_sb3(model, task, episodes):
    env = cagecoopt.make(task, sigma=0.0)
    wins = 0
    for i in range(episodes):
        obs, _ = env.reset(seed=cagecoopt.evaluation_seed(EVAL_SEED, i))
        while True:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                wins += bool(info["success"])
                break
    return wins


def run_sb3(task, steps, seed, episodes):
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", cagecoopt.make(task, sigma=0.0), seed=seed, device="cpu", verbose=0)
    start = time.perf_counter()
    model.learn(total_timesteps=steps)
    wall = time.perf_counter() - start
    return evaluate_sb3(model, task, episodes), wall


def run_codesign(binary, task, steps, seed, episodes, work):
    out = os.path.join(work, f"{task}-s{seed}")
    cfg = os.path.join(work, "sb3-shape.json")
    with open(cfg, "w") as f:
        json.dump(SB3_SHAPE, f)
    start = time.perf_counter()
    subprocess.run([binary, "train", "--task", task, "--sigma", "0", "--steps", str(steps),
                    "--seed", str(seed), "--config", cfg, "--out", out, "--quiet"], check=True)
    wall = time.perf_counter() - start
    r = subprocess.run([binary, "evaluate", "--policy", os.path.join(out, "checkpoint.bin"),
                        "--task", task, "--sigma", "0", "--episodes", str(episodes),
                        "--seed", str(EVAL_SEED), "--json", "--quiet"],
                       check=True, capture_output=True, text=True)
    return json.loads(r.stdout)["result"]["successes"], wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="catch", choices=["catch", "vpush"])
    ap.add_argument("--steps", type=int, default=100_352)
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--codesign", default="target/release/codesign")
    ap.add_argument("--learners", default="sb3,codesign", help="which to run: sb3, codesign or both")
    a = ap.parse_args()
    print(f"{a.task}, sigma 0, {a.steps:,} steps, {a.episodes} evaluation episodes (seed {EVAL_SEED})")
    print("| learner | seed | success (95% CI) | training steps/s |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as work:
        for seed in [int(s) for s in a.seeds.split(",")]:
            learners = {
                "sb3": ("SB3 PPO, defaults", lambda: run_sb3(a.task, a.steps, seed, a.episodes)),
                "codesign": ("codesign train, SB3's shape",
                             lambda: run_codesign(a.codesign, a.task, a.steps, seed, a.episodes,
                                                  work)),
            }
            for name, run in (learners[k] for k in a.learners.split(",")):
                wins, wall = run()
                p, lo, hi = wilson(wins, a.episodes)
                print(f"| {name} | {seed} | {p:.2f} ({lo:.2f}-{hi:.2f}) | {a.steps / wall:,.0f} |",
                      flush=True)


if __name__ == "__main__":
    main()
