//! The record of one control cycle ([`Tick`]) that both backends hand to the recording (and the
//! simulator to its plots): the software's part from [`Tick::from_software`], the world's ground
//! truth filled in by the simulator.

use crate::software::{Acted, Measurements, Sensed};
use mocaman_robot::Se3;
use mocaman_safety::{Mode, SupervisorParams, SupervisorState, Verdict};
use mocaman_tree::Status;

/// What one 1 ms step produced (for the recording and the plots).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tick {
    /// Time (ns).
    pub now_ns: u64,
    /// Measured joint positions and velocities.
    pub q: [f64; 10],
    /// See above.
    pub qd: [f64; 10],
    /// The commanded arm torque (N m) and base twist (body frame).
    pub arm_torque_nm: [f64; 7],
    /// See above.
    pub base_twist: [f64; 3],
    /// Measured EE pose and the reference the controller was given.
    pub world_from_ee: Se3,
    /// See above.
    pub world_from_ee_desired: Se3,
    /// The EE in the arm-base frame, measured and desired.
    pub arm_base_from_ee: Se3,
    /// See above.
    pub arm_base_from_ee_desired: Se3,
    /// The raw FT reading (sensor frame), the compensated interaction force (N) and moment at the
    /// sensor (N m) in world axes.
    pub ft_raw: [f64; 6],
    /// See above.
    pub force_world: [f64; 3],
    /// See above.
    pub moment_world: [f64; 3],
    /// The worker's wrist (ground truth) and the force the worker applies (ground truth, N).
    pub world_from_wrist: Se3,
    /// See above.
    pub human_force_world: [f64; 3],
    /// The supervisor's verdict.
    pub verdict: Verdict,
    /// The supervisor's mode before this step.
    pub mode_before: Mode,
    /// The clamp's switch as the sensors report it (true = closed).
    pub switch_closed: bool,
    /// The interaction wrench the supervisor read is over the clamp capacity.
    pub force_over: bool,
    /// The tree's status after this step.
    pub tree_status: Status,
    /// The index of the root child running (the phase), if any.
    pub phase: Option<usize>,
    /// The deepest running leaf (node id), if any.
    pub active_leaf: Option<u16>,
    /// A gesture event decoded this step (an onset of a gesture other than `rest`).
    pub gesture: Option<mocaman_human::Gesture>,
    /// The controller's gains in effect: K (N/m x3, N m/rad x3), W and the correction weights.
    pub gains: mocaman_control::Gains,
    /// An object is held.
    pub holding: bool,
    /// While holding and conjoined: |the worker's force| with MOCA-MAN (ground truth, N) and the
    /// force needed alone along the same wrist path, `|m (a - g)|` (N).
    pub effort_with_robot_n: Option<f64>,
    /// See above.
    pub effort_alone_n: Option<f64>,
    /// The limits that bound the controller's command this step.
    pub active: mocaman_control::ActiveLimits,
    /// How the controller solved this step.
    pub solve: mocaman_control::StepStatus,
}

impl Tick {
    /// The software's part of a tick; the world's ground truth left empty (NaN, none), and the
    /// tree's fields to be filled by the caller.
    pub fn from_software(
        m: &Measurements,
        s: &Sensed,
        a: &Acted,
        params: &SupervisorParams,
    ) -> Self {
        let arm_base_from_world = s.world_from_arm_base.inverse();
        let ws = s.wrench_sensor;
        let f_world = s.world_from_sensor.rot * nalgebra::Vector3::new(ws[0], ws[1], ws[2]);
        let m_world = s.world_from_sensor.rot * nalgebra::Vector3::new(ws[3], ws[4], ws[5]);
        let cmd = &a.command;
        Tick {
            now_ns: m.now_ns,
            q: m.q,
            qd: m.qd,
            arm_torque_nm: cmd.arm_torque_nm,
            base_twist: cmd.base_twist,
            world_from_ee: s.world_from_ee,
            world_from_ee_desired: a.reference.world_from_ee,
            arm_base_from_ee: arm_base_from_world.mul(&s.world_from_ee),
            arm_base_from_ee_desired: arm_base_from_world.mul(&a.reference.world_from_ee),
            ft_raw: m.ft_raw,
            force_world: [f_world.x, f_world.y, f_world.z],
            moment_world: [m_world.x, m_world.y, m_world.z],
            world_from_wrist: m.wrist.map(|w| w.0).unwrap_or(Se3 {
                rot: nalgebra::Matrix3::from_element(f64::NAN),
                trans: nalgebra::Vector3::from_element(f64::NAN),
            }),
            human_force_world: [f64::NAN; 3],
            verdict: s.verdict,
            mode_before: s.mode_before,
            switch_closed: m.switch_closed,
            force_over: SupervisorState::over_limit(params, &s.wrench_sensor).is_some(),
            tree_status: Status::Running,
            phase: None,
            active_leaf: None,
            gesture: s.gesture_event,
            gains: a.gains,
            holding: false,
            effort_with_robot_n: None,
            effort_alone_n: None,
            active: cmd.active,
            solve: cmd.status,
        }
    }
}
