//! Training as a workflow over its run folder: the task's configuration resolved (defaults,
//! `--config`, overrides) and written, PPO run update by update with `metrics.csv`, an atomic
//! checkpoint at every segment boundary and the best policy so far whenever the training success
//! rises, and a resume that continues bit for bit. The files are [`crate::runs::train`]'s.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use shared::task::TaskId;

use crate::config::TrainConfig;
use crate::env::task::{TaskEnv, TaskEnvConfig};
use crate::env::{Env, VecEnv};
use crate::error::{Error, Result};
use crate::io::{create_dir, write_atomically};
use crate::ppo::checkpoint::{Checkpoint, EnvSettings};
use crate::ppo::train::Trainer;
use crate::progress::Progress;
use crate::runs::train::{
    BEST, CHECKPOINT, CONFIG, METRICS, METRICS_HEADER, WindowSuccess, load_checkpoint, metrics_row,
};

/// One training run: the task, what overrides its defaults, and its folder.
#[derive(Clone, Debug)]
pub struct Training {
    /// The task.
    pub task: TaskId,
    /// Environment steps; `None`: the configuration's.
    pub steps: Option<u64>,
    /// Seed of everything random in the run.
    pub seed: u64,
    /// Disturbance sigma; `None`: the task's training value.
    pub sigma: Option<f64>,
    /// Train without the MEE reward term (w_E = 0), the paper's ablation.
    pub no_mee: bool,
    /// JSON file overriding any of the task's training defaults.
    pub config: Option<PathBuf>,
    /// The run folder: config.json, metrics.csv, checkpoint.bin.
    pub out: PathBuf,
    /// Continue the run in `out` from its last checkpoint (bit-identical to never stopping).
    pub resume: bool,
    /// Environments stepped in parallel; `None`: the configuration's.
    pub envs: Option<usize>,
    /// Write a checkpoint about every this many steps (rounded to whole updates).
    pub checkpoint_every: Option<u64>,
    /// No progress bar.
    pub quiet: bool,
}

/// The environments of a run.
pub fn make_envs(env: &EnvSettings, num_envs: usize, seed: u64) -> Result<VecEnv> {
    let task = TaskId::from_code(env.task)
        .ok_or_else(|| Error::Request(format!("unknown task code {}", env.task)))?;
    if !env.shaping.exists_for(task) {
        return Err(Error::Request(format!(
            "the run's reward form \"{}\" is not one {task} has",
            env.shaping.name()
        )));
    }
    let cfg = TaskEnvConfig::trained(task, env);
    let envs: Vec<Box<dyn Env>> = (0..num_envs)
        .map(|_| Box::new(TaskEnv::new(cfg.clone())) as Box<dyn Env>)
        .collect();
    Ok(VecEnv::new(envs, seed))
}

/// Runs `train`; returns the final checkpoint.
pub fn run(a: &Training) -> Result<Checkpoint> {
    create_dir(&a.out)?;
    let ckpt_path = a.out.join(CHECKPOINT);
    let metrics_path = a.out.join(METRICS);
    let best_path = a.out.join(BEST);
    let (mut trainer, mut metrics) = if a.resume {
        let c = load_checkpoint(&ckpt_path)?;
        let found = c.task().map_err(|e| Error::file(&ckpt_path, e))?;
        if found != a.task {
            return Err(Error::mismatch(
                &ckpt_path,
                format!("the run is for {found}, not {}", a.task),
            ));
        }
        // Keep the metrics rows up to the checkpoint; later ones are redone.
        let old = std::fs::read_to_string(&metrics_path).unwrap_or_default();
        let mut kept = String::from(METRICS_HEADER);
        for line in old.lines().skip(1) {
            let update: u64 = line
                .split(',')
                .next()
                .and_then(|u| u.parse().ok())
                .unwrap_or(u64::MAX);
            if update <= c.state.update {
                kept.push_str(line);
                kept.push('\n');
            }
        }
        let envs = make_envs(&c.env, c.state.config.num_envs, c.state.seed)?;
        let env = c.env.clone();
        (Trainer::resume(c.state, envs), (kept, env))
    } else {
        if ckpt_path.exists() {
            return Err(Error::mismatch(
                &a.out,
                "already holds a run: pass --resume to continue it, or choose another --out",
            ));
        }
        let mut cfg = match &a.config {
            Some(p) => TrainConfig::from_file(a.task, p)?,
            None => TrainConfig::defaults(a.task),
        };
        if let Some(s) = a.steps {
            cfg.ppo.total_steps = s;
        }
        if let Some(s) = a.sigma {
            cfg.sigma = crate::inputs::sigma(s)?;
        }
        if a.no_mee {
            cfg.mee_weight = 0.0;
        }
        if let Some(n) = a.envs {
            cfg.ppo.num_envs = n;
        }
        if let Some(k) = a.checkpoint_every {
            cfg.ppo.segment_updates = (k / cfg.ppo.batch_size() as u64).max(1);
        }
        cfg.check()?;
        let json =
            serde_json::to_string_pretty(&cfg).map_err(|e| Error::file(a.out.join(CONFIG), e))?;
        write_atomically(&a.out.join(CONFIG), json.as_bytes())?;
        let env = EnvSettings {
            task: a.task as u8,
            sigma: cfg.sigma,
            mee_weight: cfg.mee_weight,
            horizon: cfg.horizon,
            shaping: cfg.shaping,
        };
        let envs = make_envs(&env, cfg.ppo.num_envs, a.seed)?;
        (
            Trainer::new(cfg.ppo, a.seed, envs),
            (String::from(METRICS_HEADER), env),
        )
    };
    let (ref mut csv, env) = metrics;
    // The best so far, from the rows up to the checkpoint: the updates after it are redone, and
    // write `best.bin` again where the run never stopped would have.
    let mut best = WindowSuccess::best_of_rows(csv.lines().skip(1));
    let total = trainer.state.config.num_updates() * trainer.state.config.batch_size() as u64;
    let bar = Progress::new("train", total, "steps", a.quiet);
    bar.resume_at(trainer.state.global_step);
    let snapshot = |trainer: &Trainer| Checkpoint {
        env: env.clone(),
        state: trainer.state.clone(),
    };
    let save = |trainer: &Trainer, csv: &str| -> Result<Checkpoint> {
        let c = snapshot(trainer);
        // Metrics first: a kill between the two writes leaves rows past the checkpoint, which a
        // resume drops and redoes; the other order would lose the rows up to it for good.
        write_atomically(&metrics_path, csv.as_bytes())?;
        write_atomically(&ckpt_path, &c.encode())?;
        Ok(c)
    };
    let mut last = save(&trainer, csv)?;
    while !trainer.done() {
        let start = Instant::now();
        let m = trainer.update();
        let fps = trainer.state.config.batch_size() as f64 / start.elapsed().as_secs_f64();
        csv.push_str(&metrics_row(&m, fps));
        bar.set_position(m.global_step);
        let mut msg = String::new();
        let _ = write!(
            msg,
            "success {:.2} return {:.1} mee {:.3}",
            m.success_rate, m.mean_return, m.mean_mee
        );
        bar.set_message(msg);
        let recent = &trainer.state.recent;
        let window = WindowSuccess {
            successes: recent.iter().filter(|r| r.success).count(),
            episodes: recent.len(),
        };
        if window.beats(best) {
            best = Some(window);
            write_atomically(&best_path, &snapshot(&trainer).encode())?;
        }
        if trainer.at_boundary() || trainer.done() {
            last = save(&trainer, csv)?;
        }
    }
    bar.finish();
    Ok(last)
}
