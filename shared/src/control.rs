//! The 1 ms control step as pure computation: what the runtime does every cycle between taking
//! the newest robot state and publishing a command (docs/realtime.md), with no I/O, no clock and no
//! allocation, so that `runtime` drives it over iceoryx2 and `codesign` runs the very same code
//! in-process.
//!
//! Each [`Controller::step`]:
//! 1. checks the newest state: finite, sequence advancing, not older than
//!    [`ControllerConfig::max_age_ns`] against the driver's estimate of the robot's clock now
//!    (the runtime maps its wall clock onto the robot's stamps in free-run, and takes the newest
//!    stamp in lock-step, where the robot's time is whatever the robot says), the blob's task, a
//!    known shape, joints inside their limits. Anything else is a stale cycle;
//! 2. builds the observation and computes the MEE (every cycle);
//! 3. runs the int8 policy every `period_cycles` cycles and holds its action in between;
//! 4. scales the action and limits each axis's velocity, acceleration and jerk (libfranka's
//!    `limitRate`), so the 1 kHz command stream is smooth;
//! 5. raises the cage-break event when the MEE falls from above 0 to 0 while the tool moves.
//!
//! Safe stop: after [`ControllerConfig::stale_limit`] stale cycles in a row, at once on a
//! non-finite value, or on request, the commanded velocities ramp to zero under the same limits
//! and stay there, flagged in every command. With [`ControllerConfig::resume`] the controller
//! runs again after [`ControllerConfig::resume_after`] fresh, sane cycles in a row; without, it
//! stays stopped.

use crate::blob::PolicyBlob;
use crate::mee::min_escape_energy;
use crate::task::franka::{ArmSpec, JOINTS};
use crate::task::joints::inside_limits;
use crate::task::observation::observe;
use crate::task::{CONTROL_PERIOD_NS, MAX_ACTION, MAX_OBSERVATION, ShapeId};
use crate::wire::{Command, RobotState, command_flags, telemetry_events};

/// At rest: every commanded velocity and acceleration within this fraction of its bound.
pub const REST: f64 = 1e-9;
/// The robot is still: its tool moves slower than this, m/s...
pub const STILL_LINEAR: f64 = 1e-3;
/// ... and turns slower than this, rad/s, and no joint moves faster than this (rad/s or m/s).
pub const STILL_ANGULAR: f64 = 1e-2;

/// Controller states (the `state` code of telemetry).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Mode {
    /// No fresh state seen yet: zero commands.
    Waiting = 0,
    /// Running the policy.
    Running = 1,
    /// Ramping to zero or holding zero after a safe stop.
    SafeStop = 2,
    /// Ending the episode on request ([`Controller::finish`]): ramping to rest within the
    /// limits; at rest the command carries [`command_flags::EPISODE_DONE`].
    Finishing = 3,
}

/// Why the controller went to safe stop (the last reason).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// Too many stale cycles in a row.
    Stale,
    /// A non-finite number in the state.
    NonFinite,
    /// Asked to.
    Requested,
}

/// Controller settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// The object's shape (part of the observation).
    pub shape: ShapeId,
    /// Stale cycles in a row that trigger a safe stop; 20 is Franka's reflex count.
    pub stale_limit: u32,
    /// Oldest acceptable state, ns of robot time (2 cycles).
    pub max_age_ns: u64,
    /// Resume after a safe stop when fresh, sane states return.
    pub resume: bool,
    /// Fresh, sane cycles in a row before resuming.
    pub resume_after: u32,
    /// Commanded speed (in units of the action scale) above which the tool counts as pushing for
    /// the cage-break event.
    pub pushing_threshold: f64,
    /// A graceful end waits this many cycles at most, once the command is at rest, for the
    /// measured motion to be still before it says `EPISODE_DONE` anyway.
    pub settle_cycles: u32,
    /// The object counts as lost (out of the cage for good) once its MEE, after being above 0,
    /// has stayed 0 for this long, ns of robot time.
    pub lost_after_ns: u64,
    /// The arm whose joint limits a sane state keeps (Panda-UPush on a real Franka: the one it
    /// reports); `None`, the task's own joint table (the simulated Panda's).
    pub arm: Option<&'static ArmSpec>,
}

impl ControllerConfig {
    /// The defaults of `docs/realtime.md` for a shape.
    pub fn new(shape: ShapeId) -> Self {
        ControllerConfig {
            shape,
            stale_limit: 20,
            max_age_ns: 2 * CONTROL_PERIOD_NS,
            resume: false,
            resume_after: 100,
            pushing_threshold: 0.05,
            settle_cycles: 2000,
            lost_after_ns: 1_000_000_000,
            arm: None,
        }
    }
}

