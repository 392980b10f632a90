//! `cagecoopt._native`: the four tasks' environments of `codesign::env` and the fast MEE of
//! `shared::mee`, for Python. The Gymnasium classes in `cagecoopt/__init__.py` wrap these; this
//! module does the validation (every error a `ValueError` naming the argument) and the stepping,
//! with the GIL released while worlds step.

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;

use codesign::env::task::{TaskEnv, TaskEnvConfig};
use codesign::env::{Env, Step};
use firmware_sim::scene::Fidelity;
use shared::rng::derive_seed;
use shared::task::{Morphology, ShapeId, TaskId};
use shared::wire::RobotState;

/// What one `step` returns to Python: observation, reward, terminated, truncated, success,
/// MEE (J) and the reward's caging term.
type StepOut<'py> = (Bound<'py, PyArray1<f64>>, f64, bool, bool, bool, f64, f64);

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn task_of(name: &str) -> PyResult<TaskId> {
    name.parse::<TaskId>().map_err(|_| {
        let names: Vec<&str> = TaskId::ALL.iter().map(|t| t.name()).collect();
        value_error(format!("task: '{name}' is not one of {}", names.join(", ")))
    })
}

/// The environment configuration from Python's arguments, validated as the command line
/// validates its flags.
fn config(
    task: &str,
    design: Option<Vec<f64>>,
    shape: Option<&str>,
    sigma: Option<f64>,
    fidelity: &str,
    mee_weight: Option<f64>,
    horizon: Option<u32>,
) -> PyResult<TaskEnvConfig> {
    let task = task_of(task)?;
    let mut cfg = TaskEnvConfig::new(task);
    cfg.morphology = codesign::inputs::morphology(task, design.as_deref())
        .map_err(|e| value_error(format!("design: {e}")))?;
    cfg.shape =
        codesign::inputs::shape(task, shape).map_err(|e| value_error(format!("shape: {e}")))?;
    if let Some(s) = sigma {
        cfg.sigma = codesign::inputs::sigma(s).map_err(|e| value_error(format!("sigma: {e}")))?;
    }
    cfg.fidelity = match fidelity {
        "kinematic" => Fidelity::Kinematic,
        "kinematic-fine" => Fidelity::KinematicFine,
        "arm" => Fidelity::Arm,
        other => {
            return Err(value_error(format!(
                "fidelity: '{other}' is not 'kinematic', 'kinematic-fine' or 'arm'"
            )));
        }
    };
    if let Some(w) = mee_weight {
        if !(w.is_finite() && w >= 0.0) {
            return Err(value_error(format!(
                "mee_weight: {w} must be finite and 0 or more"
            )));
        }
        cfg.mee_weight = w;
    }
    if let Some(h) = horizon {
        if h == 0 {
            return Err(value_error("horizon: must be at least 1 action"));
        }
        cfg.horizon = h;
    }
    Ok(cfg)
}

/// The observation's bounds where the task fixes them (`shared::task::observation::
/// static_range`: the design's entries within the schema's bounds, the shape's within the
/// set's), infinite elsewhere: positions and velocities are not clipped.
fn observation_bounds(task: TaskId) -> (Vec<f64>, Vec<f64>) {
    task.spec()
        .observation
        .iter()
        .map(|f| match shared::task::observation::static_range(task, f) {
            Some((lo, hi)) => (lo as f64, hi as f64),
            None => (f64::NEG_INFINITY, f64::INFINITY),
        })
        .unzip()
}

/// The action of one environment, checked: its length and finite entries.
fn check_action(action: &[f64], act_dim: usize) -> PyResult<()> {
    if action.len() != act_dim {
        return Err(value_error(format!(
            "action: {} entries, the task takes {act_dim}",
            action.len()
        )));
    }
    if let Some(i) = action.iter().position(|a| !a.is_finite()) {
        return Err(value_error(format!(
            "action: entry {i} is {}, not a finite number",
            action[i]
        )));
    }
    Ok(())
}

