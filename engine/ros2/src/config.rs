//! The ROS 2 configuration (RON): topics, types, QoS, domain, joint names, gesture codes.
//! Defaults match the drivers of MOCA's parts (franka_ros2, the Robotnik SUMMIT-XL driver, an ATI
//! FT driver, a Myo gesture node, an Optitrack bridge); every field can be overridden.

use crate::error::Ros2Error;
use mocaman_input::RonError;
use mocaman_input::ron_file;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// DDS reliability.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
pub enum Reliability {
    /// Reliable.
    Reliable,
    /// Best effort (sensor streams).
    BestEffort,
}

/// DDS durability.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
pub enum Durability {
    /// Volatile.
    Volatile,
    /// Transient local (latched).
    TransientLocal,
}

/// A topic's QoS.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct Qos {
    /// Reliability.
    pub reliability: Reliability,
    /// Durability.
    pub durability: Durability,
    /// History depth (keep last).
    pub depth: u32,
}

impl Qos {
    /// Reliable, volatile, depth 10 (rclcpp's default).
    pub const RELIABLE: Qos = Qos {
        reliability: Reliability::Reliable,
        durability: Durability::Volatile,
        depth: 10,
    };
    /// Reliable, transient local, depth 1 (a latched topic: the last message is kept for
    /// subscribers that come later).
    pub const LATCHED: Qos = Qos {
        reliability: Reliability::Reliable,
        durability: Durability::TransientLocal,
        depth: 1,
    };
    /// Best effort, volatile, depth 5 (rclcpp's sensor-data profile).
    pub const SENSOR: Qos = Qos {
        reliability: Reliability::BestEffort,
        durability: Durability::Volatile,
        depth: 5,
    };
}

/// A topic: its name and QoS (the type is fixed by the role).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TopicConfig {
    /// Fully qualified ROS name (`/franka/joint_states`).
    pub name: String,
    /// QoS.
    pub qos: Qos,
}

fn topic(name: &str, qos: Qos) -> TopicConfig {
    TopicConfig {
        name: name.to_string(),
        qos,
    }
}

/// Every topic of the link, by role; the type of each is in [`Topics::types`].
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Topics {
    /// Arm joint state (sensor_msgs/JointState), mapped by joint name.
    pub joint_states: TopicConfig,
    /// Base odometry (nav_msgs/Odometry).
    pub odometry: TopicConfig,
    /// The FT sensor (geometry_msgs/WrenchStamped).
    pub wrench: TopicConfig,
    /// The clamp switch (std_msgs/Bool, true = closed).
    pub clamp_switch: TopicConfig,
    /// Gestures (std_msgs/String: a gesture name or a driver code, see `gesture_codes`).
    pub gestures: TopicConfig,
    /// The worker's wrist from motion capture (geometry_msgs/PoseStamped).
    pub human_pose: TopicConfig,
    /// Arm torques (std_msgs/Float64MultiArray, as a ros2_control effort controller takes them).
    pub arm_torque: TopicConfig,
    /// Base twist, body frame (geometry_msgs/Twist).
    pub base_twist: TopicConfig,
    /// Hand closure 0..1 (std_msgs/Float64).
    pub hand: TopicConfig,
    /// Status: mode, active node, faults (std_msgs/String).
    pub status: TopicConfig,
    /// The tree's status changes (diagnostic_msgs/DiagnosticArray: one status per node whose
    /// status changed in a tick, `crate::diagnostics`).
    pub tree: TopicConfig,
    /// The tree's description, latched (std_msgs/String holding JSON; transient local, so that a
    /// subscriber that comes later still gets it).
    pub tree_description: TopicConfig,
    /// The backend's health at 1 Hz of the robot's clock (diagnostic_msgs/DiagnosticArray), as
    /// ROS 2 drivers report theirs.
    pub diagnostics: TopicConfig,
}

