//! Training defaults per task, and the `--config FILE` overrides on top of them.
//!
//! A config file is JSON with any subset of the fields of [`TrainConfig`] (nested as in the
//! struct); what it leaves out keeps the task's default. Unknown fields are errors, so a typo
//! never silently trains with a default.

use std::path::Path;

use serde::{Deserialize, Serialize};
use shared::task::TaskId;

use crate::env::task::Shaping;
use crate::error::{Error, Result};
use crate::ppo::train::PpoConfig;

/// Everything `codesign train` uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// PPO's hyperparameters (defaults in [`PpoConfig`]'s fields).
    pub ppo: PpoConfig,
    /// Disturbance sigma: N for a force, m/s for Catch's velocity kick. Default the task's
    /// training sigma (`codesign tasks`).
    pub sigma: f64,
    /// `w_E`, the reward per joule of MEE per policy action (0: the w/o-MEE ablation). Default
    /// the task's (`codesign tasks`).
    pub mee_weight: f64,
    /// Episode horizon, policy actions. Default the task's (`codesign tasks`).
    pub horizon: u32,
    /// The intrinsic reward's form: the task's default (`"rest"` for Catch, `"ours"` for
    /// the others), or one of `"ours"` (the task module's own form; left out of
    /// `config.json`, whose silence means it, as in every run before 2026-12-24),
    /// `"authors"`, the authors' code's, `"in-flight"`, ours while the object is in flight
    /// and none while it lies in the basket, `"rest"`, ours in flight and, while the object
    /// lies in the basket, the basket's centre closing on it and the action approaching
    /// rest, `"authors-landed"`, ours in flight and the authors' while it lies in the
    /// basket, or `"still"`, the rest form with the basket's travel charged while the
    /// object lies in it (every form but ours is Catch's alone; `docs/tasks.md`, Catch,
    /// `r_int`).
    #[serde(default, skip_serializing_if = "Shaping::is_ours")]
    pub shaping: Shaping,
}

impl TrainConfig {
    /// The task's defaults. Chosen for 2 cores: 8 environments, rollouts of 256 steps (2,048 per
    /// update), 32 minibatches of 64, 10 epochs (CleanRL's batch shape), a 2 x 64 tanh network;
    /// the step budget, learning rate and normalisation are each task's
    /// (`env::task::Rules::training`, with the measurements behind them).
    pub fn defaults(task: TaskId) -> TrainConfig {
        let spec = task.spec();
        let own = crate::env::task::rules(task).training();
        TrainConfig {
            ppo: PpoConfig {
                total_steps: own.steps,
                learning_rate: own.learning_rate,
                normalize_obs: own.normalize,
                normalize_reward: own.normalize,
                ..PpoConfig::default()
            },
            sigma: spec.disturbance.train_sigma,
            mee_weight: spec.mee_reward_weight,
            horizon: spec.timing.horizon_actions,
            shaping: own.shaping,
        }
    }

    /// The defaults of `task` with the JSON object in `text` laid over them.
    /// Errors name the field (serde's message, or [`Self::check`]'s).
    pub fn with_overrides(task: TaskId, text: &str) -> Result<TrainConfig> {
        let bad = |e: serde_json::Error| Error::setting("--config", format!(": {e}"));
        let mut base = serde_json::to_value(TrainConfig::defaults(task)).map_err(bad)?;
        let over: serde_json::Value = serde_json::from_str(text).map_err(bad)?;
        if !over.is_object() {
            return Err(Error::setting(
                "--config",
                ": the config must be a JSON object",
            ));
        }
        merge(&mut base, over);
        let c: TrainConfig = serde_json::from_value(base).map_err(bad)?;
        c.check()?;
        if !c.shaping.exists_for(task) {
            return Err(Error::setting(
                "shaping",
                format!(
                    " \"{}\" is Catch's alone; {task} has one form, \"ours\"",
                    c.shaping.name()
                ),
            ));
        }
        Ok(c)
    }

    /// Reads a config file over the task's defaults; errors name the file.
    pub fn from_file(task: TaskId, path: &Path) -> Result<TrainConfig> {
        let bytes = crate::io::read_bounded(path, 1 << 20, "config file")?;
        let text = String::from_utf8(bytes).map_err(|_| Error::file(path, "not UTF-8 text"))?;
        TrainConfig::with_overrides(task, &text).map_err(|e| match e {
            // The file is named instead of the flag that named it.
            Error::Setting {
                setting: "--config",
                reason,
            } => Error::file(path, reason.trim_start_matches(": ")),
            other => Error::file(path, other),
        })
    }

