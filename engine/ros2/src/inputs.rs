//! Incoming messages, validated and mapped; a counter per topic and reason. A rejected message
//! changes nothing (the last good sample stays, and ages: the watchdogs then stop the robot).

use mocaman_human::Gesture;
use mocaman_runtime::msgs::{JointState, Odometry, PoseStamped, StringMsg, Time, WrenchStamped};
use std::collections::BTreeMap;

/// Why a message was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Reject {
    /// An array's length differs from the names' (or is not 7 where 7 are needed).
    WrongLength,
    /// A joint name the configuration does not know.
    UnknownJoint,
    /// An arm joint missing from the message.
    MissingJoint,
    /// A value is NaN or infinite.
    NonFinite,
    /// The stamp is ahead of the robot's clock.
    FromTheFuture,
    /// The stamp is older than the last accepted one.
    OutOfOrder,
    /// The stamp is older than the topic's watchdog allows.
    Stale,
    /// A gesture name or code nobody mapped.
    UnknownGesture,
    /// An orientation that is not a unit quaternion (|q| off 1 by more than 1e-3).
    NotUnitQuaternion,
    /// The bytes did not decode as the topic's type.
    Undecodable,
    /// A sequence or a string over the decoding limits (`wire::MAX_ELEMENTS`,
    /// `wire::MAX_STRING_BYTES`): refused while decoding.
    Oversized,
    /// More samples arrived in one poll than the topic's depth: the oldest were replaced by newer
    /// ones before their stamps were checked (a driver publishing faster than the cycles).
    Superseded,
    /// A second writer publishes on the topic: with `multiple_writers: Fault`, every sample of
    /// the topic is refused from then on.
    SecondWriter,
}

impl Reject {
    /// Every reason, in counter order.
    pub const ALL: [Reject; 13] = [
        Reject::WrongLength,
        Reject::UnknownJoint,
        Reject::MissingJoint,
        Reject::NonFinite,
        Reject::FromTheFuture,
        Reject::OutOfOrder,
        Reject::Stale,
        Reject::UnknownGesture,
        Reject::NotUnitQuaternion,
        Reject::Undecodable,
        Reject::Oversized,
        Reject::Superseded,
        Reject::SecondWriter,
    ];
}

/// Accepted and rejected messages of one topic.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TopicCount {
    /// Accepted.
    pub accepted: u64,
    /// Rejected, by reason.
    pub rejected: BTreeMap<Reject, u64>,
    /// Sent by the topic's writer but never taken: gaps in its sequence numbers (superseded in
    /// the subscription's history, `depth` deep, by newer samples before a cycle took them, or
    /// lost by the network).
    pub lost: u64,
}

/// The counters of every topic, by role.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Role -> counts.
    pub topics: BTreeMap<&'static str, TopicCount>,
}

impl Counters {
    /// Count one message's outcome.
    pub fn count<T>(&mut self, role: &'static str, r: &Result<T, Reject>) {
        let c = self.topics.entry(role).or_default();
        match r {
            Ok(_) => c.accepted += 1,
            Err(e) => *c.rejected.entry(*e).or_default() += 1,
        }
    }
    /// Count `n` samples lost on a topic.
    pub fn lost(&mut self, role: &'static str, n: u64) {
        self.topics.entry(role).or_default().lost += n;
    }
    /// Rejected messages of a topic for a reason.
    pub fn rejected(&self, role: &str, why: Reject) -> u64 {
        self.topics
            .get(role)
            .and_then(|c| c.rejected.get(&why))
            .copied()
            .unwrap_or(0)
    }
}

/// Nanoseconds of a ROS time; a time before the epoch (negative seconds, whatever the
/// nanoseconds: `-1 s + 998 ms` is 2 ms before it) reads as the epoch, 0.
pub fn ns_of(t: &Time) -> u64 {
    if t.sec < 0 {
        return 0;
    }
    (t.sec as u64) * 1_000_000_000 + u64::from(t.nanosec.min(999_999_999))
}

/// The stamp checks of one stream: not ahead of the clock (beyond `tolerance_ns`), not older than
/// the last accepted stamp, not older than `max_age_ns`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StampGate {
    /// The last accepted stamp.
    pub last_ns: Option<u64>,
    /// Oldest age accepted.
    pub max_age_ns: u64,
    /// How far ahead of the clock a stamp may be (clock skew between machines).
    pub tolerance_ns: u64,
}

