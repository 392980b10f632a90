//! The runtime on a Franka's own interface (FCI): the controller runs inside the FCI client's
//! 1 kHz joint-velocity callback (`franka-rs`, a pure-Rust libfranka), with the arm's state from
//! the robot and the object's pose from an iceoryx2 perception service (motion capture in a lab,
//! `firmware-sim perceive` in a test).
//!
//! A run: connect, take the arm the robot reports (the FR3 on FCI v10, the Panda on v5) and
//! check it against `--arm`, read the state, check the joints inside the arm's limits. With
//! `--dry-run` it stops there and moves nothing. Otherwise: wait for perception, set the
//! collision thresholds, move to the task's start pose (a minimum-jerk joint motion, ended with
//! `MotionFinished` at rest), then the episode: every callback joins the robot's joints and the
//! newest perception into one [`RobotState`], steps the same [`Controller`] the iceoryx2 path
//! steps, and turns its planar tool twist into joint velocities with [`shared::arm::Servo`] under
//! the arm's limits (speed, acceleration, jerk, position and the FR3's position-based envelope).
//! The run ends after `--cycles` or on SIGINT/SIGTERM with the controller's ramp to rest, then
//! the servo's own ramp of the joint velocities to zero, and `MotionFinished` (a signal during
//! the move to the start pose ramps that motion to rest and ends the run there). A reflex of the
//! robot ends it with the reflex's names; the robot keeps the error until its operator clears it.
//!
//! Telemetry goes out every 100 cycles on `<--service>/telemetry`, as on the iceoryx2 path and
//! from a thread of its own ([`crate::telemetry`]), so `runtime monitor` watches an FCI run too,
//! started before it or during it.
//!
//! Nothing in the callback allocates: the controller, servo, histograms and ports are made
//! before the motion starts (the binary counts the callback thread's allocations and reports
//! them).

use std::time::{Duration, Instant};

use franka::{
    ControllerMode, FciVersion, FrankaError, JointVelocities, MAX_CUTOFF_FREQUENCY, RealtimeConfig,
    Robot, motion_finished,
};
use shared::arm::{self, Servo};
use shared::blob::PolicyBlob;
use shared::control::{Controller, ControllerConfig, Mode};
use shared::ports::{FciPorts, PortError};
use shared::task::franka::{ArmSpec, FR3, JOINTS, PANDA, RateLimits};
use shared::task::geometry::U_TIP_HEIGHT;
use shared::task::success::Judge;
use shared::task::upush::START_YAW;
use shared::task::{CONTROL_PERIOD_NS, TaskId};
use shared::wire::{Perception, RobotState, command_flags, state_flags};

use crate::histogram::Histogram;
use crate::telemetry::{TelemetryError, TelemetrySender, TelemetryThread};
use crate::{Judged, Outcome};

/// The collision thresholds set before moving, Nm (joints) and N / Nm (Cartesian): libfranka's
/// example defaults (`setDefaultBehavior`), well above what pushing a light object on a table
/// needs and below what hitting the table would give.
pub const COLLISION_TORQUE: [f64; JOINTS] = [20.0; JOINTS];
/// Cartesian collision thresholds, N and Nm.
pub const COLLISION_FORCE: [f64; 6] = [20.0; 6];
/// Telemetry goes out every this many episode cycles, as on the iceoryx2 path.
pub const TELEMETRY_EVERY: u64 = 100;
/// The cycles over which the robot computes its `control_command_success_rate`.
pub const SUCCESS_RATE_WINDOW: u64 = 100;
/// The start motion's speed bound, rad/s per joint: slow enough for an operator to watch.
pub const START_SPEED: f64 = 0.25;

/// A fault for tests: from robot cycle `at_cycle` of the episode, `step` rad/s is added to joint
/// `joint`'s command, a jump the robot must refuse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityStep {
    /// Episode cycle of the jump.
    pub at_cycle: u64,
    /// Joint index, 0 to 6.
    pub joint: usize,
    /// Added velocity, rad/s.
    pub step: f64,
}