/// One task environment.
#[pyclass(module = "cagecoopt._native", name = "Env")]
struct PyEnv {
    env: TaskEnv,
    task: TaskId,
    fidelity: Fidelity,
    obs: Vec<f64>,
    started: bool,
}

#[pymethods]
impl PyEnv {
    #[new]
    #[pyo3(signature = (task, design=None, shape=None, sigma=None, fidelity="kinematic", mee_weight=None, horizon=None))]
    fn new(
        task: &str,
        design: Option<Vec<f64>>,
        shape: Option<&str>,
        sigma: Option<f64>,
        fidelity: &str,
        mee_weight: Option<f64>,
        horizon: Option<u32>,
    ) -> PyResult<Self> {
        let cfg = config(task, design, shape, sigma, fidelity, mee_weight, horizon)?;
        let (task, fidelity) = (cfg.task, cfg.fidelity);
        let env = TaskEnv::new(cfg);
        let obs = vec![0.0; env.obs_dim()];
        Ok(PyEnv {
            env,
            task,
            fidelity,
            obs,
            started: false,
        })
    }

    /// Observation entries.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.env.obs_dim()
    }

    /// Action entries.
    #[getter]
    fn act_dim(&self) -> usize {
        self.env.act_dim()
    }

    /// The task's name.
    #[getter]
    fn task(&self) -> &'static str {
        self.task.name()
    }

    /// Simulated seconds one action lasts (its physics steps at this fidelity).
    #[getter]
    fn seconds_per_action(&self) -> f64 {
        self.fidelity.action_period(self.task)
    }

    /// `(low, high)` of every observation entry (see `observation_bounds`).
    #[getter]
    fn observation_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        observation_bounds(self.task)
    }

    /// Starts an episode from `seed` and returns its first observation.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray1<f64>> {
        let (env, obs) = (&mut self.env, &mut self.obs);
        py.detach(|| env.reset(seed, obs));
        self.started = true;
        Array1::from(self.obs.clone()).into_pyarray(py)
    }

    /// Applies one action in `[-1, 1]` (clipped) and returns
    /// `(obs, reward, terminated, truncated, success, mee_j, caging)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<StepOut<'py>> {
        if !self.started {
            return Err(PyRuntimeError::new_err("call reset() before step()"));
        }
        let action = action.as_slice().map_err(value_error)?.to_vec();
        check_action(&action, self.env.act_dim())?;
        let (env, obs) = (&mut self.env, &mut self.obs);
        let s: Step = py.detach(|| env.step(&action, obs));
        if s.terminated || s.truncated {
            self.started = false;
        }
        Ok((
            Array1::from(self.obs.clone()).into_pyarray(py),
            s.reward,
            s.terminated,
            s.truncated,
            s.success,
            s.mee,
            s.caging,
        ))
    }

    /// The current episode's design, in the task's schema order.
    fn design(&self) -> Vec<f64> {
        self.env.morphology().values().to_vec()
    }

    /// The current episode's shape: its index in the task's set.
    fn shape(&self) -> usize {
        self.env.shape().0 as usize
    }

    /// The scene now, as the fast MEE reads it: `(object_pose, tool_pose, joints)`, poses as
    /// (x, y, z in m, roll, pitch, yaw in rad); `None` before the first reset.
    #[allow(clippy::type_complexity)]
    fn state(&mut self) -> Option<([f64; 6], [f64; 6], [f64; 7])> {
        self.env
            .scene_state()
            .map(|s| (s.object_pose, s.tool_pose, s.joints))
    }
}

/// `n` environments of one task, stepped together in Rust, in parallel, without the GIL.
/// Environment `i` of a reset with `seed` starts its episodes from seeds `seed + i`, then
/// `derive_seed(seed + i, k, 0)` for its `k`-th later episode (reset automatically when one
/// ends), so every trajectory is the same whatever the thread count.
#[pyclass(module = "cagecoopt._native", name = "VecEnv")]
struct PyVecEnv {
    envs: Vec<TaskEnv>,
    base: Vec<u64>,
    episodes: Vec<u64>,
    obs: Vec<Vec<f64>>,
    started: bool,
}