impl StampGate {
    /// A gate with a watchdog of `max_age_ns` and a skew of `tolerance_ns` (the supervisor's).
    pub fn new(max_age_ns: u64, tolerance_ns: u64) -> Self {
        Self {
            last_ns: None,
            max_age_ns,
            tolerance_ns,
        }
    }
    /// Check a stamp at `now_ns`; accepted stamps become the last.
    pub fn check(&mut self, stamp_ns: u64, now_ns: u64) -> Result<u64, Reject> {
        if stamp_ns > now_ns.saturating_add(self.tolerance_ns) {
            return Err(Reject::FromTheFuture);
        }
        if self.last_ns.is_some_and(|l| stamp_ns < l) {
            return Err(Reject::OutOfOrder);
        }
        if now_ns.saturating_sub(stamp_ns) > self.max_age_ns {
            return Err(Reject::Stale);
        }
        self.last_ns = Some(stamp_ns);
        Ok(stamp_ns)
    }
}

/// The writers of one input topic, told apart by the samples' identities (the publisher's GID and
/// its sequence number): gaps in the current writer's sequence are samples lost before a cycle
/// took them; a sample from a writer that an other one had replaced means two live writers (a
/// restarted driver replaces its old writer once and for all).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Writers<W> {
    current: Option<(W, i64)>,
    retired: [Option<W>; 4],
    next_retired: usize,
    /// Distinct writers seen.
    pub distinct: u32,
    /// The first two writers seen alternating.
    pub conflict: Option<(W, W)>,
    /// The first and the last sequence numbers seen of the current writer.
    pub span: Option<(i64, i64)>,
}

impl<W: Copy + Eq> Default for Writers<W> {
    fn default() -> Self {
        Self {
            current: None,
            retired: [None; 4],
            next_retired: 0,
            distinct: 0,
            conflict: None,
            span: None,
        }
    }
}

impl<W: Copy + Eq> Writers<W> {
    /// Record a sample of `writer` with sequence number `seq`; returns the samples lost since
    /// its previous one (0 for a writer's first sample).
    pub fn see(&mut self, writer: W, seq: i64) -> u64 {
        match self.current {
            Some((w, last)) if w == writer => {
                self.current = Some((w, seq.max(last)));
                self.span = self.span.map(|(a, b)| (a.min(seq), b.max(seq)));
                u64::try_from(seq - last - 1).unwrap_or(0)
            }
            None => {
                self.current = Some((writer, seq));
                self.span = Some((seq, seq));
                self.distinct = 1;
                0
            }
            Some((w, _)) => {
                if self.retired.contains(&Some(writer)) {
                    self.conflict.get_or_insert((w, writer));
                } else {
                    self.distinct += 1;
                }
                if !self.retired.contains(&Some(w)) {
                    self.retired[self.next_retired] = Some(w);
                    self.next_retired = (self.next_retired + 1) % self.retired.len();
                }
                self.current = Some((writer, seq));
                self.span = Some((seq, seq));
                0
            }
        }
    }
}

/// An arm sample in the model's joint order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmSample {
    /// Stamp (ns).
    pub stamp_ns: u64,
    /// Positions (rad).
    pub q: [f64; 7],
    /// Velocities (rad/s).
    pub qd: [f64; 7],
    /// Measured torques (N m), zero when the message has none.
    pub tau: [f64; 7],
}

/// Maps joint states by name onto the model's order.
#[derive(Clone, Debug)]
pub struct JointMapper {
    names: [String; 7],
}