/// What an FCI run is asked.
#[derive(Clone, Debug)]
pub struct FciConfig {
    /// The robot's address (`HOST` or `HOST:PORT`).
    pub host: String,
    /// The arm the operator expects (`--arm`); `None`: whatever the robot reports.
    pub arm: Option<&'static ArmSpec>,
    /// Refuse to run without real-time scheduling (libfranka's default); off on machines
    /// without a real-time kernel, such as a simulator's.
    pub enforce_realtime: bool,
    /// Connect, read and report the state, move nothing.
    pub dry_run: bool,
    /// iceoryx2 service prefix of perception.
    pub perception: String,
    /// iceoryx2 service prefix the run's telemetry goes out on (`runtime monitor` reads it).
    pub service: String,
    /// Perception older than this (robot time since its newest sample arrived) hides the
    /// object: the controller's safe stop follows.
    pub perception_max_age: Duration,
    /// Controller settings.
    pub controller: ControllerConfig,
    /// Episode length in robot cycles (`None`: until a signal).
    pub cycles: Option<u64>,
    /// The flange's start position (x, y), m; at the task's working height and start yaw.
    pub start: [f64; 2],
    /// How long to wait for perception's first sample.
    pub connect_timeout: Duration,
    /// A fault for tests.
    pub fault: Option<VelocityStep>,
}

/// How an FCI run ended.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum FciEnd {
    /// Still running.
    #[default]
    Running,
    /// `--dry-run`: the state was read, nothing moved.
    DryRun,
    /// `--cycles` were run, the motion brought to rest, `MotionFinished` sent.
    Cycles,
    /// SIGINT or SIGTERM; the motion brought to rest, `MotionFinished` sent.
    Signal,
    /// SIGINT or SIGTERM during the move to the start pose: brought to rest there, no episode.
    SignalBeforeEpisode,
    /// The robot aborted the motion with these reflexes (libfranka's error names).
    Reflex(String),
}

impl FciEnd {
    /// The name the summary prints.
    pub fn name(&self) -> String {
        match self {
            FciEnd::Running => "running".into(),
            FciEnd::DryRun => "dry-run".into(),
            FciEnd::Cycles => "cycles".into(),
            FciEnd::Signal => "signal".into(),
            FciEnd::SignalBeforeEpisode => "signal-before-episode".into(),
            FciEnd::Reflex(names) => format!("reflex: {names}"),
        }
    }
}

/// What an FCI run measured.
#[derive(Default)]
pub struct FciSummary {
    /// The arm the robot reported.
    pub arm: &'static str,
    /// Its FCI version.
    pub fci_version: u16,
    /// The joints when connected, rad.
    pub connected_q: [f64; JOINTS],
    /// Cycles of the move to the start pose.
    pub start_cycles: u64,
    /// Episode callbacks (robot cycles of the episode).
    pub cycles: u64,
    /// Robot time the episode spanned, ms (the robot's clock).
    pub robot_ms: u64,
    /// Compute time per episode callback, ns.
    pub compute: Histogram,
    /// The robot's `control_command_success_rate`: the lowest seen in the episode once its
    /// 100-cycle window is full...
    pub success_rate_min: f64,
    /// ... and the last.
    pub success_rate_last: f64,
    /// Safe stops.
    pub safe_stops: u32,
    /// Stale cycles.
    pub stale: u64,
    /// Cage breaks.
    pub cage_breaks: u32,
    /// Times the object left the cage for good.
    pub objects_lost: u32,
    /// Cycles of the graceful end: the controller's ramp plus the servo's ramp to zero.
    pub ramp_cycles: u64,
    /// Commands the servo clipped to a joint or Cartesian limit.
    pub clipped: u64,
    /// The episode by the task's rule.
    pub outcome: Outcome,
    /// The last state the controller saw.
    pub last_state: Option<RobotState>,
    /// How the run ended.
    pub end: FciEnd,
}