    /// Checks the ranges that would make training meaningless or crash.
    pub fn check(&self) -> Result<()> {
        let p = &self.ppo;
        let positive = [
            ("ppo.num_envs", p.num_envs as f64),
            ("ppo.rollout_len", p.rollout_len as f64),
            ("ppo.minibatches", p.minibatches as f64),
            ("ppo.epochs", p.epochs as f64),
            ("ppo.learning_rate", p.learning_rate),
            ("ppo.max_grad_norm", p.max_grad_norm),
            ("ppo.segment_updates", p.segment_updates as f64),
            ("horizon", self.horizon as f64),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::setting(name, format!(" must be positive, got {v}")));
            }
        }
        if p.minibatches > p.batch_size() {
            return Err(Error::setting(
                "ppo.minibatches",
                format!(
                    " {} exceeds the batch of {} steps",
                    p.minibatches,
                    p.batch_size()
                ),
            ));
        }
        for (name, v) in [("ppo.gamma", p.gamma), ("ppo.gae_lambda", p.gae_lambda)] {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::setting(name, format!(" must be in [0, 1], got {v}")));
            }
        }
        if p.hidden.is_empty() || p.hidden.iter().any(|&h| h == 0 || h > 256) {
            return Err(Error::setting(
                "ppo.hidden",
                format!(" {:?}: 1 to 3 layers of 1 to 256 units", p.hidden),
            ));
        }
        if p.hidden.len() > 3 {
            return Err(Error::setting(
                "ppo.hidden",
                format!(
                    " {:?}: at most 3 hidden layers (the blob holds 4 layers)",
                    p.hidden
                ),
            ));
        }
        if !(self.sigma.is_finite() && self.sigma >= 0.0) {
            return Err(Error::setting(
                "sigma",
                format!(" must be a finite number >= 0, got {}", self.sigma),
            ));
        }
        if !(self.mee_weight.is_finite() && self.mee_weight >= 0.0) {
            return Err(Error::setting(
                "mee_weight",
                format!(" must be a finite number >= 0, got {}", self.mee_weight),
            ));
        }
        let l = &p.loss;
        if !(l.clip.is_finite() && l.clip > 0.0) {
            return Err(Error::setting(
                "ppo.loss.clip",
                format!(" must be a finite number > 0, got {}", l.clip),
            ));
        }
        if !(l.value_coef.is_finite() && l.value_coef >= 0.0) {
            return Err(Error::setting(
                "ppo.loss.value_coef",
                format!(" must be a finite number >= 0, got {}", l.value_coef),
            ));
        }
        // A negative entropy coefficient is a penalty (BENCHMARKS.md tried one): allowed.
        if !l.entropy_coef.is_finite() {
            return Err(Error::setting(
                "ppo.loss.entropy_coef",
                format!(" must be a finite number, got {}", l.entropy_coef),
            ));
        }
        if p.total_steps < p.batch_size() as u64 {
            return Err(Error::setting(
                "ppo.total_steps",
                format!(
                    " {} is less than one update of {} steps",
                    p.total_steps,
                    p.batch_size()
                ),
            ));
        }
        Ok(())
    }
}

