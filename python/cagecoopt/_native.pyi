"""Type stubs of the Rust extension (python/src/lib.rs). Units: m, rad, s, kg, J."""

from typing import List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]
Bools = npt.NDArray[np.bool_]

def tasks() -> List[str]: ...
def evaluation_seed(seed: int, index: int) -> int: ...
def observation_bounds(task: str) -> Tuple[List[float], List[float]]: ...
def fast_mee(
    task: str,
    design: Sequence[float],
    shape: str,
    object_pose: Sequence[float],
    tool_pose: Sequence[float],
    joints: Optional[Sequence[float]] = None,
) -> float: ...

class Env:
    def __init__(
        self,
        task: str,
        design: Optional[Sequence[float]] = None,
        shape: Optional[str] = None,
        sigma: Optional[float] = None,
        fidelity: str = "kinematic",
        mee_weight: Optional[float] = None,
        horizon: Optional[int] = None,
    ) -> None: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def act_dim(self) -> int: ...
    @property
    def task(self) -> str: ...
    @property
    def observation_bounds(self) -> Tuple[List[float], List[float]]: ...
    @property
    def seconds_per_action(self) -> float: ...
    def reset(self, seed: int) -> F64: ...
    def step(self, action: F64) -> Tuple[F64, float, bool, bool, bool, float, float]: ...
    def design(self) -> List[float]: ...
    def shape(self) -> int: ...
    def state(
        self,
    ) -> Optional[Tuple[Tuple[float, ...], Tuple[float, ...], Tuple[float, ...]]]: ...

class VecEnv:
    def __init__(
        self,
        task: str,
        num_envs: int,
        design: Optional[Sequence[float]] = None,
        shape: Optional[str] = None,
        sigma: Optional[float] = None,
        fidelity: str = "kinematic",
        mee_weight: Optional[float] = None,
        horizon: Optional[int] = None,
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def act_dim(self) -> int: ...
    def reset(self, seed: int) -> F64: ...
    def step(
        self, actions: F64
    ) -> Tuple[F64, F64, Bools, Bools, Bools, F64, F64, F64]: ...