/// Why an FCI run could not start or go on.
#[derive(Debug, thiserror::Error)]
pub enum FciError {
    /// The blob is not for the arm task.
    #[error("the blob is for {0}; only panda-upush runs on a Franka arm")]
    NotAnArmTask(TaskId),
    /// Connecting failed.
    #[error("connecting to the robot at {host}: {source}")]
    Connect {
        /// The address.
        host: String,
        /// The client's error.
        source: FrankaError,
    },
    /// The robot speaks another arm's FCI than `--arm`.
    #[error("the robot at {host} reports FCI v{version} ({reported}), but --arm {asked} was given")]
    ArmMismatch {
        /// The address.
        host: String,
        /// Its FCI version.
        version: u16,
        /// The arm of that version.
        reported: &'static str,
        /// `--arm`.
        asked: &'static str,
    },
    /// A joint is outside the arm's limits: the operator moves it back by hand first.
    #[error("joint {joint} is at {q:.4} rad, outside the {arm}'s limits [{min}, {max}]")]
    OutsideLimits {
        /// The arm.
        arm: &'static str,
        /// 1-based joint number.
        joint: usize,
        /// Its position.
        q: f64,
        /// Lower limit.
        min: f64,
        /// Upper limit.
        max: f64,
    },
    /// The start pose cannot be reached.
    #[error("the start pose ({x:.3}, {y:.3}) m is out of the {arm}'s reach")]
    Unreachable {
        /// The arm.
        arm: &'static str,
        /// x, m.
        x: f64,
        /// y, m.
        y: f64,
    },
    /// The perception service failed.
    #[error("perception service '{service}': {source}")]
    Perception {
        /// The service prefix.
        service: String,
        /// The port's error (boxed: it carries fixed-capacity strings).
        source: Box<PortError>,
    },
    /// No perception sample came.
    #[error(
        "no perception sample on '{service}' within {seconds} s (is motion capture, or `firmware-sim perceive`, publishing?)"
    )]
    NoPerception {
        /// The service prefix.
        service: String,
        /// The wait.
        seconds: f64,
    },
    /// Perception reports another shape than `--shape`.
    #[error("perception reports shape {reported}, but the run is for shape {asked}")]
    ShapeMismatch {
        /// Perception's.
        reported: u16,
        /// `--shape`'s.
        asked: u16,
    },
    /// A signal came while waiting for perception, before anything moved.
    #[error("interrupted while waiting for perception; nothing moved")]
    Interrupted,
    /// The robot refused a command or failed outside a motion.
    #[error("the robot: {0}")]
    Robot(FrankaError),
    /// The controller refused the blob.
    #[error("{0}")]
    Controller(String),
    /// Telemetry could not be published (reported once the arm is at rest).
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
}

/// The arm of an FCI version.
pub fn arm_of(version: FciVersion) -> &'static ArmSpec {
    match version {
        FciVersion::V5 => &PANDA,
        _ => &FR3,
    }
}

/// A minimum-jerk joint motion from `from` to `to`: zero speed and acceleration at both ends,
/// its duration chosen so that no joint exceeds [`START_SPEED`] or the arm's acceleration and jerk
/// limits (with a factor of two to spare).
#[derive(Clone, Copy, Debug)]
pub struct StartMotion {
    from: [f64; JOINTS],
    to: [f64; JOINTS],
    /// Duration, s.
    pub duration: f64,
}

impl StartMotion {
    /// The motion for `arm`.
    pub fn new(arm: &ArmSpec, from: [f64; JOINTS], to: [f64; JOINTS]) -> Self {
        // Peaks of the quintic s(t) = 10 t^3 - 15 t^4 + 6 t^5 over a distance d in time T:
        // speed 1.875 d / T, acceleration 5.774 d / T^2, jerk 60 d / T^3.
        let mut duration = 0.5f64;
        for i in 0..JOINTS {
            let d = (to[i] - from[i]).abs();
            duration = duration
                .max(1.875 * d / START_SPEED)
                .max((2.0 * 5.774 * d / arm.ddq_max[i]).sqrt())
                .max((2.0 * 60.0 * d / arm.dddq_max[i]).cbrt());
        }
        StartMotion { from, to, duration }
    }

    /// The joint velocities at time `t` s into the motion (zero before and after).
    pub fn velocity(&self, t: f64) -> [f64; JOINTS] {
        let s = (t / self.duration).clamp(0.0, 1.0);
        let ds = 30.0 * s * s * (1.0 - s) * (1.0 - s) / self.duration;
        core::array::from_fn(|i| (self.to[i] - self.from[i]) * ds)
    }
}

/// Brings commanded joint velocities to rest under an arm's joint acceleration and jerk limits
/// (libfranka's `limitRate` model, one joint at a time).
struct JointRamp {
    limits: [RateLimits; JOINTS],
    a: [f64; JOINTS],
}

