"""Stable-Baselines3's PPO against `codesign train` on the same world (not run in CI).

Both learn Catch (or VPush) without disturbance, codesign by default in SB3's batch shape
(1 environment x 2,048 steps, minibatches of 64, 10 epochs, learning rate 3e-4); both
deterministic policies are then scored on the very same episodes (the seeds of
`codesign evaluate --seed 12345`, `cagecoopt.evaluation_seed`). For every budget in `--steps`,
SB3 is scored at that point of one run (scoring time is not training time), codesign by a run of
that budget (its learning rate is annealed over the run, as a user would run it). Prints success with a Wilson 95 % interval, the
training wall time and steps per second, per seed and budget, as a Markdown table; then, per
seed, codesign's wall time to the success SB3 reached at the largest budget, against SB3's.

codesign runs with the normalisation switches given by `--normalize` (default off: SB3's own
default, and the difference that BENCHMARKS.md measured to matter) and, with `--shape codesign`,
in its own batch shape (8 environments x 256 steps, stepped in parallel) at SB3's learning rate;
everything else is its defaults.

Needs `pip install ./python stable-baselines3` and a release `codesign` (`--codesign`).
Usage: python python/bench/sb3_vs_codesign.py [--task catch] [--steps 100352,1003520]
       [--seeds 1,2,3] [--learners codesign,sb3] [--normalize off] [--shape sb3|codesign]
       [--torch-threads N]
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

# SB3's PPO defaults as codesign's configuration (rollout_len x num_envs = n_steps,
# minibatches = n_steps / batch_size); everything else codesign's own unless `--normalize on`
# keeps its observation and reward normalisation.
SB3_SHAPE = {"num_envs": 1, "rollout_len": 2048, "minibatches": 32, "epochs": 10,
             "learning_rate": 3e-4}


def wilson(k, n, z=1.96):
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return p, max(0.0, c - h), min(1.0, c + h)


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


def run_sb3(task, budgets, seed, episodes, report):
    """One SB3 run to the largest budget, scored at each: [(budget, wins, training wall s)],
    each row also given to `report` as soon as it is scored."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    class Score(BaseCallback):
        def __init__(self):
            super().__init__()
            self.todo = sorted(budgets)
            self.rows = []
            self.scoring = 0.0
            self.start = time.perf_counter()

        def _on_step(self):
            return True

        # Called as each rollout starts, after the previous update: the policy has then
        # learned from exactly `num_timesteps` steps.
        def _on_rollout_start(self):
            self.score_due()

        def score_due(self):
            """Scores every budget the run has reached and not yet scored."""
            while self.todo and self.num_timesteps >= self.todo[0]:
                wall = time.perf_counter() - self.start - self.scoring
                t = time.perf_counter()
                self.rows.append((self.todo.pop(0), evaluate_sb3(self.model, task, episodes),
                                  wall))
                self.scoring += time.perf_counter() - t
                report(*self.rows[-1])

    model = PPO("MlpPolicy", cagecoopt.make(task, sigma=0.0), seed=seed, device="cpu", verbose=0)
    score = Score()
    model.learn(total_timesteps=max(budgets), callback=score)
    score.score_due()  # the last update ends the run without starting another rollout
    return score.rows


def run_codesign(binary, task, budget, seed, episodes, work, normalize, shape):
    out = os.path.join(work, f"{task}-s{seed}-{budget}")
    cfg = os.path.join(work, "config.json")
    ppo = dict(SB3_SHAPE) if shape == "sb3" else {"learning_rate": SB3_SHAPE["learning_rate"]}
    with open(cfg, "w") as f:
        json.dump({"ppo": dict(ppo, normalize_obs=normalize, normalize_reward=normalize)}, f)
    start = time.perf_counter()
    subprocess.run([binary, "train", "--task", task, "--sigma", "0", "--steps", str(budget),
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
    ap.add_argument("--steps", default="100352,1003520",
                    help="budgets, comma-separated (multiples of 2,048 score exactly)")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--codesign", default="target/release/codesign")
    ap.add_argument("--learners", default="codesign,sb3",
                    help="which to run, in order: codesign, sb3 or both")
    ap.add_argument("--normalize", default="off", choices=["on", "off"],
                    help="codesign's observation and reward normalisation")
    ap.add_argument("--shape", default="sb3", choices=["sb3", "codesign"],
                    help="codesign's batch shape: SB3's, or its own at SB3's learning rate")
    ap.add_argument("--torch-threads", type=int, default=0,
                    help="torch's intra-op threads for SB3 (0: torch's default)")
    a = ap.parse_args()
    budgets = sorted(int(s) for s in a.steps.split(","))
    learners = a.learners.split(",")
    if any(k not in ("codesign", "sb3") for k in learners) or any(b <= 0 for b in budgets):
        ap.error("--learners takes codesign and sb3; --steps takes positive step counts")
    if a.torch_threads:
        import torch
        torch.set_num_threads(a.torch_threads)
    print(f"{a.task}, sigma 0, budgets {budgets}, {a.episodes} evaluation episodes "
          f"(seed {EVAL_SEED}), codesign normalisation {a.normalize}, shape {a.shape}")
    print("| learner | seed | steps | success (95% CI) | training wall s | steps/s |")
    print("|---|---|---|---|---|---|")
    names = {"sb3": "SB3 PPO, defaults",
             "codesign": f"codesign train, {'SB3' if a.shape == 'sb3' else 'its own'} shape, "
                         f"normalisation {a.normalize}"}
    with tempfile.TemporaryDirectory() as work:
        for seed in [int(s) for s in a.seeds.split(",")]:
            rows = {}
            for k in learners:
                def report(budget, wins, wall):
                    p, lo, hi = wilson(wins, a.episodes)
                    print(f"| {names[k]} | {seed} | {budget:,} | {p:.2f} ({lo:.2f}-{hi:.2f}) | "
                          f"{wall:,.0f} | {budget / wall:,.0f} |", flush=True)

                if k == "sb3":
                    rows[k] = run_sb3(a.task, budgets, seed, a.episodes, report)
                else:
                    rows[k] = []
                    for b in budgets:
                        rows[k].append((b, *run_codesign(a.codesign, a.task, b, seed, a.episodes,
                                                         work, a.normalize == "on", a.shape)))
                        report(*rows[k][-1])
            if "sb3" in rows and "codesign" in rows:
                _, goal, sb3_wall = rows["sb3"][-1]
                reach = [(b, wall) for b, wins, wall in rows["codesign"] if wins >= goal]
                if reach:
                    b, wall = reach[0]
                    print(f"seed {seed}: codesign reached SB3's {goal / a.episodes:.2f} at "
                          f"{b:,} steps in {wall:,.0f} s, SB3 in {sb3_wall:,.0f} s "
                          f"(1/{sb3_wall / wall:,.0f})", flush=True)
                else:
                    print(f"seed {seed}: codesign did not reach SB3's {goal / a.episodes:.2f} "
                          f"at any budget", flush=True)


if __name__ == "__main__":
    main()