#[pymethods]
impl PyVecEnv {
    #[new]
    #[pyo3(signature = (task, num_envs, design=None, shape=None, sigma=None, fidelity="kinematic", mee_weight=None, horizon=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        task: &str,
        num_envs: usize,
        design: Option<Vec<f64>>,
        shape: Option<&str>,
        sigma: Option<f64>,
        fidelity: &str,
        mee_weight: Option<f64>,
        horizon: Option<u32>,
    ) -> PyResult<Self> {
        if !(1..=4096).contains(&num_envs) {
            return Err(value_error(format!(
                "num_envs: {num_envs} must be 1 to 4096"
            )));
        }
        let cfg = config(task, design, shape, sigma, fidelity, mee_weight, horizon)?;
        let envs: Vec<TaskEnv> = (0..num_envs).map(|_| TaskEnv::new(cfg.clone())).collect();
        let dim = envs[0].obs_dim();
        Ok(PyVecEnv {
            envs,
            base: vec![0; num_envs],
            episodes: vec![0; num_envs],
            obs: vec![vec![0.0; dim]; num_envs],
            started: false,
        })
    }

    /// Environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// Observation entries of one environment.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.envs[0].obs_dim()
    }

    /// Action entries of one environment.
    #[getter]
    fn act_dim(&self) -> usize {
        self.envs[0].act_dim()
    }

    /// Starts every environment's first episode (environment `i` from `seed + i`) and returns
    /// the observations, `num_envs x obs_dim`.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> Bound<'py, PyArray2<f64>> {
        for (i, (b, k)) in self.base.iter_mut().zip(&mut self.episodes).enumerate() {
            *b = seed.wrapping_add(i as u64);
            *k = 0;
        }
        let (envs, obs, base) = (&mut self.envs, &mut self.obs, &self.base);
        py.detach(|| {
            envs.par_iter_mut()
                .zip(obs.par_iter_mut())
                .zip(base.par_iter())
                .for_each(|((env, o), b)| env.reset(*b, o));
        });
        self.started = true;
        rows(py, &self.obs)
    }

    /// Steps every environment with its row of `actions` (`num_envs x act_dim`, clipped to
    /// `[-1, 1]`), resetting those whose episode ended. Returns `(obs, rewards, terminated,
    /// truncated, success, mee_j, caging, final_obs)`: `obs` holds the next episode's first
    /// observation where one ended, and `final_obs` the ended episode's last (other rows equal
    /// `obs`).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray2<f64>>,
    )> {
        if !self.started {
            return Err(PyRuntimeError::new_err("call reset() before step()"));
        }
        let a = actions.as_array();
        let (n, act) = (self.envs.len(), self.envs[0].act_dim());
        if a.shape() != [n, act] {
            return Err(value_error(format!(
                "actions: shape {:?}, expected [{n}, {act}]",
                a.shape()
            )));
        }
        let rows_in: Vec<Vec<f64>> = a.outer_iter().map(|r| r.to_vec()).collect();
        for r in &rows_in {
            check_action(r, act)?;
        }
        let (envs, obs, base, episodes) = (
            &mut self.envs,
            &mut self.obs,
            &self.base,
            &mut self.episodes,
        );
        let results: Vec<(Step, Vec<f64>)> = py.detach(|| {
            envs.par_iter_mut()
                .zip(obs.par_iter_mut())
                .zip(episodes.par_iter_mut())
                .zip(base.par_iter())
                .zip(rows_in.par_iter())
                .map(|((((env, o), k), b), action)| {
                    let s = env.step(action, o);
                    let last = o.clone();
                    if s.terminated || s.truncated {
                        *k += 1;
                        env.reset(derive_seed(*b, *k, 0), o);
                    }
                    (s, last)
                })
                .collect()
        });
        let steps: Vec<Step> = results.iter().map(|(s, _)| *s).collect();
        let last: Vec<Vec<f64>> = results.into_iter().map(|(_, o)| o).collect();
        let col = |f: fn(&Step) -> f64| Array1::from_iter(steps.iter().map(f)).into_pyarray(py);
        let flag = |f: fn(&Step) -> bool| Array1::from_iter(steps.iter().map(f)).into_pyarray(py);
        Ok((
            rows(py, &self.obs),
            col(|s| s.reward),
            flag(|s| s.terminated),
            flag(|s| s.truncated),
            flag(|s| s.success),
            col(|s| s.mee),
            col(|s| s.caging),
            rows(py, &last),
        ))
    }
}

