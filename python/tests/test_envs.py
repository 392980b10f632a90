"""The package's tests: Gymnasium's own environment checker on every task, reproducibility,
the vectorised form against single environments, validation, and bit-identity with Rust over
the trajectories `codesign`'s test records (tests/data/trajectories.json)."""

import json
import pathlib

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import cagecoopt

DATA = pathlib.Path(__file__).parent / "data" / "trajectories.json"


def floats(hexes):
    return np.array([int(h, 16) for h in hexes], dtype=np.uint64).view(np.float64)


@pytest.mark.parametrize("task", cagecoopt.TASKS)
def test_gymnasium_env_checker_passes(task):
    check_env(cagecoopt.make(task), skip_render_check=True)


@pytest.mark.parametrize("task", cagecoopt.TASKS)
def test_observations_stay_in_the_box_at_the_design_bounds(task):
    env = cagecoopt.make(task)
    box = env.observation_space
    assert np.isfinite(box.low).any(), "the design's entries are bounded"
    for seed in range(30):
        obs, _ = env.reset(seed=seed)
        assert box.contains(obs), (obs, box)


def test_the_four_tasks_are_the_papers():
    assert cagecoopt.TASKS == ("catch", "vpush", "panda-upush", "scoop")


@pytest.mark.parametrize("task", cagecoopt.TASKS)
def test_same_seed_same_episode_other_seed_other_episode(task):
    def run(seed):
        env = cagecoopt.make(task)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for k in range(20):
            obs, reward, terminated, truncated, info = env.step(
                np.full(env.action_space.shape, np.sin(k))
            )
            out.append(np.append(obs, [reward, info["mee"]]))
            if terminated or truncated:
                break
        return np.concatenate(out)

    a, b, c = run(3), run(3), run(4)
    assert a.tobytes() == b.tobytes()
    assert a.tobytes() != c.tobytes()


def test_rust_and_python_give_the_same_bits_over_the_recorded_trajectories():
    worlds = json.loads(DATA.read_text())
    assert len(worlds) >= 4
    for world in worlds:
        name = f"{world['task']} ({world['fidelity']}, seed {world['seed']})"
        env = cagecoopt.make(world["task"], fidelity=world["fidelity"])
        obs, _ = env.reset(seed=world["seed"])
        assert obs.tobytes() == floats(world["reset_obs"]).tobytes(), name
        for k, step in enumerate(world["steps"]):
            obs, reward, terminated, truncated, info = env.step(floats(step["action"]))
            assert obs.tobytes() == floats(step["obs"]).tobytes(), f"{name}: step {k}"
            assert np.float64(reward).tobytes() == floats([step["reward"]]).tobytes(), name
            assert np.float64(info["mee"]).tobytes() == floats([step["mee"]]).tobytes(), name
            assert np.float64(info["caging"]).tobytes() == floats([step["caging"]]).tobytes()
            assert (terminated, truncated, info["success"]) == (
                step["terminated"],
                step["truncated"],
                step["success"],
            ), f"{name}: step {k}"


def test_the_vectorised_worlds_step_as_the_single_ones_do():
    n, task = 3, "vpush"
    vec = cagecoopt.make_vec(task, n, horizon=15)
    obs = vec.reset(seed=10)[0]
    singles = [cagecoopt.make(task, horizon=15) for _ in range(n)]
    single_obs = [e.reset(seed=10 + i)[0] for i, e in enumerate(singles)]
    assert obs.tobytes() == np.stack(single_obs).tobytes()
    ended_once = False
    for k in range(15):
        actions = np.stack(
            [np.full(vec.single_action_space.shape, np.cos(k + i)) for i in range(n)]
        )
        obs, reward, terminated, truncated, info = vec.step(actions)
        for i, e in enumerate(singles):
            o, r, te, tr, inf = e.step(actions[i])
            assert reward[i] == r and terminated[i] == te and truncated[i] == tr
            if te or tr:
                ended_once = True
                assert info["final_obs"][i].tobytes() == o.tobytes()
            else:
                assert obs[i].tobytes() == o.tobytes()
    # The horizon of 15 actions ends every episode on the last step: the autoreset ran.
    assert ended_once


def test_every_u64_seed_is_taken_and_others_are_refused():
    env = cagecoopt.make("catch")
    big = cagecoopt.evaluation_seed(12345, 0)
    assert big >= 2**63
    assert env.reset(seed=big)[1]["seed"] == big
    assert env.reset(seed=2**64 - 1)[1]["seed"] == 2**64 - 1
    for bad in (-1, 2**64):
        with pytest.raises(ValueError, match="seed"):
            env.reset(seed=bad)


def test_pinned_design_and_shape_are_the_episodes():
    env = cagecoopt.make("vpush", design=[1.2], shape="square")
    _, info = env.reset(seed=1)
    assert info["design"] == [1.2] and info["shape"] == 1


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"task": "push"}, "task: 'push'"),
        ({"task": "vpush", "design": [9.0]}, "design"),
        ({"task": "vpush", "design": [1.0, 2.0]}, "design"),
        ({"task": "vpush", "shape": "triangle"}, "shape"),
        ({"task": "vpush", "sigma": -1.0}, "sigma"),
        ({"task": "vpush", "fidelity": "real"}, "fidelity"),
        ({"task": "vpush", "mee_weight": float("nan")}, "mee_weight"),
    ],
)
def test_bad_arguments_are_value_errors_that_name_the_argument(kwargs, message):
    with pytest.raises(ValueError, match=message):
        cagecoopt.make(**kwargs)


def test_bad_actions_are_value_errors_and_stepping_before_reset_is_refused():
    env = cagecoopt.make("catch")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(env.action_space.shape))
    env.reset(seed=1)
    with pytest.raises(ValueError, match="entries"):
        env.step(np.zeros(env.action_space.shape[0] + 1))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(env.action_space.shape, np.nan))


@pytest.mark.parametrize("task", cagecoopt.TASKS)
def test_fast_mee_of_the_scene_is_the_mee_the_step_reports(task):
    env = cagecoopt.make(task)
    env.reset(seed=5)
    for k in range(30):
        _, _, terminated, truncated, info = env.step(np.full(env.action_space.shape, 0.3))
        s = env.state()
        mee = cagecoopt.fast_mee(
            task, s["design"], s["shape"], s["object_pose"], s["tool_pose"], s["joints"]
        )
        assert np.float64(mee).tobytes() == np.float64(info["mee"]).tobytes(), f"step {k}"
        if terminated or truncated:
            break
    far = cagecoopt.fast_mee(task, s["design"], s["shape"], [9, 9, 9, 0, 0, 0], s["tool_pose"])
    assert far == 0.0
    with pytest.raises(ValueError, match="shape"):
        cagecoopt.fast_mee(task, s["design"], "no-such-shape", [0] * 6, [0] * 6)
