//! Checkpoint files: a training run's whole state at a segment boundary, with the settings of
//! its environments, framed like the policy blob (magic, version, postcard payload, CRC-32).

use serde::{Deserialize, Serialize};
use shared::blob::crc32;
use shared::task::TaskId;

use super::train::TrainState;
use crate::env::task::Shaping;

/// The first eight bytes of a checkpoint.
pub const MAGIC: [u8; 8] = *b"CCOPCKPT";
/// The format version written. Version 3 added the intrinsic reward's form to the environment
/// settings, version 2 the normalisation switches to the hyperparameters; version 2 is still
/// read with our form, version 1 with our form and both switches on (how every such run
/// trained).
pub const VERSION: u16 = 3;
/// No checkpoint is larger (a 2 x 256 network is under 2 MB).
pub const MAX_LEN: usize = 64 << 20;

/// The environment settings a run trained with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvSettings {
    /// Task code (`TaskId as u8`).
    pub task: u8,
    /// Disturbance sigma.
    pub sigma: f64,
    /// `w_E` (0: without MEE).
    pub mee_weight: f64,
    /// Episode horizon, actions.
    pub horizon: u32,
    /// The intrinsic reward's form (format 3 on; before, ours).
    pub shaping: Shaping,
}

/// A checkpoint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The environments.
    pub env: EnvSettings,
    /// The run.
    pub state: TrainState,
}

/// Why bytes are not a checkpoint.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CheckpointError {
    /// Not a checkpoint.
    #[error("not a codesign checkpoint (bad magic)")]
    BadMagic,
    /// Another format version.
    #[error("checkpoint format version {0} is not supported (this build reads {VERSION})")]
    Version(u16),
    /// Damaged.
    #[error(
        "checkpoint is truncated or corrupted (CRC-32 stored {stored:#010x}, computed {computed:#010x})"
    )]
    Checksum {
        /// Stored CRC.
        stored: u32,
        /// Computed CRC.
        computed: u32,
    },
    /// The payload does not decode.
    #[error("checkpoint payload does not decode: {0}")]
    Payload(String),
    /// The task code is unknown.
    #[error("checkpoint names unknown task code {0}")]
    Task(u8),
}

impl Checkpoint {
    /// The task.
    pub fn task(&self) -> Result<TaskId, CheckpointError> {
        TaskId::from_code(self.env.task).ok_or(CheckpointError::Task(self.env.task))
    }

    /// The file bytes.
    pub fn encode(&self) -> Vec<u8> {
        let payload = postcard::to_stdvec(self).expect("checkpoints serialise");
        let mut out = Vec::with_capacity(payload.len() + 14);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&payload);
        let crc = crc32(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    /// Reads the file bytes.
    pub fn decode(bytes: &[u8]) -> Result<Checkpoint, CheckpointError> {
        if bytes.len() < 14 || bytes[..8] != MAGIC {
            return Err(CheckpointError::BadMagic);
        }
        let version = u16::from_le_bytes([bytes[8], bytes[9]]);
        if !(1..=VERSION).contains(&version) {
            return Err(CheckpointError::Version(version));
        }
        let end = bytes.len() - 4;
        let stored =
            u32::from_le_bytes([bytes[end], bytes[end + 1], bytes[end + 2], bytes[end + 3]]);
        let computed = crc32(&bytes[..end]);
        if stored != computed {
            return Err(CheckpointError::Checksum { stored, computed });
        }
        let payload = &bytes[10..end];
        let bad = |e: postcard::Error| CheckpointError::Payload(e.to_string());
        let c: Checkpoint = match version {
            1 => postcard::from_bytes::<v1::Checkpoint>(payload)
                .map_err(bad)?
                .into(),
            2 => postcard::from_bytes::<v2::Checkpoint>(payload)
                .map_err(bad)?
                .into(),
            _ => postcard::from_bytes(payload).map_err(bad)?,
        };
        c.task()?;
        Ok(c)
    }
}

/// Format 2's layout, whose environment settings lacked the reward's form: read into today's
/// with our form.
mod v2 {
    use serde::Deserialize;

