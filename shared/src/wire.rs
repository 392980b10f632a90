//! The messages exchanged between the runtime and the robot (or `firmware-sim`), as fixed-size
//! `#[repr(C)]` structs with no pointers, so that they can travel through iceoryx2 shared memory
//! unchanged (`ipc` feature) and be compared bit for bit in lock-step tests.
//!
//! Every message carries a sequence number and a timestamp in nanoseconds of the sender's clock.
//! A [`Command`] echoes the `seq` of the [`RobotState`] it answers.

#[cfg(feature = "ipc")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "ipc")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;

use crate::limits::MAX_ACTION;

/// How the two iceoryx2 publish-subscribe services of one robot are named and sized. Both sides
/// build them from these numbers, so `open_or_create` always finds what it expects.
pub mod service {
    /// The robot's states: `<name>/robot_state`, published by the robot.
    pub const STATE_SUFFIX: &str = "robot_state";
    /// The runtime's commands: `<name>/command`, published by the runtime.
    pub const COMMAND_SUFFIX: &str = "command";
    /// The runtime's telemetry: `<name>/telemetry`.
    pub const TELEMETRY_SUFFIX: &str = "telemetry";
    /// The object's pose and the goal, from perception (motion capture, or `firmware-sim
    /// perceive`), for a robot that reports only its own joints (FCI): `<name>/perception`.
    pub const PERCEPTION_SUFFIX: &str = "perception";
    /// Samples a subscriber buffers; the reader drains them and keeps the newest.
    pub const SUBSCRIBER_BUFFER: usize = 8;
    /// Samples a late subscriber receives on connecting (the newest state or command).
    pub const HISTORY: usize = 1;
    /// Default service name prefix.
    pub const DEFAULT_NAME: &str = "cagecoopt/robot";
}

/// Indices into a pose (`RobotState::tool_pose`, `object_pose`) and a twist: x, y, z, then
/// roll, pitch, yaw. Code reads poses through `RobotState`'s accessors or these names, never
/// bare numbers.
pub mod pose {
    /// x, m.
    pub const X: usize = 0;
    /// y, m.
    pub const Y: usize = 1;
    /// z, m.
    pub const Z: usize = 2;
    /// Roll (about x), rad.
    pub const ROLL: usize = 3;
    /// Pitch (about y), rad.
    pub const PITCH: usize = 4;
    /// Yaw (about z), rad.
    pub const YAW: usize = 5;
}

/// Bits of [`RobotState::flags`].
pub mod state_flags {
    /// The robot stopped itself: 20 consecutive commands were missing (Franka's
    /// `communication_constraints_violation`). Cleared when commands arrive again.
    pub const REFLEX_STOP: u32 = 1 << 0;
    /// The robot clipped the last command to a joint position or speed limit.
    pub const JOINT_LIMIT_CLIPPED: u32 = 1 << 1;
    /// The robot clipped the last command to a Cartesian velocity, acceleration or jerk limit.
    pub const CARTESIAN_LIMIT_CLIPPED: u32 = 1 << 2;
    /// The tool touches the object.
    pub const CONTACT: u32 = 1 << 3;
    /// The object pose is not currently tracked (motion capture lost it, or the simulator's
    /// `--nan-at` fault hides it): its fields are NaN.
    pub const OBJECT_LOST: u32 = 1 << 4;
    /// The robot ends the session with this state (its cycle budget is spent, or its operator
    /// stopped it): it has braked and steps no more. The runtime answers it with a zero
    /// [`super::command_flags::EPISODE_DONE`] command and ends; it is not a control cycle.
    pub const SESSION_END: u32 = 1 << 5;
}

