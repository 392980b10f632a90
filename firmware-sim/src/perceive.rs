//! Perception for a robot that reports only its own joints (a Franka over FCI): publishes a
//! scene's object pose and goal on `<name>/perception`, as a motion-capture bridge would in a
//! lab. The object is where the scene's reset puts it and stays there: nothing here couples it to
//! an arm this process does not simulate, so it is a stand-in for a test, not a world.

use std::time::{Duration, Instant};

use shared::ports::PerceptionPorts;
use shared::wire::Perception;

use crate::{Scene, SceneConfig};

/// What `perceive` is asked.
#[derive(Clone, Debug)]
pub struct PerceiveConfig {
    /// The scene whose reset gives the object and the goal.
    pub scene: SceneConfig,
    /// iceoryx2 service prefix.
    pub service: String,
    /// Samples per second.
    pub rate_hz: f64,
    /// Stop after this long (default: until SIGINT or SIGTERM).
    pub duration: Option<Duration>,
}

/// Publishes until the duration is spent or a signal comes; returns the samples published.
pub fn perceive(config: &PerceiveConfig) -> Result<u64, String> {
    if !(config.rate_hz.is_finite() && config.rate_hz > 0.0 && config.rate_hz <= 10_000.0) {
        return Err(format!(
            "--rate-hz {} must be in (0, 10000]",
            config.rate_hz
        ));
    }
    let mut scene = Scene::new(config.scene.clone()).map_err(|e| e.to_string())?;
    let s = scene.state();
    let ports = PerceptionPorts::open(&config.service).map_err(|e| e.to_string())?;
    let period = Duration::from_secs_f64(1.0 / config.rate_hz);
    let start = Instant::now();
    let mut sample = Perception {
        shape: s.shape,
        object_pose: s.object_pose,
        goal: s.goal,
        ..Perception::ZERO
    };
    loop {
        sample.seq += 1;
        sample.stamp_ns = start.elapsed().as_nanos() as u64;
        ports.publish(&sample).map_err(|e| e.to_string())?;
        if config.duration.is_some_and(|d| start.elapsed() >= d) {
            return Ok(sample.seq);
        }
        let next = start + period.mul_f64(sample.seq as f64);
        let wait = next.saturating_duration_since(Instant::now());
        if ports.stop_requested(wait) {
            return Ok(sample.seq);
        }
    }
}