impl JointMapper {
    /// For the model's arm joint names.
    pub fn new(names: &[String; 7]) -> Self {
        Self {
            names: names.clone(),
        }
    }
    /// Validate and map (the stamp is checked by the caller's gate).
    pub fn map(&self, m: &JointState) -> Result<ArmSample, Reject> {
        let n = m.name.len();
        if m.position.len() != n
            || m.velocity.len() != n
            || !(m.effort.is_empty() || m.effort.len() == n)
        {
            return Err(Reject::WrongLength);
        }
        let mut out = ArmSample {
            stamp_ns: ns_of(&m.header.stamp),
            q: [0.0; 7],
            qd: [0.0; 7],
            tau: [0.0; 7],
        };
        let mut seen = [false; 7];
        for (k, name) in m.name.iter().enumerate() {
            // Other joints (the hand's, the base's) may share the topic: they are skipped, but a
            // name that looks like an arm joint of another robot is not silently taken.
            let Some(i) = self.names.iter().position(|x| x == name) else {
                if name.starts_with("panda_joint") || name.starts_with("fr3_joint") {
                    return Err(Reject::UnknownJoint);
                }
                continue;
            };
            let (p, v) = (m.position[k], m.velocity[k]);
            let e = m.effort.get(k).copied().unwrap_or(0.0);
            if !(p.is_finite() && v.is_finite() && e.is_finite()) {
                return Err(Reject::NonFinite);
            }
            out.q[i] = p;
            out.qd[i] = v;
            out.tau[i] = e;
            seen[i] = true;
        }
        if seen.iter().any(|s| !s) {
            return Err(Reject::MissingJoint);
        }
        Ok(out)
    }
}

/// A base sample: the pose in the odometry frame and the body twist.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseSample {
    /// Stamp (ns).
    pub stamp_ns: u64,
    /// x, y (m), yaw (rad).
    pub pose: [f64; 3],
    /// vx, vy (m/s) in the body frame, wz (rad/s).
    pub twist: [f64; 3],
}

fn unit(q: &mocaman_runtime::msgs::Quaternion) -> Result<(), Reject> {
    let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !n.is_finite() {
        return Err(Reject::NonFinite);
    }
    if (n - 1.0).abs() > 1e-3 {
        return Err(Reject::NotUnitQuaternion);
    }
    Ok(())
}