/// Bits of [`Command::flags`].
pub mod command_flags {
    /// The runtime is in safe stop: the velocities ramp to zero and stay there.
    pub const SAFE_STOP: u32 = 1 << 0;
    /// The command holds the last action (the policy did not run this cycle).
    pub const HELD: u32 = 1 << 1;
    /// The episode is over: the runtime brought the motion to rest within the arm's limits and
    /// this zero command is its last (libfranka's `MotionFinished`). The robot holds still and
    /// ends the episode without a reflex.
    pub const EPISODE_DONE: u32 = 1 << 2;
    /// The runtime is ending the episode: the command ramps the motion to rest within the
    /// arm's limits (the policy no longer runs).
    pub const FINISHING: u32 = 1 << 3;
}

/// Bits of [`Telemetry::events`].
pub mod telemetry_events {
    /// The cage broke: MEE fell from above 0 to 0 while the tool was pushing or holding.
    pub const CAGE_BREAK: u32 = 1 << 0;
    /// A stale or insane state was seen since the last telemetry message.
    pub const STALE_STATE: u32 = 1 << 1;
    /// A non-finite value was seen in the state since the last telemetry message.
    pub const NON_FINITE_STATE: u32 = 1 << 2;
    /// A cycle's compute took longer than the control period since the last telemetry message
    /// (the driver measures it: `Controller::record_deadline_miss`).
    pub const DEADLINE_MISS: u32 = 1 << 3;
    /// The object left the cage for good: after being caged, its MEE stayed 0 for the
    /// controller's `lost_after_ns` of robot time (`shared::control`).
    pub const OBJECT_LOST: u32 = 1 << 4;
}

/// The robot's state, published every 1 ms (free-run) or after each command (lock-step).
///
/// What each field holds depends on the task (see [`crate::task::observation`]):
/// `joints` are the Panda's seven joints for Panda-UPush, the basket's x for Catch, the tool's
/// (x, y, yaw) for VPush and the gripper's (z, pitch, opening, flex) for Scoop.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
#[cfg_attr(feature = "ipc", type_name("cagecoopt::RobotState/1"))]
#[repr(C)]
pub struct RobotState {
    /// Sequence number, +1 per published state.
    pub seq: u64,
    /// Time of the sample on the robot's clock, ns.
    pub stamp_ns: u64,
    /// [`state_flags`] bits.
    pub flags: u32,
    /// [`crate::task::TaskId`] code of the scene.
    pub task: u16,
    /// [`crate::task::ShapeId`] of the object, as perception reports it.
    pub shape: u16,
    /// Tool (end-effector) pose: x, y, z (m), roll, pitch, yaw (rad).
    pub tool_pose: [f64; 6],
    /// Tool twist: vx, vy, vz (m/s), wx, wy, wz (rad/s).
    pub tool_twist: [f64; 6],
    /// Object pose: x, y, z (m), roll, pitch, yaw (rad).
    pub object_pose: [f64; 6],
    /// Object twist: vx, vy, vz (m/s), wx, wy, wz (rad/s).
    pub object_twist: [f64; 6],
    /// Goal position x, y, z (m), for the pushing tasks.
    pub goal: [f64; 3],
    /// Joint (or actuated degree-of-freedom) positions; unused entries are 0.
    pub joints: [f64; 7],
    /// Joint (or actuated degree-of-freedom) velocities; unused entries are 0.
    pub joint_velocities: [f64; 7],
}

impl RobotState {
    /// An all-zero state (sequence 0: "nothing received yet").
    pub const ZERO: RobotState = RobotState {
        seq: 0,
        stamp_ns: 0,
        flags: 0,
        task: 0,
        shape: 0,
        tool_pose: [0.0; 6],
        tool_twist: [0.0; 6],
        object_pose: [0.0; 6],
        object_twist: [0.0; 6],
        goal: [0.0; 3],
        joints: [0.0; 7],
        joint_velocities: [0.0; 7],
    };

    /// The object's position in the plane, (x, y), m (world units for Catch).
    pub fn object_xy(&self) -> [f64; 2] {
        [self.object_pose[pose::X], self.object_pose[pose::Y]]
    }