fn rows<'py>(py: Python<'py>, rows: &[Vec<f64>]) -> Bound<'py, PyArray2<f64>> {
    let (n, d) = (rows.len(), rows.first().map_or(0, Vec::len));
    Array2::from_shape_fn((n, d), |(i, j)| rows[i][j]).into_pyarray(py)
}

/// The fast minimum escape energy (J) of the object in the tool, as the reward and the 1 kHz
/// cage monitor compute it: `task`, the design (schema order), the shape (name or index), the
/// object's and the tool's poses (x, y, z in m; roll, pitch, yaw in rad) and, for Scoop, the
/// gripper's joint positions.
#[pyfunction]
#[pyo3(signature = (task, design, shape, object_pose, tool_pose, joints=None))]
fn fast_mee(
    task: &str,
    design: Vec<f64>,
    shape: &str,
    object_pose: [f64; 6],
    tool_pose: [f64; 6],
    joints: Option<Vec<f64>>,
) -> PyResult<f64> {
    let task = task_of(task)?;
    let morphology =
        Morphology::new(task, &design).map_err(|e| value_error(format!("design: {e}")))?;
    let shape: ShapeId = task
        .spec()
        .parse_shape(shape)
        .ok_or_else(|| value_error(format!("shape: '{shape}' is not one of {task}'s shapes")))?;
    let mut state = RobotState::ZERO;
    state.task = task as u8 as u16;
    state.shape = shape.0 as u16;
    state.object_pose = object_pose;
    state.tool_pose = tool_pose;
    if let Some(j) = joints {
        if j.len() > state.joints.len() || j.iter().any(|v| !v.is_finite()) {
            return Err(value_error(format!(
                "joints: at most {} finite entries, got {j:?}",
                state.joints.len()
            )));
        }
        state.joints[..j.len()].copy_from_slice(&j);
    }
    if object_pose.iter().chain(&tool_pose).any(|v| !v.is_finite()) {
        return Err(value_error("object_pose and tool_pose must be finite"));
    }
    Ok(shared::mee::min_escape_energy(&morphology, shape, &state))
}

/// `(low, high)` of every observation entry of `task` (see `observation_bounds`).
#[pyfunction(name = "observation_bounds")]
fn task_observation_bounds(task: &str) -> PyResult<(Vec<f64>, Vec<f64>)> {
    Ok(observation_bounds(task_of(task)?))
}

/// The seed of episode `index` of `codesign evaluate --seed seed` (and of every evaluation that
/// shares its episodes): evaluating a Python policy on these seeds plays the same episodes.
#[pyfunction]
fn evaluation_seed(seed: u64, index: u64) -> u64 {
    derive_seed(seed, 0, index)
}

/// The task names, in the order of the paper's table.
#[pyfunction]
fn tasks() -> Vec<&'static str> {
    TaskId::ALL.iter().map(|t| t.name()).collect()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEnv>()?;
    m.add_class::<PyVecEnv>()?;
    m.add_function(wrap_pyfunction!(fast_mee, m)?)?;
    m.add_function(wrap_pyfunction!(tasks, m)?)?;
    m.add_function(wrap_pyfunction!(task_observation_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(evaluation_seed, m)?)?;
    Ok(())
}