    use crate::env::task::Shaping;
    use crate::ppo::train::TrainState;

    /// The environment settings of formats 1 and 2.
    #[derive(Deserialize)]
    pub struct EnvSettings {
        task: u8,
        sigma: f64,
        mee_weight: f64,
        horizon: u32,
    }

    impl From<EnvSettings> for super::EnvSettings {
        fn from(e: EnvSettings) -> Self {
            super::EnvSettings {
                task: e.task,
                sigma: e.sigma,
                mee_weight: e.mee_weight,
                horizon: e.horizon,
                shaping: Shaping::Ours,
            }
        }
    }

    #[derive(Deserialize)]
    pub struct Checkpoint {
        env: EnvSettings,
        state: TrainState,
    }

    impl From<Checkpoint> for super::Checkpoint {
        fn from(c: Checkpoint) -> Self {
            super::Checkpoint {
                env: c.env.into(),
                state: c.state,
            }
        }
    }
}

/// Format 1's layout, which lacked the normalisation switches: read into today's with both on.
mod v1 {
    use std::collections::VecDeque;

    use serde::Deserialize;

    use super::v2::EnvSettings;
    use crate::env::EpisodeRecord;
    use crate::ppo::adam::Adam;
    use crate::ppo::agent::{Agent, LossConfig};
    use crate::ppo::normalize::{RewardScaler, RunningStats};
    use crate::ppo::train::{PpoConfig, TrainState};

    #[derive(Deserialize)]
    pub struct Config {
        num_envs: usize,
        rollout_len: usize,
        total_steps: u64,
        minibatches: usize,
        epochs: usize,
        learning_rate: f64,
        anneal_lr: bool,
        gamma: f64,
        gae_lambda: f64,
        norm_adv: bool,
        loss: LossConfig,
        max_grad_norm: f64,
        hidden: Vec<usize>,
        segment_updates: u64,
    }

    #[derive(Deserialize)]
    pub struct State {
        config: Config,
        seed: u64,
        agent: Agent,
        adam: Adam,
        obs_stats: RunningStats,
        rewards: RewardScaler,
        update: u64,
        global_step: u64,
        episodes: u64,
        recent: VecDeque<EpisodeRecord>,
    }

    #[derive(Deserialize)]
    pub struct Checkpoint {
        env: EnvSettings,
        state: State,
    }