/// Why a controller could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerError {
    /// The shape is not one of the blob's task's.
    UnknownShape {
        /// The index given.
        shape: u8,
    },
}

impl core::fmt::Display for ControllerError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ControllerError::UnknownShape { shape } => {
                write!(f, "shape {shape} is not a shape of the blob's task")
            }
        }
    }
}

impl core::error::Error for ControllerError {}

/// Counters since start.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Cycles stepped.
    pub cycles: u64,
    /// Stale cycles.
    pub stale: u64,
    /// Safe stops entered.
    pub safe_stops: u32,
    /// Policy evaluations.
    pub inferences: u64,
    /// Cage breaks seen.
    pub cage_breaks: u32,
    /// Times the object left the cage for good ([`telemetry_events::OBJECT_LOST`]).
    pub objects_lost: u32,
}

/// The control step. Borrows the blob (weights stay in the loaded bytes).
pub struct Controller<'b> {
    blob: &'b PolicyBlob<'b>,
    config: ControllerConfig,
    mode: Mode,
    last_seq: u64,
    stale_in_a_row: u32,
    fresh_in_a_row: u32,
    obs: [f32; MAX_OBSERVATION],
    action: [f32; MAX_ACTION],
    target: [f64; MAX_ACTION],
    v: [f64; MAX_ACTION],
    a: [f64; MAX_ACTION],
    mee: f64,
    events: u32,
    stop_reason: Option<StopReason>,
    counters: Counters,
    /// The last fresh state showed the robot still ([`STILL_LINEAR`], [`STILL_ANGULAR`]).
    still: bool,
    /// Cycles of the graceful end with the command at rest.
    settling: u32,
    /// The cage monitor: the object has been caged since the last loss...
    caged: bool,
    /// ... and has been free since this robot time, ns.
    free_since: Option<u64>,
}

impl<'b> Controller<'b> {
    /// A controller for `blob`, waiting for its first state.
    pub fn new(
        blob: &'b PolicyBlob<'b>,
        config: ControllerConfig,
    ) -> Result<Self, ControllerError> {
        if blob.task().spec().shape(config.shape).is_none() {
            return Err(ControllerError::UnknownShape {
                shape: config.shape.0,
            });
        }
        Ok(Controller {
            blob,
            config,
            mode: Mode::Waiting,
            last_seq: 0,
            stale_in_a_row: 0,
            fresh_in_a_row: 0,
            obs: [0.0; MAX_OBSERVATION],
            action: [0.0; MAX_ACTION],
            target: [0.0; MAX_ACTION],
            v: [0.0; MAX_ACTION],
            a: [0.0; MAX_ACTION],
            mee: 0.0,
            events: 0,
            stop_reason: None,
            counters: Counters::default(),
            still: false,
            settling: 0,
            caged: false,
            free_since: None,
        })
    }