impl JointRamp {
    /// A ramp for `arm`, starting from accelerations `a`.
    fn new(arm: &ArmSpec, a: [f64; JOINTS]) -> Self {
        JointRamp {
            limits: core::array::from_fn(|i| RateLimits {
                velocity: arm.dq_max[i],
                acceleration: arm.ddq_max[i],
                jerk: arm.dddq_max[i],
            }),
            a,
        }
    }

    /// One 1 ms step of `v` toward zero; whether it is at rest.
    fn step(&mut self, v: &mut [f64; JOINTS]) -> bool {
        let mut at_rest = true;
        for ((v, a), limits) in v.iter_mut().zip(&mut self.a).zip(&self.limits) {
            (*v, *a) = limits.limit(1e-3, 0.0, *v, *a);
            at_rest &= v.abs() < 1e-6 && a.abs() < 1e-3;
        }
        at_rest
    }
}

/// Connects, checks and (unless `--dry-run`) runs one episode of `blob` on the robot.
/// `count_allocations(true)` is called as each episode callback starts and `(false)` as it ends.
pub fn run(
    blob: &PolicyBlob,
    config: &FciConfig,
    summary: &mut FciSummary,
    count_allocations: &dyn Fn(bool),
) -> Result<(), FciError> {
    if blob.task() != TaskId::PandaUPush {
        return Err(FciError::NotAnArmTask(blob.task()));
    }
    let realtime = if config.enforce_realtime {
        RealtimeConfig::Enforce
    } else {
        RealtimeConfig::Ignore
    };
    let robot = Robot::new(&config.host, realtime).map_err(|source| FciError::Connect {
        host: config.host.clone(),
        source,
    })?;
    let version = robot.fci_version();
    let arm = arm_of(version);
    summary.arm = arm.name;
    summary.fci_version = version_number(version);
    if let Some(asked) = config.arm
        && asked.name != arm.name
    {
        return Err(FciError::ArmMismatch {
            host: config.host.clone(),
            version: summary.fci_version,
            reported: arm.name,
            asked: asked.name,
        });
    }
    let state = robot.read_once().map_err(FciError::Robot)?;
    summary.connected_q = state.q;
    for i in 0..JOINTS {
        if !(arm.q_min[i]..=arm.q_max[i]).contains(&state.q[i]) {
            return Err(FciError::OutsideLimits {
                arm: arm.name,
                joint: i + 1,
                q: state.q[i],
                min: arm.q_min[i],
                max: arm.q_max[i],
            });
        }
    }
    if config.dry_run {
        summary.end = FciEnd::DryRun;
        return Ok(());
    }

    let perception_error = |source| FciError::Perception {
        service: config.perception.clone(),
        source: Box::new(source),
    };
    let perception = FciPorts::open(&config.perception).map_err(perception_error)?;
    let (telemetry_out, publishing) = TelemetryThread::spawn(&config.service)?;
    let first = wait_for_perception(&perception, config)?;
    if first.shape != config.controller.shape.0 as u16 {
        return Err(FciError::ShapeMismatch {
            reported: first.shape,
            asked: config.controller.shape.0 as u16,
        });
    }
    let [x, y] = config.start;
    let start_q =
        arm::place(arm, state.q, x, y, U_TIP_HEIGHT, START_YAW).ok_or(FciError::Unreachable {
            arm: arm.name,
            x,
            y,
        })?;
    robot
        .set_collision_behavior(
            COLLISION_TORQUE,
            COLLISION_TORQUE,
            COLLISION_TORQUE,
            COLLISION_TORQUE,
            COLLISION_FORCE,
            COLLISION_FORCE,
            COLLISION_FORCE,
            COLLISION_FORCE,
        )
        .map_err(FciError::Robot)?;

    // The start pose: feed-forward joint velocities of a minimum-jerk motion, then rest.
    let motion = StartMotion::new(arm, state.q, start_q);
    let end_cycle = (motion.duration * 1000.0).ceil() as u64 + 1;
    let mut k = 0u64;
    // A signal during the approach brings it to rest under the joint limits and ends the run.
    let (mut last, mut ramp) = ([0.0; JOINTS], None::<JointRamp>);
    let started = robot.control_joint_velocities(
        |_, _| {
            k += 1;
            if ramp.is_none() && perception.stop_requested() {
                let v = motion.velocity(k as f64 * 1e-3);
                ramp = Some(JointRamp::new(
                    arm,
                    core::array::from_fn(|i| (v[i] - last[i]) / 1e-3),
                ));
            }
            let v = match &mut ramp {
                Some(r) => {
                    if r.step(&mut last) {
                        return motion_finished(JointVelocities::new([0.0; JOINTS]));
                    }
                    last
                }
                None => motion.velocity(k as f64 * 1e-3),
            };
            last = v;
            if k >= end_cycle {
                motion_finished(JointVelocities::new([0.0; JOINTS]))
            } else {
                JointVelocities::new(v)
            }
        },
        ControllerMode::JointImpedance,
        false,
        MAX_CUTOFF_FREQUENCY,
    );
    summary.start_cycles = k;
    if let Err(e) = started {
        return reflex_or_error(e, summary);
    }
    if ramp.is_some() {
        summary.end = FciEnd::SignalBeforeEpisode;
        return Ok(());
    }

    let start_state = robot.read_once().map_err(FciError::Robot)?;
    perception.update_connections().map_err(perception_error)?;
    let mut episode = Episode::new(
        blob,
        arm,
        config,
        &perception,
        telemetry_out,
        first,
        &start_state,
    )?;
    let result = robot.control_joint_velocities(
        |state, _| {
            count_allocations(true);
            let t = Instant::now();
            let out = episode.cycle(state, summary);
            summary.compute.record(t.elapsed().as_nanos() as u64);
            count_allocations(false);
            out
        },
        ControllerMode::JointImpedance,
        false,
        MAX_CUTOFF_FREQUENCY,
    );
    episode.finish(summary);
    let published = publishing.finish();
    match result {
        Ok(()) => {
            published?;
            Ok(())
        }
        Err(e) => reflex_or_error(e, summary),
    }
}