    impl From<Checkpoint> for super::Checkpoint {
        fn from(c: Checkpoint) -> Self {
            let s = c.state;
            let k = s.config;
            super::Checkpoint {
                env: c.env.into(),
                state: TrainState {
                    config: PpoConfig {
                        num_envs: k.num_envs,
                        rollout_len: k.rollout_len,
                        total_steps: k.total_steps,
                        minibatches: k.minibatches,
                        epochs: k.epochs,
                        learning_rate: k.learning_rate,
                        anneal_lr: k.anneal_lr,
                        gamma: k.gamma,
                        gae_lambda: k.gae_lambda,
                        norm_adv: k.norm_adv,
                        normalize_obs: true,
                        normalize_reward: true,
                        loss: k.loss,
                        max_grad_norm: k.max_grad_norm,
                        hidden: k.hidden,
                        segment_updates: k.segment_updates,
                    },
                    seed: s.seed,
                    agent: s.agent,
                    adam: s.adam,
                    obs_stats: s.obs_stats,
                    rewards: s.rewards,
                    update: s.update,
                    global_step: s.global_step,
                    episodes: s.episodes,
                    recent: s.recent,
                },
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::ppo::agent::Agent;
    use crate::ppo::train::PpoConfig;

    /// A small VPush checkpoint (its network takes 3 inputs: not VPush's observation).
    pub(crate) fn checkpoint() -> Checkpoint {
        let config = PpoConfig {
            hidden: vec![8],
            ..PpoConfig::default()
        };
        let agent = Agent::new(3, 1, &config.hidden, &mut shared::rng::Rng::new(4));
        let n = agent.len();
        Checkpoint {
            env: EnvSettings {
                task: TaskId::VPush as u8,
                sigma: 0.5,
                mee_weight: 1.0,
                horizon: 300,
                shaping: Shaping::Authors,
            },
            state: TrainState {
                obs_stats: crate::ppo::normalize::RunningStats::new(3),
                rewards: crate::ppo::normalize::RewardScaler::new(config.num_envs, config.gamma),
                config,
                seed: 9,
                agent,
                adam: crate::ppo::adam::Adam::new(n),
                update: 20,
                global_step: 40_960,
                episodes: 77,
                recent: Default::default(),
            },
        }
    }

    fn framed(version: u16, payload: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&version.to_le_bytes());
        out.extend_from_slice(payload);
        let crc = crc32(&out);
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }

    #[test]
    fn a_checkpoint_round_trips_and_another_version_is_refused_by_number() {
        let mut c = checkpoint();
        for shaping in Shaping::ALL {
            c.env.shaping = shaping;
            assert_eq!(Checkpoint::decode(&c.encode()).unwrap(), c);
        }
        let payload = postcard::to_stdvec(&c).unwrap();
        assert_eq!(
            Checkpoint::decode(&framed(4, &payload)),
            Err(CheckpointError::Version(4))
        );
        assert_eq!(
            Checkpoint::decode(&framed(0, &payload)),
            Err(CheckpointError::Version(0))
        );
        // A format-3 payload is not a format-1 one.
        assert!(matches!(
            Checkpoint::decode(&framed(1, &payload)),
            Err(CheckpointError::Payload(_))
        ));
    }

    /// An older format's test file: its version is `version`, and it decodes to the run of
    /// `codesign train --task T --steps 512 --seed 5` (two updates).
    fn older_format(bytes: &[u8], version: u16) -> Checkpoint {
        assert_eq!(u16::from_le_bytes([bytes[8], bytes[9]]), version);
        let c = Checkpoint::decode(bytes).unwrap();
        assert_eq!(
            (c.state.seed, c.state.global_step, c.state.update),
            (5, 512, 2)
        );
        c
    }

    /// An older format's checkpoint, written again, is today's format and reads back the same.
    fn rewrites_in_todays_format(c: &Checkpoint) {
        let again = c.encode();
        assert_eq!(u16::from_le_bytes([again[8], again[9]]), VERSION);
        assert_eq!(&Checkpoint::decode(&again).unwrap(), c);
    }

    #[test]
    fn a_format_1_checkpoint_reads_with_both_normalisations_on() {
        // Written by the last format-1 build: `codesign train --task vpush --steps 512 --seed 5`
        // with `{"ppo": {"hidden": [4], "num_envs": 1, "rollout_len": 256, "minibatches": 4,
        // "epochs": 1}}`.
        let c = older_format(include_bytes!("../../tests/data/checkpoint-format1.bin"), 1);
        assert_eq!(c.task(), Ok(TaskId::VPush));
        let k = &c.state.config;
        assert_eq!(
            (k.hidden.as_slice(), k.num_envs, k.rollout_len),
            (&[4][..], 1, 256)
        );
        assert!(k.normalize_obs && k.normalize_reward);
        // The trained state came through: the observation statistics counted its 512 steps.
        assert!(
            c.state.obs_stats.count > 512.0,
            "{}",
            c.state.obs_stats.count
        );
        assert_eq!(c.env.shaping, Shaping::Ours);
        rewrites_in_todays_format(&c);
    }

    #[test]
    fn a_format_2_checkpoint_reads_with_our_shaping() {
        // Written by the last format-2 build (b2034e8, 2026-12-23):
        // `codesign train --task catch --steps 512 --seed 5` with the config above.
        let c = older_format(include_bytes!("../../tests/data/checkpoint-format2.bin"), 2);
        assert_eq!(c.task(), Ok(TaskId::Catch));
        assert_eq!(c.env.shaping, Shaping::Ours);
        assert_eq!(c.state.config.hidden, [4]);
        // Catch trains without normalisation: format 2 kept the switches.
        assert!(!c.state.config.normalize_obs && !c.state.config.normalize_reward);
        rewrites_in_todays_format(&c);
    }
}
