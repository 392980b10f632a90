"""CageCoOpt's four tasks as Gymnasium environments, stepped in Rust.

The worlds are those ``codesign train`` learns in (rapier3d physics, the same seeds giving the
same bits): ``catch``, ``vpush``, ``panda-upush`` and ``scoop``. Units are SI throughout:
metres, radians, seconds, kilograms; MEE (minimum escape energy) in joules.

>>> import cagecoopt
>>> env = cagecoopt.make("vpush")
>>> obs, info = env.reset(seed=1)
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
>>> sorted(info)
['caging', 'mee', 'success']
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Union

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from . import _native

__all__ = [
    "CageEnv",
    "CageVecEnv",
    "evaluation_seed",
    "fast_mee",
    "make",
    "make_vec",
    "TASKS",
]

#: The seed of episode ``index`` of ``codesign evaluate --seed seed``: a Python policy
#: evaluated on ``reset(seed=evaluation_seed(seed, i))`` for ``i`` in ``range(n)`` plays the
#: very episodes ``codesign evaluate --episodes n --seed seed`` plays.
evaluation_seed = _native.evaluation_seed

#: The task names, in the paper's order.
TASKS: tuple = tuple(_native.tasks())

_SEED_LIMIT = 2**64


def _native_args(design, shape, sigma, fidelity, mee_weight, horizon):
    """The positional arguments of ``_native.Env`` and ``_native.VecEnv`` after the task (and
    the number of worlds): the design as floats, the shape as its name or index in text."""
    return (
        None if design is None else [float(v) for v in design],
        None if shape is None else str(shape),
        sigma,
        fidelity,
        mee_weight,
        horizon,
    )


def _spaces(bounds, act_dim: int):
    # The observation's box is the task's: the design's entries within the schema's bounds,
    # the shape's within the set's; positions and velocities are not clipped, so unbounded.
    # Actions are the policy's, in [-1, 1]; the world clips anything outside and scales them to
    # the task's velocities.
    low, high = (np.array(b, dtype=np.float64) for b in bounds)
    observation = spaces.Box(low, high, dtype=np.float64)
    action = spaces.Box(-1.0, 1.0, shape=(act_dim,), dtype=np.float64)
    return observation, action


class CageEnv(gymnasium.Env):
    """One world of a CageCoOpt task.

    ``info`` of every step holds ``success`` (the task's success rule, set on the step that
    ends a successful episode), ``mee`` (the fast minimum escape energy of the state reached,
    J) and ``caging`` (the reward's MEE term, 0 when the object is not caged).

    Args:
        task: ``"catch"``, ``"vpush"``, ``"panda-upush"`` or ``"scoop"``.
        design: pin every episode to this design (the task's morphology parameters in schema
            order, e.g. VPush's opening angle in rad); drawn uniformly per episode if ``None``.
        shape: pin every episode to this object shape (a name or an index); drawn from the
            task's set if ``None``.
        sigma: the disturbance's strength (the task's units: a force in N, or a velocity kick
            in m/s for Catch); the task's training sigma if ``None``.
        fidelity: ``"kinematic"`` (the training world), ``"kinematic-fine"`` (its tool at the
            arm's 1 ms physics step and policy period) or ``"arm"`` (the tool on the simulated
            Franka arm, as the 1 kHz hardware-in-the-loop path runs it).
        mee_weight: the weight of the MEE term in the reward (0: the paper's "w/o MEE");
            the task's default if ``None``.
        horizon: episode length in policy actions; the task's if ``None``.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        task: str,
        design: Optional[Sequence[float]] = None,
        shape: Union[str, int, None] = None,
        sigma: Optional[float] = None,
        fidelity: str = "kinematic",
        mee_weight: Optional[float] = None,
        horizon: Optional[int] = None,
    ):
        self._env = _native.Env(
            task, *_native_args(design, shape, sigma, fidelity, mee_weight, horizon)
        )
        self.task = task
        #: Simulated seconds one action lasts.
        self.seconds_per_action: float = self._env.seconds_per_action
        self.observation_space, self.action_space = _spaces(
            self._env.observation_bounds, self._env.act_dim
        )

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """Starts an episode. The same ``seed`` gives the same episode, bit for bit; without
        one the episode's seed is drawn from the generator the last seed started."""
        if seed is not None and not 0 <= seed < _SEED_LIMIT:
            raise ValueError(f"seed: {seed} must be in [0, 2**64)")
        super().reset(seed=seed)
        episode_seed = (
            int(seed)
            if seed is not None
            else int(self.np_random.integers(_SEED_LIMIT, dtype=np.uint64))
        )
        obs = self._env.reset(episode_seed)
        info = {"design": self._env.design(), "shape": self._env.shape(), "seed": episode_seed}
        return obs, info

    def step(self, action):
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        obs, reward, terminated, truncated, success, mee, caging = self._env.step(a)
        info = {"success": success, "mee": mee, "caging": caging}
        return obs, reward, terminated, truncated, info

    def state(self) -> Optional[dict]:
        """The scene now, as :func:`fast_mee` reads it: ``object_pose`` and ``tool_pose``
        (x, y, z in m; roll, pitch, yaw in rad), ``joints`` (the arm's or gripper's joint
        positions), ``design`` and ``shape``; ``None`` before the first reset."""
        s = self._env.state()
        if s is None:
            return None
        obj, tool, joints = s
        return {
            "object_pose": list(obj),
            "tool_pose": list(tool),
            "joints": list(joints),
            "design": self._env.design(),
            "shape": self._env.shape(),
        }


class CageVecEnv(VectorEnv):
    """``num_envs`` worlds of one task, stepped together in Rust, in parallel and without the
    GIL. Environments reset themselves when an episode ends (Gymnasium's ``SAME_STEP``
    autoreset: the returned observation starts the next episode and ``info["final_obs"]``
    holds the last one). Environment ``i`` of ``reset(seed=s)`` plays its episodes from seeds
    derived from ``s + i`` only, so results do not depend on the thread count.

    Takes the arguments of :class:`CageEnv`, and ``num_envs``.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(
        self,
        task: str,
        num_envs: int,
        design: Optional[Sequence[float]] = None,
        shape: Union[str, int, None] = None,
        sigma: Optional[float] = None,
        fidelity: str = "kinematic",
        mee_weight: Optional[float] = None,
        horizon: Optional[int] = None,
    ):
        self._env = _native.VecEnv(
            task,
            int(num_envs),
            *_native_args(design, shape, sigma, fidelity, mee_weight, horizon),
        )
        self.task = task
        self.num_envs = self._env.num_envs
        self.single_observation_space, self.single_action_space = _spaces(
            _native.observation_bounds(task), self._env.act_dim
        )
        self.observation_space = gymnasium.vector.utils.batch_space(
            self.single_observation_space, self.num_envs
        )
        self.action_space = gymnasium.vector.utils.batch_space(
            self.single_action_space, self.num_envs
        )
        self._np_random = None

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        if seed is None:
            seed = int(np.random.default_rng().integers(_SEED_LIMIT, dtype=np.uint64))
        if not 0 <= seed < _SEED_LIMIT:
            raise ValueError(f"seed: {seed} must be in [0, 2**64)")
        return self._env.reset(int(seed)), {}

    def step(self, actions):
        a = np.ascontiguousarray(actions, dtype=np.float64).reshape(self.num_envs, -1)
        obs, reward, terminated, truncated, success, mee, caging, final = self._env.step(a)
        ended = terminated | truncated
        info = {"success": success, "mee": mee, "caging": caging}
        if ended.any():
            info["final_obs"] = final
            info["_final_obs"] = ended
        return obs, reward, terminated, truncated, info


def make(
    task: str,
    design: Optional[Sequence[float]] = None,
    shape: Union[str, int, None] = None,
    sigma: Optional[float] = None,
    fidelity: str = "kinematic",
    **kwargs: Any,
) -> CageEnv:
    """The world of ``task`` as a :class:`gymnasium.Env` (see :class:`CageEnv`)."""
    return CageEnv(task, design=design, shape=shape, sigma=sigma, fidelity=fidelity, **kwargs)


def make_vec(task: str, num_envs: int, **kwargs: Any) -> CageVecEnv:
    """``num_envs`` worlds of ``task`` as a :class:`gymnasium.vector.VectorEnv`."""
    return CageVecEnv(task, num_envs, **kwargs)


def fast_mee(
    task: str,
    design: Sequence[float],
    shape: Union[str, int],
    object_pose: Sequence[float],
    tool_pose: Sequence[float],
    joints: Optional[Sequence[float]] = None,
) -> float:
    """The fast minimum escape energy of the object in the tool, J, as the reward and the
    1 kHz cage monitor compute it. Poses are (x, y, z in m, roll, pitch, yaw in rad); Scoop
    also reads the gripper's joint positions."""
    return _native.fast_mee(
        task,
        [float(v) for v in design],
        str(shape),
        [float(v) for v in object_pose],
        [float(v) for v in tool_pose],
        None if joints is None else [float(v) for v in joints],
    )
