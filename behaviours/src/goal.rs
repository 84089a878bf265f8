//! What the leaves read (the [`Snapshot`]) and write (the [`TaskGoal`]).
//!
//! The goal is sticky: a leaf overwrites only the resources its manifest names, and the runtime
//! evaluates it at the control rate (trajectories and ramps are functions of time, so a 100 Hz tree
//! gives a smooth 1 kHz reference).

use mocaman_control::QuinticPose;
use mocaman_human::Gesture;
use mocaman_robot::Se3;
use mocaman_safety::{EndReason, Mode, Priority, Request};

/// The world as the leaves see it at a tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snapshot {
    /// Measured EE pose `world_from_ee`.
    pub world_from_ee: Se3,
    /// The gesture recognised since the previous tick, if any (an edge event).
    pub gesture: Option<Gesture>,
    /// The clamp switch (the supervisor's debounced reading; true = closed).
    pub clamp_closed: bool,
    /// The supervisor's mode after the latest control step.
    pub mode: Mode,
    /// Why conjoined mode last ended, if it has.
    pub conjoined_end: Option<EndReason>,
    /// SoftHand closure, 0 (open) to 1 (closed).
    pub hand_closure: f64,
    /// The Cartesian stiffness along the world z axis in effect in the controller (N/m): where a
    /// stiffness ramp of the task starts.
    pub stiffness_z_n_per_m: f64,
}

/// Hand closure at or above which the hand counts as closed (and at or below one minus which it
/// counts as open): Grasp's and Release's thresholds, and their contracts' facts.
pub const HAND_CLOSED: f64 = 0.95;

impl Snapshot {
    /// The hand reports closed.
    pub fn hand_closed(&self) -> bool {
        self.hand_closure >= HAND_CLOSED
    }
    /// The hand reports open.
    pub fn hand_open(&self) -> bool {
        self.hand_closure <= 1.0 - HAND_CLOSED
    }
    /// A robot at rest at `world_from_ee`, autonomous, clamp open, hand open, K_z
    /// `stiffness_z_n_per_m` in effect.
    pub fn at_rest(world_from_ee: Se3, stiffness_z_n_per_m: f64) -> Self {
        Self {
            world_from_ee,
            gesture: None,
            clamp_closed: false,
            mode: Mode::Autonomous,
            conjoined_end: None,
            hand_closure: 0.0,
            stiffness_z_n_per_m,
        }
    }
}

/// Which mode the task asks the supervisor for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ModeRequest {
    /// Stay still.
    Hold,
    /// Autonomous motion; `uses_human_pose` makes the supervisor watch the motion capture.
    Autonomous {
        /// The motion follows the human's pose (the approach).
        uses_human_pose: bool,
    },
    /// Conjoined, with the goal's priority.
    Conjoined,
}

/// The EE motion the task wants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MotionGoal {
    /// Hold this pose.
    Hold(Se3),
    /// Follow this trajectory.
    Trajectory(QuinticPose),
    /// Follow the admittance interface (conjoined).
    Follow,
}

/// The task's ramp of a gain: the controller's gains own it (`mocaman_control::Ramp`).
pub use mocaman_control::Ramp;

/// The hand command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum HandCommand {
    /// Open.
    Open,
    /// Close.
    Close,
}

/// What the tree asks of the robot (the supervisor filters it, the controller executes it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskGoal {
    /// Mode request (resource `mode`).
    pub mode: ModeRequest,
    /// Priority in conjoined mode (resource `priority`).
    pub priority: Priority,
    /// EE motion (resource `reference`).
    pub motion: MotionGoal,
    /// Cartesian stiffness along the world z axis (N/m) (resource `stiffness`), as a function of
    /// time evaluated at the control rate; `None`: the controller's preset. The controller's gains
    /// follow it within their rate limit (a ramp of the task is followed exactly).
    pub stiffness_z_n_per_m: Option<Ramp>,
    /// The hand (resource `hand`).
    pub hand: HandCommand,
    /// Tare the FT sensor before conjoined mode starts (a one-shot the runtime clears).
    pub tare_ft: bool,
}

impl TaskGoal {
    /// Hold at `world_from_ee`, hand open, the presets' stiffness.
    pub fn initial(world_from_ee: Se3) -> Self {
        Self {
            mode: ModeRequest::Hold,
            priority: Priority::Arm,
            motion: MotionGoal::Hold(world_from_ee),
            stiffness_z_n_per_m: None,
            hand: HandCommand::Open,
            tare_ft: false,
        }
    }
    /// The supervisor request this goal makes.
    pub fn request(&self) -> Request {
        match self.mode {
            ModeRequest::Hold => Request::Hold,
            ModeRequest::Autonomous { uses_human_pose } => Request::Autonomous { uses_human_pose },
            ModeRequest::Conjoined => Request::Conjoined(self.priority),
        }
    }
}

/// What a leaf gets on each call: the snapshot to read and the goal to write.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ctx {
    /// The world.
    pub snapshot: Snapshot,
    /// The task's goal.
    pub goal: TaskGoal,
}