impl Default for Topics {
    fn default() -> Self {
        Self {
            joint_states: topic("/franka/joint_states", Qos::SENSOR),
            odometry: topic("/robot/robotnik_base_control/odom", Qos::SENSOR),
            wrench: topic("/ft_sensor/wrench", Qos::SENSOR),
            clamp_switch: topic("/moca/clamp_switch", Qos::RELIABLE),
            gestures: topic("/myo/gesture", Qos::RELIABLE),
            human_pose: topic("/optitrack/wrist/pose", Qos::SENSOR),
            arm_torque: topic("/effort_controller/commands", Qos::RELIABLE),
            base_twist: topic("/robot/robotnik_base_control/cmd_vel", Qos::RELIABLE),
            hand: topic("/softhand/closure", Qos::RELIABLE),
            status: topic("/mocaman/status", Qos::RELIABLE),
            tree: topic(
                "/mocaman/tree",
                Qos {
                    depth: 100,
                    ..Qos::RELIABLE
                },
            ),
            tree_description: topic("/mocaman/tree_description", Qos::LATCHED),
            diagnostics: topic("/diagnostics", Qos::RELIABLE),
        }
    }
}

impl Topics {
    /// (role, topic, ROS type) of every topic, inputs first.
    pub fn all(&self) -> [(&'static str, &TopicConfig, &'static str); 13] {
        [
            (
                "joint_states",
                &self.joint_states,
                "sensor_msgs/msg/JointState",
            ),
            ("odometry", &self.odometry, "nav_msgs/msg/Odometry"),
            ("wrench", &self.wrench, "geometry_msgs/msg/WrenchStamped"),
            ("clamp_switch", &self.clamp_switch, "std_msgs/msg/Bool"),
            ("gestures", &self.gestures, "std_msgs/msg/String"),
            (
                "human_pose",
                &self.human_pose,
                "geometry_msgs/msg/PoseStamped",
            ),
            (
                "arm_torque",
                &self.arm_torque,
                "std_msgs/msg/Float64MultiArray",
            ),
            ("base_twist", &self.base_twist, "geometry_msgs/msg/Twist"),
            ("hand", &self.hand, "std_msgs/msg/Float64"),
            ("status", &self.status, "std_msgs/msg/String"),
            ("tree", &self.tree, "diagnostic_msgs/msg/DiagnosticArray"),
            (
                "tree_description",
                &self.tree_description,
                "std_msgs/msg/String",
            ),
            (
                "diagnostics",
                &self.diagnostics,
                "diagnostic_msgs/msg/DiagnosticArray",
            ),
        ]
    }
}

/// The clock policy (s): how old a sample may be before motion stops, and how far ahead of the
/// cycle's time a stamp may be. The same values are the link's stamp gates and the supervisor's
/// watchdogs ([`Ros2Config::supervisor`]).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Staleness {
    /// Joint states (the Panda streams at 1 kHz).
    pub joint_states_s: f64,
    /// Odometry (the SUMMIT-XL publishes at about 50 Hz).
    pub odometry_s: f64,
    /// The FT sensor.
    pub wrench_s: f64,
    /// Motion capture.
    pub human_pose_s: f64,
    /// How far a stamp may be ahead of the cycle's time: the skew between the drivers' clocks and
    /// the cycle's clock (the wall clock under `Timer`, the joint states' under `JointStates`).
    pub stamp_skew_s: f64,
}

impl Default for Staleness {
    fn default() -> Self {
        Self {
            joint_states_s: 0.005,
            odometry_s: 0.1,
            wrench_s: 0.01,
            human_pose_s: 0.1,
            stamp_skew_s: 0.001,
        }
    }
}

/// What starts a control cycle.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
pub enum Trigger {
    /// A 1 kHz timer on the wall clock; the cycle's time is the wall clock (the stamps' clock).
    Timer,
    /// Each new arm joint state, as libfranka's control callback is driven by the robot's state;
    /// the cycle's time is that joint state's stamp. A simulator publishing its own clock in the
    /// stamps then runs in lock-step with the controller, at any speed.
    JointStates,
}

/// The control loop's settings.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ControlSettings {
    /// What starts a cycle.
    pub trigger: Trigger,
    /// The independent watchdog: when no control cycle has completed for this long (wall clock,
    /// s), it publishes a zero base twist every 10 ms until cycles resume.
    pub watchdog_s: f64,
    /// How long to wait at the start for the first joint state, odometry and wrench (s).
    pub startup_timeout_s: f64,
    /// The SoftHand's closing (and opening) time (s): the closure the tree reads is estimated from
    /// the command, as the hand reports no position.
    pub hand_close_s: f64,
    /// Run the control and watchdog threads under SCHED_FIFO at this priority (1..=99; needs root
    /// or an rtprio limit, as libfranka does); `None`: the normal scheduler.
    pub realtime_priority: Option<u8>,
}