    /// The object's yaw (about z), rad.
    pub fn object_yaw(&self) -> f64 {
        self.object_pose[pose::YAW]
    }

    /// The object's height, m (Scoop's z).
    pub fn object_z(&self) -> f64 {
        self.object_pose[pose::Z]
    }

    /// The object's pitch (about y), rad (Scoop).
    pub fn object_pitch(&self) -> f64 {
        self.object_pose[pose::PITCH]
    }

    /// The tool's position in the plane, (x, y), m (world units for Catch).
    pub fn tool_xy(&self) -> [f64; 2] {
        [self.tool_pose[pose::X], self.tool_pose[pose::Y]]
    }

    /// The tool's yaw (about z), rad.
    pub fn tool_yaw(&self) -> f64 {
        self.tool_pose[pose::YAW]
    }

    /// The tool's height, m (Scoop's gripper z).
    pub fn tool_z(&self) -> f64 {
        self.tool_pose[pose::Z]
    }

    /// The tool's pitch (about y), rad (Scoop's wrist).
    pub fn tool_pitch(&self) -> f64 {
        self.tool_pose[pose::PITCH]
    }

    /// The goal's position in the plane, (x, y), m.
    pub fn goal_xy(&self) -> [f64; 2] {
        [self.goal[pose::X], self.goal[pose::Y]]
    }

    /// Whether every floating-point field is finite.
    pub fn is_finite(&self) -> bool {
        self.tool_pose
            .iter()
            .chain(&self.tool_twist)
            .chain(&self.object_pose)
            .chain(&self.object_twist)
            .chain(&self.goal)
            .chain(&self.joints)
            .chain(&self.joint_velocities)
            .all(|v| v.is_finite())
    }
}

/// What perception reports of the scene: the object's pose and twist and the goal, for a robot
/// that measures only itself (a Franka over FCI). The runtime joins it with the arm's state into
/// one [`RobotState`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
#[cfg_attr(feature = "ipc", type_name("cagecoopt::Perception/1"))]
#[repr(C)]
pub struct Perception {
    /// Sequence number, +1 per published sample.
    pub seq: u64,
    /// Time of the sample on perception's clock, ns.
    pub stamp_ns: u64,
    /// [`state_flags`] bits: [`state_flags::OBJECT_LOST`] when the object is not tracked.
    pub flags: u32,
    /// [`crate::task::ShapeId`] of the object.
    pub shape: u16,
    /// Padding, always 0.
    pub reserved: u16,
    /// Object pose: x, y, z (m), roll, pitch, yaw (rad), in the robot's base frame.
    pub object_pose: [f64; 6],
    /// Object twist: vx, vy, vz (m/s), wx, wy, wz (rad/s).
    pub object_twist: [f64; 6],
    /// Goal position x, y, z (m).
    pub goal: [f64; 3],
}

impl Perception {
    /// An all-zero sample (sequence 0: "nothing received yet").
    pub const ZERO: Perception = Perception {
        seq: 0,
        stamp_ns: 0,
        flags: 0,
        shape: 0,
        reserved: 0,
        object_pose: [0.0; 6],
        object_twist: [0.0; 6],
        goal: [0.0; 3],
    };
}

/// The runtime's command for one 1 ms cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
#[cfg_attr(feature = "ipc", type_name("cagecoopt::Command/1"))]
#[repr(C)]
pub struct Command {
    /// The `seq` of the state this command answers.
    pub seq: u64,
    /// Time the command was computed on the runtime's clock, ns.
    pub stamp_ns: u64,
    /// [`command_flags`] bits.
    pub flags: u32,
    /// [`crate::task::TaskId`] code the runtime's blob is for; the robot refuses another task.
    pub task: u16,
    /// Padding, always 0.
    pub reserved: u16,
    /// Commanded velocities in the task's action layout, SI units ([`crate::task::action`]).
    pub velocity: [f64; MAX_ACTION],
}