    /// The current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The reason of the last safe stop.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.stop_reason
    }

    /// Counters since start.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// MEE of the last fresh state, J.
    pub fn min_escape_energy(&self) -> f64 {
        self.mee
    }

    /// The velocities of the last command, SI.
    pub fn velocity(&self) -> [f64; MAX_ACTION] {
        self.v
    }

    /// Records that the driver's cycle overran its period (its compute took longer than the
    /// control period): raises [`telemetry_events::DEADLINE_MISS`]. The controller has no
    /// clock, so the driver measures and tells it.
    pub fn record_deadline_miss(&mut self) {
        self.events |= telemetry_events::DEADLINE_MISS;
    }

    /// Takes the [`telemetry_events`] raised since the last call.
    pub fn take_events(&mut self) -> u32 {
        core::mem::take(&mut self.events)
    }

    /// Asks for a safe stop (an operator's stop button).
    pub fn request_stop(&mut self) {
        self.enter_safe_stop(StopReason::Requested);
    }

    /// Ends the episode gracefully: from the next cycle on the policy no longer runs and the
    /// commanded motion ramps to rest within the task's acceleration and jerk limits, then holds
    /// zero until the measured motion is still (or for `settle_cycles` at most); the first such
    /// command (and every one after it) carries [`command_flags::EPISODE_DONE`]. Not a safe
    /// stop: it is not counted as one, and a stale state during the ramp does not turn it into
    /// one (the ramp is the same).
    pub fn finish(&mut self) {
        self.mode = Mode::Finishing;
        self.target = [0.0; MAX_ACTION];
    }

    /// Whether the episode has ended after [`Controller::finish`]: the last command carried
    /// [`command_flags::EPISODE_DONE`].
    pub fn finished(&self) -> bool {
        self.mode == Mode::Finishing
            && self.at_rest()
            && (self.still || self.settling >= self.config.settle_cycles)
    }

    /// Every commanded velocity and acceleration is zero to within [`REST`].
    fn at_rest(&self) -> bool {
        let spec = self.blob.task().spec();
        spec.actions.iter().enumerate().all(|(k, a)| {
            libm::fabs(self.v[k]) <= REST * a.limits.velocity
                && libm::fabs(self.a[k]) <= REST * a.limits.acceleration
        })
    }

    fn enter_safe_stop(&mut self, reason: StopReason) {
        if self.mode == Mode::Finishing {
            // Ending already: the ramp to rest is the same, and it still ends the episode.
            return;
        }
        if self.mode != Mode::SafeStop {
            self.counters.safe_stops += 1;
        }
        self.mode = Mode::SafeStop;
        self.stop_reason = Some(reason);
        self.target = [0.0; MAX_ACTION];
        self.fresh_in_a_row = 0;
    }

    /// Whether `state` may be used at robot time `now_ns`: fresh and sane (non-finite values are
    /// handled before).
    fn sane(&self, s: &RobotState, now_ns: u64) -> bool {
        let spec = self.blob.task().spec();
        s.seq > self.last_seq
            && now_ns.saturating_sub(s.stamp_ns) <= self.config.max_age_ns
            && s.task == self.blob.task() as u16
            && s.shape == self.config.shape.0 as u16
            && match self.config.arm {
                None => inside_limits(spec.joints, &s.joints),
                Some(arm) => {
                    (0..JOINTS).all(|i| (arm.q_min[i]..=arm.q_max[i]).contains(&s.joints[i]))
                }
            }
    }

    /// One 1 ms cycle. `state` is the newest state received since the last cycle, if any;
    /// `now_ns` the driver's estimate of the robot's clock at this cycle.
    pub fn step(&mut self, state: Option<&RobotState>, now_ns: u64) -> Command {
        self.counters.cycles += 1;
        let task = self.blob.task();
        let inferences = self.counters.inferences;
        let fresh = match state {
            Some(s) if !s.is_finite() => {
                self.events |= telemetry_events::NON_FINITE_STATE;
                self.enter_safe_stop(StopReason::NonFinite);
                // The state is unusable but new: the safe-stop command answers it, so a
                // lock-step robot waiting for the answer to this state gets one.
                if s.seq > self.last_seq {
                    self.last_seq = s.seq;
                }
                None
            }
            Some(s) if self.sane(s, now_ns) => Some(s),
            _ => None,
        };
        match fresh {
            None => {
                self.counters.stale += 1;
                self.stale_in_a_row += 1;
                self.fresh_in_a_row = 0;
                self.events |= telemetry_events::STALE_STATE;
                if self.mode == Mode::Running && self.stale_in_a_row >= self.config.stale_limit {
                    self.enter_safe_stop(StopReason::Stale);
                }
            }
            Some(s) => {
                self.last_seq = s.seq;
                self.stale_in_a_row = 0;
                self.fresh_in_a_row += 1;
                match self.mode {
                    Mode::Waiting => self.mode = Mode::Running,
                    Mode::SafeStop
                        if self.config.resume
                            && self.fresh_in_a_row >= self.config.resume_after =>
                    {
                        self.mode = Mode::Running;
                    }
                    _ => {}
                }
                let shape = self.config.shape;
                let mee = min_escape_energy(&self.blob.morphology, shape, s);
                let pushing = self
                    .v
                    .iter()
                    .zip(task.spec().actions)
                    .any(|(v, a)| libm::fabs(*v) > self.config.pushing_threshold * a.scale);
                if self.mee > 0.0 && mee == 0.0 && pushing {
                    self.events |= telemetry_events::CAGE_BREAK;
                    self.counters.cage_breaks += 1;
                }
                self.mee = mee;
                self.watch_cage(mee, s.stamp_ns);
                self.still = still(s);
                if self.mode == Mode::Running {
                    let period = self.blob.period_cycles as u64;
                    // The first running cycle infers at once; then every `period` cycles.
                    if self.counters.inferences == 0 || self.counters.cycles.is_multiple_of(period)
                    {
                        self.infer(s);
                    }
                }
            }
        }
        self.limit();
        if self.mode == Mode::Finishing && self.at_rest() {
            self.settling = self.settling.saturating_add(1);
        }
        let mut flags = 0;
        if self.mode == Mode::SafeStop {
            flags |= command_flags::SAFE_STOP;
        } else if self.mode == Mode::Running && self.counters.inferences == inferences {
            flags |= command_flags::HELD;
        } else if self.finished() {
            // At rest to within REST of the bounds: the last step to exactly zero is within
            // every limit.
            self.v = [0.0; MAX_ACTION];
            self.a = [0.0; MAX_ACTION];
            flags |= command_flags::EPISODE_DONE;
        } else if self.mode == Mode::Finishing {
            flags |= command_flags::FINISHING;
        }
        let mut velocity = [0.0; MAX_ACTION];
        velocity.copy_from_slice(&self.v);
        Command {
            seq: self.last_seq,
            stamp_ns: now_ns,
            flags,
            task: task as u16,
            reserved: 0,
            velocity,
        }
    }

    /// The cage monitor's loss rule: after the object has been caged, an MEE of 0 for
    /// `lost_after_ns` of robot time raises [`telemetry_events::OBJECT_LOST`] once; caging it
    /// again re-arms the rule.
    fn watch_cage(&mut self, mee: f64, stamp_ns: u64) {
        if mee > 0.0 {
            self.caged = true;
            self.free_since = None;
        } else if self.caged {
            let since = *self.free_since.get_or_insert(stamp_ns);
            if stamp_ns.saturating_sub(since) >= self.config.lost_after_ns {
                self.events |= telemetry_events::OBJECT_LOST;
                self.counters.objects_lost += 1;
                self.caged = false;
                self.free_since = None;
            }
        }
    }

    /// Cycles the graceful end has held a zero command waiting for the robot to be still.
    pub fn settling_cycles(&self) -> u32 {
        self.settling
    }

    fn infer(&mut self, s: &RobotState) {
        let spec = self.blob.task().spec();
        let Ok(n) = observe(&self.blob.morphology, self.config.shape, s, &mut self.obs) else {
            return;
        };
        if self
            .blob
            .network
            .infer(&self.obs[..n], &mut self.action)
            .is_err()
        {
            return;
        }
        self.counters.inferences += 1;
        let acts = spec.actions.len();
        for k in 0..acts {
            let a = self.action[k];
            let a = if a.is_nan() {
                0.0
            } else {
                a.clamp(-1.0, 1.0) as f64
            };
            self.target[k] = a * self.blob.action_scale[k] as f64;
        }
    }

    fn limit(&mut self) {
        let dt = CONTROL_PERIOD_NS as f64 * 1e-9;
        let spec = self.blob.task().spec();
        for (k, a) in spec.actions.iter().enumerate() {
            let target = if self.mode == Mode::Running {
                self.target[k]
            } else {
                0.0
            };
            let (v, acc) = a.limits.limit(dt, target, self.v[k], self.a[k]);
            self.v[k] = v;
            self.a[k] = acc;
        }
    }
}