impl Default for ControlSettings {
    fn default() -> Self {
        Self {
            trigger: Trigger::Timer,
            watchdog_s: 0.05,
            startup_timeout_s: 10.0,
            hand_close_s: 1.0,
            realtime_priority: None,
        }
    }
}

/// What to do when more than one writer publishes on an input topic.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
pub enum MultipleWriters {
    /// Refuse every sample of the topic from then on (counted as `SecondWriter`): the stream
    /// ages and the supervisor's watchdog faults (a clamp switch reads open, gestures are
    /// ignored). Reported at once and in the summary.
    Fault,
    /// Take the samples of every writer (the newest stamp wins); reported all the same.
    Accept,
}

/// The link's configuration.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default, rename = "Ros2Config")]
pub struct Ros2Config {
    /// DDS domain; `None`: `ROS_DOMAIN_ID` from the environment, else 0.
    pub domain_id: Option<u16>,
    /// The node's name (announced on `ros_discovery_info`, as ROS 2 nodes are).
    pub node_name: String,
    /// The node's security enclave (`/`, ROS 2's default), announced as ROS 2 nodes do: in the
    /// DDS participant's USER_DATA as `enclave=/;`, and as the participant's name.
    pub enclave: String,
    /// The topics.
    pub topics: Topics,
    /// The arm's joint names, in the model's order (joint states are mapped by these names).
    pub arm_joint_names: [String; 7],
    /// Driver codes for gestures: code -> gesture name (`"3": "fist"`); names are accepted as is.
    pub gesture_codes: BTreeMap<String, String>,
    /// Watchdogs.
    pub staleness: Staleness,
    /// The control loop.
    pub control: ControlSettings,
    /// More than one writer on an input topic.
    pub multiple_writers: MultipleWriters,
}

impl Default for Ros2Config {
    fn default() -> Self {
        Self {
            domain_id: None,
            node_name: "mocaman".into(),
            enclave: "/".into(),
            topics: Topics::default(),
            arm_joint_names: std::array::from_fn(|i| format!("panda_joint{}", i + 1)),
            gesture_codes: BTreeMap::new(),
            staleness: Staleness::default(),
            control: ControlSettings::default(),
            multiple_writers: MultipleWriters::Fault,
        }
    }
}

/// The largest configuration file read (bytes).
pub const MAX_CONFIG_BYTES: usize = 1 << 20;

impl Ros2Config {
    /// Load and check a file: an error is at `file:line:col` with the quoted line (a value out
    /// of range at the value), as every RON file of mocaman reads (`mocaman_input::ron_file`).
    pub fn load(path: &Path) -> Result<Self, RonError> {
        ron_file::read_checked(path, MAX_CONFIG_BYTES, &Self::check)
    }

    /// Parse and check a text (`path` names it in errors).
    pub fn parse(path: &str, text: &str) -> Result<Self, RonError> {
        ron_file::parse_checked(path, text, &Self::check)
    }

    /// Check every value of a configuration built in code: the error names the field.
    pub fn validate(&self) -> Result<(), Ros2Error> {
        self.check()
            .map_err(|(field, message)| Ros2Error::Field { field, message })
    }