impl Command {
    /// A zero-velocity command.
    pub const ZERO: Command = Command {
        seq: 0,
        stamp_ns: 0,
        flags: 0,
        task: 0,
        reserved: 0,
        velocity: [0.0; MAX_ACTION],
    };
}

/// The runtime's telemetry, published every 100 cycles.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "ipc", derive(ZeroCopySend))]
#[cfg_attr(feature = "ipc", type_name("cagecoopt::Telemetry/1"))]
#[repr(C)]
pub struct Telemetry {
    /// Sequence number of this telemetry message.
    pub seq: u64,
    /// Runtime clock, ns.
    pub stamp_ns: u64,
    /// Control cycles run so far.
    pub cycles: u64,
    /// Controller state code (run, safe stop, ...), defined by the controller.
    pub state: u32,
    /// [`telemetry_events`] bits since the last message.
    pub events: u32,
    /// MEE of the last cycle, J.
    pub min_escape_energy: f64,
    /// Last action, SI units.
    pub action: [f64; MAX_ACTION],
    /// Stale cycles since start.
    pub stale_cycles: u64,
    /// Safe stops since start.
    pub safe_stops: u32,
    /// Fraction of the last 100 commands sent in time (libfranka's `control_command_success_rate`).
    pub command_success_rate: f32,
    /// Compute time per cycle, p50, ns.
    pub compute_p50_ns: u32,
    /// Compute time per cycle, p99, ns.
    pub compute_p99_ns: u32,
    /// Compute time per cycle, max, ns.
    pub compute_max_ns: u32,
    /// Padding, always 0.
    pub reserved: u32,
}

impl Telemetry {
    /// All zeros: no cycles, no events.
    pub const ZERO: Telemetry = Telemetry {
        seq: 0,
        stamp_ns: 0,
        cycles: 0,
        state: 0,
        events: 0,
        min_escape_energy: 0.0,
        action: [0.0; MAX_ACTION],
        stale_cycles: 0,
        safe_stops: 0,
        command_success_rate: 0.0,
        compute_p50_ns: 0,
        compute_p99_ns: 0,
        compute_max_ns: 0,
        reserved: 0,
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_have_fixed_sizes_without_hidden_padding() {
        // The sizes are part of the protocol: a change here is a protocol change (bump the
        // type names' versions).
        assert_eq!(
            core::mem::size_of::<RobotState>(),
            24 + 8 * (6 * 4 + 3 + 7 + 7)
        );
        assert_eq!(core::mem::size_of::<Command>(), 24 + 8 * MAX_ACTION);
        assert_eq!(core::mem::size_of::<Perception>(), 24 + 8 * (6 + 6 + 3));
        assert_eq!(
            core::mem::size_of::<Telemetry>(),
            32 + 8 + 8 * MAX_ACTION + 8 + 24
        );
    }

    #[test]
    fn non_finite_values_are_seen_in_every_field() {
        assert!(RobotState::ZERO.is_finite());
        // Every entry of every floating-point array, with NaN and with both infinities.
        type Field = fn(&mut RobotState) -> &mut [f64];
        let fields: [(&str, Field); 7] = [
            ("tool_pose", |s| &mut s.tool_pose),
            ("tool_twist", |s| &mut s.tool_twist),
            ("object_pose", |s| &mut s.object_pose),
            ("object_twist", |s| &mut s.object_twist),
            ("goal", |s| &mut s.goal),
            ("joints", |s| &mut s.joints),
            ("joint_velocities", |s| &mut s.joint_velocities),
        ];
        for (name, field) in fields {
            let mut zero = RobotState::ZERO;
            let len = field(&mut zero).len();
            for i in 0..len {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut s = RobotState::ZERO;
                    field(&mut s)[i] = bad;
                    assert!(!s.is_finite(), "{name}[{i}] = {bad}");
                }
            }
        }
    }
}