/// Whether `s` shows the robot still: tool speed and turn rate, and every joint's speed, below
/// [`STILL_LINEAR`] and [`STILL_ANGULAR`].
fn still(s: &RobotState) -> bool {
    let norm = |v: &[f64]| libm::sqrt(v.iter().map(|x| x * x).sum::<f64>());
    norm(&s.tool_twist[..3]) <= STILL_LINEAR
        && norm(&s.tool_twist[3..]) <= STILL_ANGULAR
        && s.joint_velocities
            .iter()
            .all(|v| libm::fabs(*v) <= STILL_ANGULAR)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::TaskId;
    use crate::testkit::{RawPolicy, Rng};

    fn state(task: TaskId, seq: u64) -> RobotState {
        let mut s = RobotState::ZERO;
        s.seq = seq;
        s.stamp_ns = (seq - 1) * CONTROL_PERIOD_NS;
        s.task = task as u16;
        match task {
            TaskId::PandaUPush => s.joints = crate::task::franka::READY_POSE,
            TaskId::VPush => {
                s.tool_pose[0] = 1.0;
                s.tool_pose[1] = 2.5;
                s.joints[..2].copy_from_slice(&[1.0, 2.5]);
            }
            TaskId::Scoop => s.joints[..4].copy_from_slice(&[0.05, 0.0, 0.05, 0.0]),
            TaskId::Catch => {}
        }
        s
    }

    /// The robot's clock when state `seq` is new.
    fn now(seq: u64) -> u64 {
        (seq - 1) * CONTROL_PERIOD_NS
    }

    fn policy(task: TaskId) -> RawPolicy {
        RawPolicy::random(task, &[16, 16], &mut Rng(3))
    }

    #[test]
    fn runs_the_policy_every_period_and_echoes_the_sequence() {
        for task in TaskId::ALL {
            let p = policy(task);
            let blob = p.blob();
            let mut c = Controller::new(&blob, ControllerConfig::new(ShapeId(0))).unwrap();
            let mut held = 0;
            for seq in 1..=1000 {
                let before = c.counters().inferences;
                let cmd = c.step(Some(&state(task, seq)), now(seq));
                assert_eq!(cmd.seq, seq);
                assert!(cmd.velocity.iter().all(|v| v.is_finite()));
                assert_eq!(cmd.flags & command_flags::SAFE_STOP, 0);
                // HELD exactly on the cycles whose action is the last one, not a new inference.
                let inferred = c.counters().inferences > before;
                assert_eq!(
                    cmd.flags & command_flags::HELD != 0,
                    !inferred,
                    "{task} {seq}"
                );
                held += u64::from(!inferred);
            }
            assert_eq!(c.mode(), Mode::Running);
            let period = blob.period_cycles as u64;
            assert_eq!(c.counters().inferences, 1 + 1000 / period, "{task}");
            assert_eq!(held, 1000 - c.counters().inferences, "{task}");
        }
    }

    #[test]
    fn finishing_ramps_to_rest_within_the_limits_then_says_episode_done() {
        let dt = CONTROL_PERIOD_NS as f64 * 1e-9;
        for task in TaskId::ALL {
            let spec = task.spec();
            let p = policy(task);
            let blob = p.blob();
            let mut c = Controller::new(&blob, ControllerConfig::new(ShapeId(0))).unwrap();
            let mut seq = 1;
            // Run until the tool moves at a tenth of some bound or more.
            let moving = |c: &Controller<'_>| {
                spec.actions
                    .iter()
                    .zip(c.velocity())
                    .any(|(a, v)| v.abs() >= 0.1 * a.limits.velocity)
            };
            let mut before = c.velocity();
            while !moving(&c) {
                before = c.velocity();
                c.step(Some(&state(task, seq)), now(seq));
                seq += 1;
                assert!(seq < 5000, "{task}: the random policy never moves");
            }
            let inferences = c.counters().inferences;
            // The longest ramp the limits allow: decelerate from the velocity bound, with the
            // jerk-limited build-up and release of the deceleration, twice over for settling.
            let bound = spec
                .actions
                .iter()
                .map(|a| {
                    let l = a.limits;
                    2.0 * (l.velocity / l.acceleration + 2.0 * l.acceleration / l.jerk) / dt
                })
                .fold(0.0, f64::max) as u64
                + 10;
            c.finish();
            let mut v = c.velocity();
            let mut acc = [0.0; MAX_ACTION];
            for j in 0..MAX_ACTION {
                acc[j] = (v[j] - before[j]) / dt;
            }
            let mut done_at = None;
            for k in 0..bound + 100 {
                // A stale cycle now and then: the ramp goes on, no safe stop.
                let cmd = if k % 7 == 3 {
                    c.step(None, now(seq))
                } else {
                    let cmd = c.step(Some(&state(task, seq)), now(seq));
                    seq += 1;
                    cmd
                };
                assert_eq!(cmd.flags & command_flags::SAFE_STOP, 0, "{task} {k}");
                for (j, a) in spec.actions.iter().enumerate() {
                    let l = a.limits;
                    let new_acc = (cmd.velocity[j] - v[j]) / dt;
                    assert!(new_acc.abs() <= l.acceleration * (1.0 + 1e-9), "{task} {k}");
                    assert!(
                        (new_acc - acc[j]).abs() / dt <= l.jerk * (1.0 + 1e-6),
                        "{task} {k}: jerk {}",
                        (new_acc - acc[j]) / dt
                    );
                    acc[j] = new_acc;
                }
                v = cmd.velocity;
                let done = cmd.flags & command_flags::EPISODE_DONE != 0;
                if done {
                    assert!(cmd.velocity.iter().all(|v| *v == 0.0), "{task}");
                    done_at.get_or_insert(k);
                } else {
                    assert!(done_at.is_none(), "{task}: EPISODE_DONE then motion at {k}");
                    assert_ne!(cmd.flags & command_flags::FINISHING, 0, "{task} {k}");
                }
            }
            let done_at = done_at.expect("the ramp ends");
            assert!(done_at <= bound, "{task}: {done_at} cycles > {bound}");
            assert!(c.finished(), "{task}");
            assert_eq!(c.mode(), Mode::Finishing);
            assert_eq!(c.counters().safe_stops, 0, "{task}");
            assert_eq!(
                c.counters().inferences,
                inferences,
                "{task}: the policy ran"
            );
        }
    }

    #[test]
    fn episode_done_waits_for_the_robot_to_be_still_or_the_settle_limit() {
        let task = TaskId::PandaUPush;
        let p = policy(task);
        let blob = p.blob();
        for settle_cycles in [2000, 30] {
            let mut config = ControllerConfig::new(ShapeId(0));
            config.settle_cycles = settle_cycles;
            let mut c = Controller::new(&blob, config).unwrap();
            let mut seq = 1;
            for _ in 0..200 {
                c.step(Some(&state(task, seq)), now(seq));
                seq += 1;
            }
            c.finish();
            // The arm lags its command: it still moves at 5 mm/s.
            let mut done_at = None;
            for k in 0..300 {
                let mut s = state(task, seq);
                if k < 200 {
                    s.tool_twist[0] = 5e-3;
                }
                let cmd = c.step(Some(&s), now(seq));
                seq += 1;
                if cmd.flags & command_flags::EPISODE_DONE != 0 {
                    done_at.get_or_insert(k);
                }
            }
            let done_at = done_at.expect("the episode ends");
            if settle_cycles == 30 {
                // Given up waiting: 30 cycles after the command came to rest.
                assert!(done_at < 200, "{done_at}");
                assert_eq!(c.settling_cycles() as usize, 30 + (300 - done_at) - 1);
            } else {
                // The first still state.
                assert_eq!(done_at, 200);
            }
        }
    }

    /// VPush state `seq` with the object `ahead` m straight in front of the V's apex.
    fn ahead_of_the_v(seq: u64, ahead: f64) -> RobotState {
        let mut s = state(TaskId::VPush, seq);
        s.object_pose[0] = s.tool_pose[0] + ahead;
        s.object_pose[1] = s.tool_pose[1];
        s
    }

    /// The first distance ahead of the apex (in 5 mm steps) where the V of `m` cages the
    /// object: just inside its mouth. 2 m ahead the object is free.
    fn caged_distance(m: &crate::task::Morphology) -> f64 {
        (1..200)
            .map(|k| k as f64 * 0.005)
            .find(|d| min_escape_energy(m, ShapeId(0), &ahead_of_the_v(1, *d)) > 0.0)
            .expect("a caged position ahead of the apex")
    }

    #[test]
    fn the_object_is_lost_after_a_second_out_of_the_cage_and_not_before() {
        let task = TaskId::VPush;
        let p = policy(task);
        let blob = p.blob();
        let mut c = Controller::new(&blob, ControllerConfig::new(ShapeId(0))).unwrap();
        let caged = caged_distance(&blob.morphology);
        assert_eq!(
            min_escape_energy(&blob.morphology, ShapeId(0), &ahead_of_the_v(1, 2.0)),
            0.0
        );
        let at = ahead_of_the_v;
        let mut seq = 1;
        let mut step = |c: &mut Controller<'_>, ahead: f64| {
            c.step(Some(&at(seq, ahead)), now(seq));
            seq += 1;
            c.take_events() & telemetry_events::OBJECT_LOST != 0
        };
        // Free from the start: never caged, never lost.
        assert!((0..1500).all(|_| !step(&mut c, 2.0)));
        for _ in 0..10 {
            assert!(!step(&mut c, caged));
        }
        // Out for 999 ms, back in: not lost.
        assert!((0..1000).all(|_| !step(&mut c, 2.0)));
        assert!(!step(&mut c, caged));
        // Out for good: lost exactly when 1 s of robot time has passed, and once.
        let mut lost = (0..3000usize).filter(|_| step(&mut c, 2.0));
        assert_eq!((lost.next(), lost.next()), (Some(1000), None));
        assert_eq!(c.counters().objects_lost, 1);
    }

    #[test]
    fn a_cage_break_is_the_mee_falling_to_zero_while_the_tool_is_commanded_to_move() {
        let task = TaskId::VPush;
        let p = policy(task);
        let blob = p.blob();
        let caged = caged_distance(&blob.morphology);
        let at = ahead_of_the_v;
        let pushing = |c: &Controller<'_>, threshold: f64| {
            c.velocity()
                .iter()
                .zip(task.spec().actions)
                .any(|(v, a)| v.abs() > threshold * a.scale)
        };
        let run = |config: ControllerConfig, stop_first: bool| {
            let mut c = Controller::new(&blob, config).unwrap();
            let mut seq = 1;
            let mut step = |c: &mut Controller<'_>, ahead: f64| {
                c.step(Some(&at(seq, ahead)), now(seq));
                seq += 1;
                c.take_events() & telemetry_events::CAGE_BREAK != 0
            };
            let mut breaks = std::vec::Vec::new();
            // Free from the start while moving: nothing was caged, nothing breaks.
            breaks.extend((0..300).map(|_| step(&mut c, 2.0)));
            breaks.extend((0..300).map(|_| step(&mut c, caged)));
            if stop_first {
                c.request_stop();
                breaks.extend((0..500).map(|_| step(&mut c, caged)));
                assert!(c.velocity().iter().all(|v| *v == 0.0));
            }
            let moving = pushing(&c, config.pushing_threshold);
            // Out of the cage, staying out, caged again and out again.
            breaks.extend((0..300).map(|_| step(&mut c, 2.0)));
            breaks.extend((0..300).map(|_| step(&mut c, caged)));
            breaks.extend((0..300).map(|_| step(&mut c, 2.0)));
            let at: std::vec::Vec<usize> = (0..breaks.len()).filter(|k| breaks[*k]).collect();
            assert_eq!(c.counters().cage_breaks as usize, at.len());
            (at, moving)
        };
        let config = ControllerConfig::new(ShapeId(0));
        // The random policy drives the tool well above the pushing threshold.
        let (at, moving) = run(config, false);
        assert!(moving, "the test's policy must command motion");
        assert_eq!(
            at,
            [600, 1200],
            "a break on the first free cycle after each cage"
        );
        // Brought to rest first, the same escapes are not breaks.
        let (at, moving) = run(config, true);
        assert!(!moving);
        assert_eq!(at, [] as [usize; 0]);
        // Nor are they below the pushing threshold: no command reaches twice the action scale.
        let lazy = ControllerConfig {
            pushing_threshold: 2.0,
            ..config
        };
        assert_eq!(run(lazy, false).0, [] as [usize; 0]);
    }

    #[test]
    fn a_deadline_miss_is_raised_once_per_telemetry_window() {
        let p = policy(TaskId::VPush);
        let blob = p.blob();
        let mut c = Controller::new(&blob, ControllerConfig::new(ShapeId(0))).unwrap();
        c.step(Some(&state(TaskId::VPush, 1)), now(1));
        assert_eq!(c.take_events() & telemetry_events::DEADLINE_MISS, 0);
        c.record_deadline_miss();
        assert_ne!(c.take_events() & telemetry_events::DEADLINE_MISS, 0);
        assert_eq!(c.take_events() & telemetry_events::DEADLINE_MISS, 0);
    }

    #[test]
    fn twenty_stale_cycles_stop_safely_and_resume_only_when_allowed() {
        for resume in [false, true] {
            let task = TaskId::PandaUPush;
            let p = policy(task);
            let blob = p.blob();
            let mut cfg = ControllerConfig::new(ShapeId(0));
            cfg.resume = resume;
            cfg.resume_after = 10;
            let mut c = Controller::new(&blob, cfg).unwrap();
            let mut seq = 1;
            for _ in 0..200 {
                c.step(Some(&state(task, seq)), now(seq));
                seq += 1;
            }
            // The tool was moving when the robot went quiet: a stop that ramps from rest would
            // show nothing about the ramp.
            let moving = c.velocity();
            let actions = task.spec().actions;
            assert!(
                moving
                    .iter()
                    .zip(actions)
                    .any(|(v, a)| v.abs() > 0.05 * a.scale),
                "the tool was not moving before the freeze: {moving:?}"
            );
            // The robot stops publishing: the same (old) state, then nothing.
            let old = state(task, seq - 1);
            let mut stopped_at = None;
            let mut prev = c.velocity();
            let mut prev_acc = [0.0; MAX_ACTION];
            let dt = CONTROL_PERIOD_NS as f64 * 1e-9;
            let mut t = now(seq);
            for k in 1..=400 {
                t += CONTROL_PERIOD_NS;
                let cmd = if k % 2 == 0 {
                    c.step(Some(&old), t)
                } else {
                    c.step(None, t)
                };
                assert!(cmd.velocity.iter().all(|v| v.is_finite()), "NaN command");
                if cmd.flags & command_flags::SAFE_STOP != 0 && stopped_at.is_none() {
                    stopped_at = Some(k);
                }
                // The ramp keeps the acceleration and the jerk limits (after the first cycle,
                // whose acceleration the running phase set).
                for (j, a) in actions.iter().enumerate() {
                    let acc = (cmd.velocity[j] - prev[j]) / dt;
                    let tol = 1e-6 * a.limits.acceleration;
                    assert!(acc.abs() <= a.limits.acceleration + tol, "{k} {j}: {acc}");
                    if k > 1 {
                        let jerk = (acc - prev_acc[j]) / dt;
                        assert!(
                            jerk.abs() <= a.limits.jerk * (1.0 + 1e-6) + tol / dt,
                            "{k} {j}: jerk {jerk} over {}",
                            a.limits.jerk
                        );
                    }
                    prev_acc[j] = acc;
                }
                prev = cmd.velocity;
            }
            assert_eq!(stopped_at, Some(20));
            assert_eq!(c.stop_reason(), Some(StopReason::Stale));
            assert!(
                c.velocity().iter().all(|v| *v == 0.0),
                "did not ramp to zero"
            );
            // Fresh states return (stamps continue from the robot's clock).
            for _ in 0..50 {
                t += CONTROL_PERIOD_NS;
                let mut s = state(task, seq);
                s.stamp_ns = t;
                c.step(Some(&s), t);
                seq += 1;
            }
            assert_eq!(c.mode() == Mode::Running, resume, "resume {resume}");
            assert_eq!(c.counters().safe_stops, 1);
        }
    }

    #[test]
    fn a_nan_in_the_state_stops_at_once() {
        let task = TaskId::VPush;
        let p = policy(task);
        let blob = p.blob();
        let mut c = Controller::new(&blob, ControllerConfig::new(ShapeId(0))).unwrap();
        c.step(Some(&state(task, 1)), now(1));
        let mut s = state(task, 2);
        s.object_twist[3] = f64::NAN;
        let cmd = c.step(Some(&s), now(2));
        assert_ne!(cmd.flags & command_flags::SAFE_STOP, 0);
        assert_eq!(c.stop_reason(), Some(StopReason::NonFinite));
        assert_ne!(c.take_events() & telemetry_events::NON_FINITE_STATE, 0);
        assert!(cmd.velocity.iter().all(|v| v.is_finite()));
        // The stop answers the unusable state (a lock-step robot waits for that answer); an
        // older non-finite state does not move the echo back.
        assert_eq!(cmd.seq, 2);
        let mut old = state(task, 1);
        old.object_pose[0] = f64::INFINITY;
        assert_eq!(c.step(Some(&old), now(3)).seq, 2);
    }

    #[test]
    fn old_repeated_wrong_task_and_out_of_limit_states_are_stale() {
        let task = TaskId::PandaUPush;
        let p = policy(task);
        let blob = p.blob();
        let mut c = Controller::new(&blob, ControllerConfig::new(ShapeId(0))).unwrap();
        for seq in 1..=10 {
            c.step(Some(&state(task, seq)), now(seq));
        }
        let stale_before = c.counters().stale;
        // Out of order (older sequence).
        c.step(Some(&state(task, 5)), now(11));
        // Repeated.
        c.step(Some(&state(task, 10)), now(11));
        // Too old on the robot's clock: sequence 11 but stamped as cycle 5.
        let mut s = state(task, 11);
        s.stamp_ns = 5 * CONTROL_PERIOD_NS;
        c.step(Some(&s), now(11));
        // Another task.
        let mut s = state(task, 12);
        s.task = TaskId::Scoop as u16;
        c.step(Some(&s), now(12));
        // A joint outside its limits.
        let mut s = state(task, 13);
        s.joints[3] = 0.5;
        c.step(Some(&s), now(13));
        assert_eq!(c.counters().stale - stale_before, 5);
        assert_eq!(c.mode(), Mode::Running);
        // And a good one is used again.
        assert_eq!(c.step(Some(&state(task, 14)), now(14)).seq, 14);
    }

    #[test]
    fn joint_limits_are_the_arms_the_config_names_or_else_the_tasks() {
        use crate::task::franka::{FR3, PANDA};
        let task = TaskId::PandaUPush;
        let p = policy(task);
        let blob = p.blob();
        // Joint 6 at 4.0 rad: beyond the Panda's 3.7525, inside the FR3's 4.5169; joint 6 at
        // 0.3 the other way round (the FR3's lower limit is 0.5445).
        for (q6, arm, sane) in [
            (4.0, None, false),
            (4.0, Some(&PANDA), false),
            (4.0, Some(&FR3), true),
            (0.3, None, true),
            (0.3, Some(&FR3), false),
        ] {
            let config = ControllerConfig {
                arm,
                ..ControllerConfig::new(ShapeId(0))
            };
            let mut c = Controller::new(&blob, config).unwrap();
            let mut s = state(task, 1);
            s.joints[5] = q6;
            c.step(Some(&s), now(1));
            assert_eq!(c.counters().stale == 0, sane, "q6 {q6}, arm {arm:?}");
        }
    }

    #[test]
    fn a_requested_stop_ramps_down_and_holds() {
        let task = TaskId::Catch;
        let p = policy(task);
        let blob = p.blob();
        let mut c = Controller::new(&blob, ControllerConfig::new(ShapeId(0))).unwrap();
        for seq in 1..=100 {
            c.step(Some(&state(task, seq)), now(seq));
        }
        c.request_stop();
        for seq in 101..=400 {
            let cmd = c.step(Some(&state(task, seq)), now(seq));
            assert_ne!(cmd.flags & command_flags::SAFE_STOP, 0);
        }
        assert_eq!(c.velocity()[0], 0.0);
        assert!(Controller::new(&blob, ControllerConfig::new(ShapeId(7))).is_err());
    }
}