fn merge(base: &mut serde_json::Value, over: serde_json::Value) {
    match (base, over) {
        (serde_json::Value::Object(b), serde_json::Value::Object(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) if slot.is_object() && v.is_object() => merge(slot, v),
                    _ => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, o) => *b = o,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_keep_the_rest_and_typos_are_errors() {
        let c =
            TrainConfig::with_overrides(TaskId::Catch, r#"{"ppo": {"epochs": 4}, "sigma": 0.1}"#)
                .unwrap();
        assert_eq!(c.ppo.epochs, 4);
        assert_eq!(c.ppo.num_envs, 8);
        assert_eq!(c.sigma, 0.1);
        let e = TrainConfig::with_overrides(TaskId::Catch, r#"{"ppo": {"epoch": 4}}"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `epoch`"), "{e}");
        let e = TrainConfig::with_overrides(TaskId::Catch, r#"{"ppo": {"gamma": 2}}"#).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Setting {
                    setting: "ppo.gamma",
                    ..
                }
            ),
            "{e}"
        );
        assert!(TrainConfig::with_overrides(TaskId::Catch, "[1]").is_err());
        for t in TaskId::ALL {
            TrainConfig::defaults(t).check().unwrap();
        }
    }

    /// The setting `check` refuses `json` for, or None when it accepts it.
    fn refused(json: &str) -> Option<&'static str> {
        match TrainConfig::with_overrides(TaskId::VPush, json) {
            Ok(_) => None,
            Err(Error::Setting { setting, .. }) => Some(setting),
            Err(e) => panic!("{json}: not a setting error: {e}"),
        }
    }

    #[test]
    fn every_limit_is_refused_just_outside_and_accepted_just_inside() {
        let cases: [(&str, &str, &str); 10] = [
            (
                r#"{"ppo": {"hidden": [64, 64, 64]}}"#,
                r#"{"ppo": {"hidden": [64, 64, 64, 64]}}"#,
                "ppo.hidden",
            ),
            (
                r#"{"ppo": {"hidden": [256]}}"#,
                r#"{"ppo": {"hidden": [257]}}"#,
                "ppo.hidden",
            ),
            (
                r#"{"ppo": {"hidden": [1]}}"#,
                r#"{"ppo": {"hidden": []}}"#,
                "ppo.hidden",
            ),
            (
                r#"{"ppo": {"minibatches": 2048}}"#,
                r#"{"ppo": {"minibatches": 2049}}"#,
                "ppo.minibatches",
            ),
            (
                r#"{"ppo": {"total_steps": 2048}}"#,
                r#"{"ppo": {"total_steps": 2047}}"#,
                "ppo.total_steps",
            ),
            (r#"{"sigma": 0}"#, r#"{"sigma": -0.001}"#, "sigma"),
            (
                r#"{"mee_weight": 0}"#,
                r#"{"mee_weight": -0.001}"#,
                "mee_weight",
            ),
            (
                r#"{"ppo": {"gamma": 1}}"#,
                r#"{"ppo": {"gamma": 1.001}}"#,
                "ppo.gamma",
            ),
            (
                r#"{"ppo": {"loss": {"clip": 0.001, "clip_value": true, "entropy_coef": 0, "value_coef": 0}}}"#,
                r#"{"ppo": {"loss": {"clip": 0, "clip_value": true, "entropy_coef": 0, "value_coef": 0}}}"#,
                "ppo.loss.clip",
            ),
            (
                r#"{"ppo": {"loss": {"clip": 0.2, "clip_value": true, "entropy_coef": -0.01, "value_coef": 0}}}"#,
                r#"{"ppo": {"loss": {"clip": 0.2, "clip_value": true, "entropy_coef": 0, "value_coef": -0.001}}}"#,
                "ppo.loss.value_coef",
            ),
        ];
        for (inside, outside, setting) in cases {
            assert_eq!(refused(inside), None, "{inside}");
            assert_eq!(refused(outside), Some(setting), "{outside}");
        }
        assert_eq!(refused(r#"{"ppo": {"epochs": 0}}"#), Some("ppo.epochs"));
        assert_eq!(refused(r#"{"ppo": {"num_envs": 0}}"#), Some("ppo.num_envs"));
    }

    #[test]
    fn catchs_forms_are_its_alone_its_default_is_rest_and_ours_stays_out_of_the_file() {
        let c = TrainConfig::with_overrides(TaskId::Catch, r#"{"shaping": "authors"}"#).unwrap();
        assert_eq!(c.shaping, Shaping::Authors);
        assert!(
            serde_json::to_string(&c)
                .unwrap()
                .contains(r#""shaping":"authors""#)
        );
        // Catch's default is the rest form, and it is written; ours is not, so older runs'
        // config.json, which name no form, stay the same and still mean ours.
        let default = TrainConfig::defaults(TaskId::Catch);
        assert_eq!(default.shaping, Shaping::Rest);
        assert!(
            serde_json::to_string(&default)
                .unwrap()
                .contains(r#""shaping":"rest""#)
        );
        let ours = TrainConfig::with_overrides(TaskId::Catch, r#"{"shaping": "ours"}"#).unwrap();
        assert_eq!(ours.shaping, Shaping::Ours);
        assert!(!serde_json::to_string(&ours).unwrap().contains("shaping"));
        let silent: TrainConfig =
            serde_json::from_str(&serde_json::to_string(&ours).unwrap()).unwrap();
        assert_eq!(silent.shaping, Shaping::Ours);
        assert_eq!(TrainConfig::defaults(TaskId::VPush).shaping, Shaping::Ours);
        assert_eq!(refused(r#"{"shaping": "authors"}"#), Some("shaping"));
        assert_eq!(refused(r#"{"shaping": "ours"}"#), None);
        assert!(matches!(
            TrainConfig::with_overrides(TaskId::Catch, r#"{"shaping": "theirs"}"#),
            Err(Error::Setting {
                setting: "--config",
                ..
            })
        ));
    }
}