/// Validate and map odometry.
pub fn odometry(m: &Odometry) -> Result<BaseSample, Reject> {
    let p = &m.pose.pose;
    let t = &m.twist.twist;
    let all = [
        p.position.x,
        p.position.y,
        p.position.z,
        t.linear.x,
        t.linear.y,
        t.angular.z,
    ];
    if !all.iter().all(|v| v.is_finite()) {
        return Err(Reject::NonFinite);
    }
    unit(&p.orientation)?;
    let q = &p.orientation;
    let yaw = (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
    Ok(BaseSample {
        stamp_ns: ns_of(&m.header.stamp),
        pose: [p.position.x, p.position.y, yaw],
        twist: [t.linear.x, t.linear.y, t.angular.z],
    })
}

/// Validate a wrench: `[f; m]` in the sensor frame (N, N m).
pub fn wrench(m: &WrenchStamped) -> Result<(u64, [f64; 6]), Reject> {
    let w = &m.wrench;
    let v = [
        w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z,
    ];
    if !v.iter().all(|x| x.is_finite()) {
        return Err(Reject::NonFinite);
    }
    Ok((ns_of(&m.header.stamp), v))
}

/// A gesture from its name, or from a driver code through the configuration's mapping.
pub fn gesture(m: &StringMsg, codes: &BTreeMap<String, String>) -> Result<Gesture, Reject> {
    let s = m.data.trim();
    Gesture::parse(s)
        .or_else(|| codes.get(s).and_then(|g| Gesture::parse(g)))
        .ok_or(Reject::UnknownGesture)
}

/// A validated pose: position (m) and unit quaternion `[w, x, y, z]`.
pub fn pose(m: &PoseStamped) -> Result<(u64, [f64; 3], [f64; 4]), Reject> {
    let p = &m.pose.position;
    let q = &m.pose.orientation;
    if ![p.x, p.y, p.z].iter().all(|v| v.is_finite()) {
        return Err(Reject::NonFinite);
    }
    unit(q)?;
    Ok((
        ns_of(&m.header.stamp),
        [p.x, p.y, p.z],
        [q.w, q.x, q.y, q.z],
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use mocaman_runtime::msgs::Header;

    fn js(names: &[&str], p: Vec<f64>) -> JointState {
        let n = p.len();
        JointState {
            header: Header {
                stamp: Time::from_ns(5_000_000),
                frame_id: String::new(),
            },
            name: names.iter().map(|s| s.to_string()).collect(),
            position: p,
            velocity: vec![0.0; n],
            effort: vec![],
        }
    }

    fn mapper() -> JointMapper {
        JointMapper::new(&std::array::from_fn(|i| format!("panda_joint{}", i + 1)))
    }

    #[test]
    fn joint_states_are_mapped_by_name_not_order() {
        let names = [
            "panda_joint7",
            "panda_finger_joint1",
            "panda_joint1",
            "panda_joint2",
            "panda_joint3",
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
        ];
        let m = js(&names, vec![7.0, 99.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let s = mapper().map(&m).unwrap();
        assert_eq!(s.q, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(s.stamp_ns, 5_000_000);
    }

    #[test]
    fn malformed_joint_states_are_rejected_with_their_reason() {
        let all: Vec<String> = (1..=7).map(|i| format!("panda_joint{i}")).collect();
        let refs: Vec<&str> = all.iter().map(String::as_str).collect();
        let mut m = js(&refs, vec![0.0; 7]);
        m.velocity.pop();
        assert_eq!(mapper().map(&m), Err(Reject::WrongLength));
        let m = js(&refs[..6], vec![0.0; 6]);
        assert_eq!(mapper().map(&m), Err(Reject::MissingJoint));
        let mut r = refs.clone();
        r[3] = "panda_joint9";
        assert_eq!(
            mapper().map(&js(&r, vec![0.0; 7])),
            Err(Reject::UnknownJoint)
        );
        let mut p = vec![0.0; 7];
        p[2] = f64::NAN;
        assert_eq!(mapper().map(&js(&refs, p)), Err(Reject::NonFinite));
    }

    #[test]
    fn times_before_the_epoch_read_as_the_epoch() {
        let t = |sec, nanosec| ns_of(&Time { sec, nanosec });
        assert_eq!(t(2, 5), 2_000_000_005);
        // 2 ms before the epoch, not 998 ms after it.
        assert_eq!(t(-1, 998_000_000), 0);
        assert_eq!(t(i32::MIN, 0), 0);
        assert_eq!(t(0, u32::MAX), 999_999_999);
    }

    #[test]
    fn stamps_out_of_order_stale_or_from_the_future_are_rejected() {
        let mut g = StampGate::new(10_000_000, 1_000_000);
        assert_eq!(g.check(100_000_000, 100_000_000), Ok(100_000_000));
        assert_eq!(g.check(99_000_000, 100_500_000), Err(Reject::OutOfOrder));
        assert_eq!(g.check(100_000_000, 111_000_000), Err(Reject::Stale));
        assert_eq!(
            g.check(120_000_000, 111_000_000),
            Err(Reject::FromTheFuture)
        );
        assert_eq!(g.check(111_000_000, 111_000_000), Ok(111_000_000));
    }

    #[test]
    fn writers_are_told_apart_by_identity_and_lost_samples_by_sequence() {
        let mut w = Writers::<u8>::default();
        assert_eq!(
            w.see(1, 10),
            0,
            "the first sample of a writer that started earlier"
        );
        assert_eq!(w.see(1, 11), 0);
        assert_eq!(w.see(1, 15), 3, "12, 13, 14 never taken");
        assert_eq!(w.span, Some((10, 15)));
        // A restarted driver: a new writer replaces the old one, no conflict.
        assert_eq!(w.see(2, 1), 0);
        assert_eq!(w.see(2, 2), 0);
        assert_eq!((w.distinct, w.conflict), (2, None));
        // The old one again: two live writers.
        w.see(1, 16);
        assert_eq!(w.conflict, Some((2, 1)));
        w.see(2, 3);
        assert_eq!(w.conflict, Some((2, 1)), "the first conflict is kept");
        assert_eq!(w.distinct, 2);
    }

    #[test]
    fn gestures_by_name_or_code_and_poses_with_unit_quaternions() {
        let codes: BTreeMap<String, String> = [("3".to_string(), "fist".to_string())].into();
        let s = |t: &str| StringMsg { data: t.into() };
        assert_eq!(gesture(&s("fist"), &codes), Ok(Gesture::Fist));
        assert_eq!(gesture(&s("3"), &codes), Ok(Gesture::Fist));
        assert_eq!(gesture(&s("4"), &codes), Err(Reject::UnknownGesture));
        let mut c = Counters::default();
        c.count("gestures", &gesture(&s("4"), &codes));
        c.count("gestures", &gesture(&s("fist"), &codes));
        assert_eq!(c.rejected("gestures", Reject::UnknownGesture), 1);
        assert_eq!(c.topics["gestures"].accepted, 1);
    }
}