    /// Check every value: the first bad one's field (a path: `topics.wrench.name`) and what.
    fn check(&self) -> Result<(), (String, String)> {
        let bad = |field: String, message: String| (field, message);
        if !(self.enclave == "/" || valid_topic_name(&self.enclave)) {
            return Err(bad(
                "enclave".into(),
                format!(
                    "`{}` is not a ROS enclave name (/, or /a/b: letters, digits, _)",
                    self.enclave
                ),
            ));
        }
        for (role, t, _) in self.topics.all() {
            if !valid_topic_name(&t.name) {
                return Err(bad(
                    format!("topics.{role}.name"),
                    format!(
                        "`{}` is not a ROS topic name (/a/b, letters, digits, _)",
                        t.name
                    ),
                ));
            }
            if t.qos.depth == 0 || t.qos.depth > 1000 {
                return Err(bad(
                    format!("topics.{role}.qos.depth"),
                    format!("{} must be in 1..=1000", t.qos.depth),
                ));
            }
        }
        let mut names: Vec<&String> = self.arm_joint_names.iter().collect();
        names.sort();
        names.dedup();
        if names.len() != 7 || self.arm_joint_names.iter().any(|n| n.is_empty()) {
            return Err(bad(
                "arm_joint_names".into(),
                "seven distinct, non-empty names".into(),
            ));
        }
        for (code, g) in &self.gesture_codes {
            if mocaman_human::Gesture::parse(g).is_none() {
                return Err(bad(
                    format!("gesture_codes.{code}"),
                    format!(
                        "`{g}` is not a gesture (double_tap, wave_in, wave_out, fist, fingers_spread, rest)"
                    ),
                ));
            }
        }
        let s = &self.staleness;
        for (f, v) in [
            ("joint_states_s", s.joint_states_s),
            ("odometry_s", s.odometry_s),
            ("wrench_s", s.wrench_s),
            ("human_pose_s", s.human_pose_s),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 0.5) {
                return Err(bad(
                    format!("staleness.{f}"),
                    format!("{v} s must be in (0, 0.5] (the base's own watchdog is 0.5 s)"),
                ));
            }
        }
        if !(s.stamp_skew_s.is_finite() && s.stamp_skew_s >= 0.0 && s.stamp_skew_s <= 0.1) {
            return Err(bad(
                "staleness.stamp_skew_s".into(),
                format!("{} s must be in [0, 0.1]", s.stamp_skew_s),
            ));
        }
        let c = &self.control;
        for (f, v, hi) in [
            ("watchdog_s", c.watchdog_s, 0.25),
            ("startup_timeout_s", c.startup_timeout_s, 600.0),
            ("hand_close_s", c.hand_close_s, 10.0),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= hi) {
                return Err(bad(
                    format!("control.{f}"),
                    format!("{v} s must be in (0, {hi}]"),
                ));
            }
        }
        if let Some(p) = c.realtime_priority
            && !(1..=99).contains(&p)
        {
            return Err(bad(
                "control.realtime_priority".into(),
                format!("{p} must be in 1..=99 (SCHED_FIFO)"),
            ));
        }
        Ok(())
    }

    /// The supervisor's settings with this clock policy: its watchdogs are the staleness of the
    /// joint states, the wrench and the motion capture, its skew the stamp gates' (odometry older
    /// than `staleness.odometry_s` reads as a stale joint state, `backend::measurements`).
    pub fn supervisor(&self) -> mocaman_safety::SupervisorConfig {
        let s = &self.staleness;
        mocaman_safety::SupervisorConfig {
            ft_timeout_s: s.wrench_s,
            joint_state_timeout_s: s.joint_states_s,
            human_pose_timeout_s: s.human_pose_s,
            stamp_skew_s: s.stamp_skew_s,
            ..mocaman_safety::SupervisorConfig::default()
        }
    }

    /// The domain: the configuration's, else `ROS_DOMAIN_ID` (an error names a bad value), else 0.
    pub fn domain(&self, env: Option<&str>) -> Result<u16, Ros2Error> {
        if let Some(d) = self.domain_id {
            return Ok(d);
        }
        match env.map(str::trim).filter(|s| !s.is_empty()) {
            None => Ok(0),
            Some(s) => match s.parse::<u16>() {
                Ok(d) if d <= 232 => Ok(d),
                _ => Err(Ros2Error::Domain(s.to_string())),
            },
        }
    }
}