fn version_number(version: FciVersion) -> u16 {
    match version {
        FciVersion::V5 => 5,
        _ => 10,
    }
}

/// A motion's error: a reflex ends the run (named in the summary); anything else is an error.
fn reflex_or_error(e: FrankaError, summary: &mut FciSummary) -> Result<(), FciError> {
    match e {
        FrankaError::Control(c) => {
            let names = c.last_motion_errors.names();
            summary.end = FciEnd::Reflex(if names.is_empty() {
                c.message.lines().next().unwrap_or("").to_string()
            } else {
                names.join(", ")
            });
            Ok(())
        }
        other => Err(FciError::Robot(other)),
    }
}

fn wait_for_perception(perception: &FciPorts, config: &FciConfig) -> Result<Perception, FciError> {
    let deadline = Instant::now() + config.connect_timeout;
    loop {
        let newest = perception
            .newest_perception()
            .map_err(|source| FciError::Perception {
                service: config.perception.clone(),
                source: Box::new(source),
            })?;
        if let Some(p) = newest {
            return Ok(p);
        }
        if perception.stop_requested() {
            return Err(FciError::Interrupted);
        }
        if Instant::now() >= deadline {
            return Err(FciError::NoPerception {
                service: config.perception.clone(),
                seconds: config.connect_timeout.as_secs_f64(),
            });
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// One episode's state across callbacks.
struct Episode<'a> {
    controller: Controller<'a>,
    servo: Servo,
    perception: &'a FciPorts,
    seen: Perception,
    /// Robot time when the newest perception sample arrived, ms.
    seen_at_ms: u64,
    max_age_ms: u64,
    judged: Judged,
    cycles: Option<u64>,
    fault: Option<VelocityStep>,
    first_ms: u64,
    k: u64,
    /// The controller is done: the servo's joint velocities ramp to zero.
    stopping: Option<JointRamp>,
    telemetry_out: TelemetrySender,
    telemetry_seq: u64,
}

impl<'a> Episode<'a> {
    fn new(
        blob: &'a PolicyBlob,
        arm: &'static ArmSpec,
        config: &FciConfig,
        perception: &'a FciPorts,
        telemetry_out: TelemetrySender,
        first: Perception,
        start: &franka::RobotState,
    ) -> Result<Episode<'a>, FciError> {
        let controller = Controller::new(
            blob,
            ControllerConfig {
                arm: Some(arm),
                ..config.controller
            },
        )
        .map_err(|e| FciError::Controller(e.to_string()))?;
        let servo = Servo::new(arm, U_TIP_HEIGHT);
        let first_ms = start.time.as_millis();
        let mut s0 = RobotState::ZERO;
        join(&mut s0, &start.q, &start.dq, &first, 0, first_ms);
        s0.task = blob.task() as u16;
        let period = u64::from(blob.period_cycles.max(1));
        Ok(Episode {
            controller,
            servo,
            perception,
            seen: first,
            seen_at_ms: first_ms,
            max_age_ms: config.perception_max_age.as_millis() as u64,
            judged: Judged {
                judge: Judge::new(
                    blob.task(),
                    blob.morphology.clone(),
                    config.controller.shape,
                    u32::MAX,
                    &s0,
                ),
                first_seq: 1,
                period,
                next: 1 + period,
            },
            cycles: config.cycles,
            fault: config.fault,
            first_ms,
            k: 0,
            stopping: None,
            telemetry_out,
            telemetry_seq: 0,
        })
    }

    /// One 1 ms callback: the robot's state and the newest perception in, joint velocities out.
    fn cycle(&mut self, state: &franka::RobotState, summary: &mut FciSummary) -> JointVelocities {
        self.k += 1;
        let now_ms = state.time.as_millis();
        let rate = state.control_command_success_rate;
        summary.success_rate_last = rate;
        // The robot's rate is over its last 100 cycles: judged once the motion has had them.
        if self.k == SUCCESS_RATE_WINDOW + 1
            || (self.k > SUCCESS_RATE_WINDOW && rate < summary.success_rate_min)
        {
            summary.success_rate_min = rate;
        }
        if let Ok(Some(p)) = self.perception.newest_perception() {
            self.seen = p;
            self.seen_at_ms = now_ms;
        }
        let mut s = RobotState::ZERO;
        join(&mut s, &state.q, &state.dq, &self.seen, self.k, now_ms);
        s.task = TaskId::PandaUPush as u16;
        if now_ms.saturating_sub(self.seen_at_ms) > self.max_age_ms {
            s.flags |= state_flags::OBJECT_LOST;
            s.object_pose = [f64::NAN; 6];
            s.object_twist = [f64::NAN; 6];
        }
        let stop = self.perception.stop_requested() || self.cycles.is_some_and(|n| self.k >= n);
        if stop
            && matches!(
                self.controller.mode(),
                Mode::Running | Mode::Waiting | Mode::SafeStop
            )
        {
            if !matches!(summary.end, FciEnd::Signal | FciEnd::Cycles) {
                summary.end = if self.cycles.is_some_and(|n| self.k >= n) {
                    FciEnd::Cycles
                } else {
                    FciEnd::Signal
                };
            }
            self.controller.finish();
        }
        let mut dq = [0.0; JOINTS];
        if self.stopping.is_none() {
            let cmd = self.controller.step(Some(&s), s.stamp_ns);
            if self.k.is_multiple_of(TELEMETRY_EVERY) {
                self.telemetry_seq += 1;
                self.telemetry_out.send(crate::telemetry::message(
                    self.telemetry_seq,
                    now_ms.saturating_mul(CONTROL_PERIOD_NS),
                    &mut self.controller,
                    &cmd,
                    rate,
                    &summary.compute,
                ));
            }
            if cmd.flags & command_flags::FINISHING != 0 {
                summary.ramp_cycles += 1;
            }
            if cmd.flags & command_flags::EPISODE_DONE != 0 {
                self.stopping = Some(JointRamp::new(self.servo.arm, self.servo.ddq));
            } else if self.k == 1 {
                // A motion opens at the robot's standstill (its `dq_d`, zero after the start
                // motion): the robot differences every later command from this one as from rest,
                // so the servo's ramp starts on the next cycle.
            } else {
                let v = cmd.velocity;
                if self.servo.step(&state.q, 1e-3, [v[0], v[1], v[2]]) != 0 {
                    summary.clipped += 1;
                }
                dq = self.servo.dq;
            }
            self.judged.see(&s, &mut summary.outcome);
            summary.last_state = Some(s);
        }
        if let Some(ramp) = &mut self.stopping {
            // The servo's height and tilt hold keeps small joint speeds alive: ramp them to
            // zero under the joint limits, then finish at rest.
            summary.ramp_cycles += 1;
            let at_rest = ramp.step(&mut self.servo.dq);
            dq = self.servo.dq;
            if at_rest {
                summary.cycles = self.k;
                return motion_finished(JointVelocities::new([0.0; JOINTS]));
            }
        }
        if let Some(f) = self.fault
            && self.k >= f.at_cycle
            && f.joint < JOINTS
        {
            dq[f.joint] += f.step;
        }
        summary.cycles = self.k;
        summary.robot_ms = now_ms.saturating_sub(self.first_ms);
        JointVelocities::new(dq)
    }

    fn finish(&self, summary: &mut FciSummary) {
        let c = self.controller.counters();
        summary.safe_stops = c.safe_stops;
        summary.stale = c.stale;
        summary.cage_breaks = c.cage_breaks;
        summary.objects_lost = c.objects_lost;
    }
}

/// The episode's state: the arm's joints (and the tool pose and twist they give) with
/// perception's object and goal.
fn join(
    s: &mut RobotState,
    q: &[f64; JOINTS],
    dq: &[f64; JOINTS],
    seen: &Perception,
    seq: u64,
    now_ms: u64,
) {
    s.seq = seq;
    s.stamp_ns = now_ms.saturating_mul(CONTROL_PERIOD_NS);
    s.flags = seen.flags & state_flags::OBJECT_LOST;
    s.shape = seen.shape;
    s.joints = *q;
    s.joint_velocities = *dq;
    s.tool_pose = arm::tool_pose(&arm::forward(q));
    let t = arm::twist(q, dq);
    s.tool_twist = [t[0], t[1], t[2], t[3], t[4], t[5]];
    s.object_pose = seen.object_pose;
    s.object_twist = seen.object_twist;
    s.goal = seen.goal;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_start_motion_keeps_the_arms_limits_and_ends_where_asked_at_rest() {
        for arm in [&PANDA, &FR3] {
            let from = shared::task::franka::READY_POSE;
            let to = arm::place(arm, from, 0.45, 0.25, U_TIP_HEIGHT, START_YAW).expect("reach");
            let m = StartMotion::new(arm, from, to);
            let (mut q, mut last_v, mut last_a) = (from, [0.0; JOINTS], [0.0; JOINTS]);
            let steps = (m.duration * 1000.0).ceil() as usize + 1;
            for k in 1..=steps {
                let v = m.velocity(k as f64 * 1e-3);
                for i in 0..JOINTS {
                    let a = (v[i] - last_v[i]) / 1e-3;
                    let j = (a - last_a[i]) / 1e-3;
                    assert!(v[i].abs() <= START_SPEED + 1e-9, "{} v{i}", arm.name);
                    assert!(a.abs() <= arm.ddq_max[i], "{} a{i} {a}", arm.name);
                    assert!(j.abs() <= arm.dddq_max[i], "{} j{i} {j}", arm.name);
                    q[i] += v[i] * 1e-3;
                    last_a[i] = a;
                }
                last_v = v;
            }
            for i in 0..JOINTS {
                assert!(
                    (q[i] - to[i]).abs() < 1e-3,
                    "{} q{i} {} {}",
                    arm.name,
                    q[i],
                    to[i]
                );
                assert_eq!(last_v[i], 0.0);
            }
        }
    }

    #[test]
    fn the_joined_state_puts_the_tool_where_the_kinematics_say_and_copies_perception() {
        let q = shared::task::franka::READY_POSE;
        let dq = [0.1; JOINTS];
        let mut seen = Perception::ZERO;
        seen.object_pose = [0.5, 0.1, 0.03, 0.0, 0.0, 0.2];
        seen.goal = [0.4, -0.2, 0.0];
        seen.shape = 1;
        let mut s = RobotState::ZERO;
        join(&mut s, &q, &dq, &seen, 7, 1234);
        assert_eq!((s.seq, s.stamp_ns, s.shape), (7, 1_234_000_000, 1));
        assert_eq!(s.object_pose, seen.object_pose);
        assert_eq!(s.goal, seen.goal);
        let f = arm::forward(&q);
        assert_eq!(s.tool_pose[0], f.translation.vector.x);
        // The tool points up out of a flange pointing down: no roll or pitch left.
        assert!(
            s.tool_pose[3].abs() < 1e-9
                || (s.tool_pose[3].abs() - core::f64::consts::PI).abs() < 1e-9
        );
        assert!(s.tool_pose[4].abs() < 1e-9, "{:?}", s.tool_pose);
    }
}