fn valid_topic_name(n: &str) -> bool {
    n.starts_with('/')
        && n.len() > 1
        && !n.ends_with('/')
        && !n.contains("//")
        && n[1..].split('/').all(|part| {
            part.chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                && part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_errors_name_the_place() {
        assert!(Ros2Config::default().validate().is_ok());
        let e = Ros2Config::parse("r.ron", "Ros2Config(node_name: 3)").unwrap_err();
        assert!(matches!(e, RonError::Parse { line: 1, .. }), "{e}");
        let e = Ros2Config::parse(
            "r.ron",
            "Ros2Config(topics: (wrench: (name: \"ft sensor\", qos: (reliability: BestEffort, durability: Volatile, depth: 5))))",
        )
        .unwrap_err();
        // Placed at the value, with the line quoted.
        assert!(
            e.to_string().starts_with(
                "r.ron:1:36: `topics.wrench.name`: `ft sensor` is not a ROS topic name"
            ),
            "{e}"
        );
        assert!(e.to_string().contains("\n1 | Ros2Config(topics"), "{e}");
        let e =
            Ros2Config::parse("r.ron", "Ros2Config(gesture_codes: {\"3\": \"fst\"})").unwrap_err();
        assert!(e.to_string().contains("gesture_codes.3"), "{e}");
        let e = Ros2Config::parse("r.ron", "Ros2Config(staleness: (wrench_s: 0.0))").unwrap_err();
        assert!(e.to_string().contains("staleness.wrench_s"), "{e}");
        let e =
            Ros2Config::parse("r.ron", "Ros2Config(staleness: (stamp_skew_s: 0.5))").unwrap_err();
        assert!(e.to_string().contains("staleness.stamp_skew_s"), "{e}");
        let e = Ros2Config::parse("r.ron", "Ros2Config(control: (watchdog_s: 0.6))").unwrap_err();
        assert!(e.to_string().contains("control.watchdog_s"), "{e}");
        let c = Ros2Config::parse("r.ron", "Ros2Config(control: (trigger: JointStates))");
        assert_eq!(c.map(|c| c.control.trigger), Ok(Trigger::JointStates));
    }

    #[test]
    fn the_enclave_is_a_ros_name() {
        assert_eq!(
            Ros2Config::default().enclave,
            "/",
            "ROS 2's default enclave"
        );
        let c = Ros2Config::parse("r.ron", "Ros2Config(enclave: \"/moca/robot\")");
        assert_eq!(c.map(|c| c.enclave), Ok("/moca/robot".to_string()));
        for bad in ["robot", "/moca/", "/a;b", ""] {
            let e = Ros2Config::parse("r.ron", &format!("Ros2Config(enclave: {bad:?})"))
                .expect_err(bad);
            assert!(e.to_string().contains(":1:21: `enclave`"), "{bad}: {e}");
        }
    }

    #[test]
    fn the_documented_configurations_parse() {
        // The examples in the README and docs/ros2.md, and the shipped test configurations.
        for (name, text) in [
            ("README.md", include_str!("../../../README.md")),
            ("docs/ros2.md", include_str!("../../../docs/ros2.md")),
        ] {
            let start = text
                .find("Ros2Config(\n")
                .expect("an example configuration");
            let len = text[start..].find("\n)\n").expect("its end") + 2;
            let c = Ros2Config::parse(name, &text[start..start + len]);
            assert!(c.is_ok(), "{name}: {c:?}");
            assert_eq!(
                c.map(|c| c.topics.wrench.name),
                Ok("/ati/wrench".to_string())
            );
        }
        for (name, text) in [
            ("link.ron", include_str!("../../../tests/ros2/link.ron")),
            ("carry.ron", include_str!("../../../tests/ros2/carry.ron")),
            (
                "bench_timer.ron",
                include_str!("../../../tests/ros2/bench_timer.ron"),
            ),
        ] {
            assert!(Ros2Config::parse(name, text).is_ok(), "{name}");
        }
    }

    #[test]
    fn one_clock_policy_for_the_link_and_the_supervisor() {
        let c = Ros2Config::parse(
            "r.ron",
            "Ros2Config(staleness: (wrench_s: 0.02, stamp_skew_s: 0.002))",
        )
        .unwrap();
        let s = c.supervisor();
        assert_eq!(s.ft_timeout_s, 0.02);
        assert_eq!(s.joint_state_timeout_s, 0.005);
        assert_eq!(s.stamp_skew_s, 0.002);
        // The defaults are the supervisor's own.
        let d = Ros2Config::default().supervisor();
        assert_eq!(d, mocaman_safety::SupervisorConfig::default());
    }

    #[test]
    fn the_domain_honours_ros_domain_id() {
        let c = Ros2Config::default();
        assert_eq!(c.domain(None).ok(), Some(0));
        assert_eq!(c.domain(Some("42")).ok(), Some(42));
        assert!(c.domain(Some("abc")).is_err());
        assert!(c.domain(Some("300")).is_err());
        let c = Ros2Config {
            domain_id: Some(7),
            ..Ros2Config::default()
        };
        assert_eq!(c.domain(Some("42")).ok(), Some(7));
    }
}
