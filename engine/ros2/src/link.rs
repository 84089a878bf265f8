//! The DDS side: a ROS 2 node (ros2-client on RustDDS) with the configuration's subscriptions and
//! publications, the standard types, the configured QoS; [`Link::poll`] drains every subscription
//! through [`crate::inputs`] and keeps the latest good sample of each stream.

use crate::config::{self, MultipleWriters, Ros2Config, TopicConfig};
use crate::error::{Ros2Error, dds};
use crate::inputs::{
    self, ArmSample, BaseSample, Counters, JointMapper, Reject, StampGate, Writers,
};
use crate::wire;
use mocaman_human::Gesture;
use mocaman_runtime::msgs::{
    BoolMsg, Float64Msg, Float64MultiArray, MultiArrayDimension, MultiArrayLayout, StringMsg,
    Twist, Vector3,
};
use ros2_client::dds::rustdds::GUID;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{
    Context, Gid, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Subscription,
};
use std::collections::BTreeSet;

fn qos_of(q: &config::Qos) -> QosProfile {
    let p = QosProfile::publisher_default();
    let p = match q.reliability {
        config::Reliability::Reliable => p.reliability_reliable(WhenFull::Fail),
        config::Reliability::BestEffort => p.reliability_best_effort(),
    };
    p.durability(match q.durability {
        config::Durability::Volatile => Durability::Volatile,
        config::Durability::TransientLocal => Durability::TransientLocal,
    })
    .history(History::KeepLast {
        depth: q.depth as usize,
    })
}

fn ns(s: f64) -> u64 {
    (s * 1e9).round() as u64
}

fn names(t: &TopicConfig, ty: &str) -> Result<(Name, MessageTypeName), Ros2Error> {
    let (ns, base) = match t.name.rsplit_once('/') {
        Some(("", b)) => ("/", b),
        Some((ns, b)) => (ns, b),
        None => ("/", t.name.as_str()),
    };
    let name = Name::new(ns, base).map_err(dds(format!("topic name `{}`", t.name)))?;
    let mut parts = ty.split('/');
    let (pkg, _, msg) = (parts.next(), parts.next(), parts.next());
    let (Some(pkg), Some(msg)) = (pkg, msg) else {
        return Err(Ros2Error::Dds {
            what: format!("topic `{}`", t.name),
            message: format!("`{ty}` is not a message type (package/msg/Name)"),
        });
    };
    Ok((name, MessageTypeName::new(pkg, msg)))
}

/// The DDS participant of the node on `domain`, announcing the node's enclave as ROS 2's
/// participants do (rmw_fastrtps, rmw_cyclonedds): `enclave=<enclave>;` in its USER_DATA, which
/// ROS 2's graph reads (`ros2 node list --enclaves`), and the enclave as its name.
pub fn participant(
    cfg: &Ros2Config,
    domain: u16,
) -> Result<ros2_client::dds::rustdds::DomainParticipant, Ros2Error> {
    ros2_client::dds::rustdds::DomainParticipantBuilder::new(domain)
        .user_data(enclave_user_data(&cfg.enclave))
        .entity_name(cfg.enclave.clone())
        .build()
        .map_err(dds(format!("participant on domain {domain}")))
}

/// The USER_DATA of a ROS 2 participant in `enclave`: `enclave=/;`.
pub fn enclave_user_data(enclave: &str) -> Vec<u8> {
    format!("enclave={enclave};").into_bytes()
}

/// The latest accepted sample of each input stream.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Latest {
    /// Arm joint state.
    pub arm: Option<ArmSample>,
    /// Base odometry.
    pub base: Option<BaseSample>,
    /// FT wrench: stamp (ns) and `[f; m]`.
    pub wrench: Option<(u64, [f64; 6])>,
    /// The clamp switch.
    pub clamp_closed: Option<bool>,
    /// The gestures received since the last poll (oldest first; at most 8 kept).
    pub gestures: Vec<Gesture>,
    /// The worker's wrist: stamp, position, quaternion `[w, x, y, z]`.
    pub human_pose: Option<(u64, [f64; 3], [f64; 4])>,
    /// When the newest wrench accepted by the last poll was received by DDS (system time, ns),
    /// if that poll accepted one: where the latency of a torque command starts.
    pub wrench_received_ns: Option<u64>,
    /// The last poll accepted a new arm joint state.
    pub new_arm: bool,
}

/// A second publisher on the base-twist topic, for the watchdog thread: it stops the base when
/// the control loop itself stalls.
pub struct TwistStop {
    publisher: Publisher<Twist>,
}

impl TwistStop {
    /// Publish a zero twist.
    pub fn publish_zero(&self) -> Result<(), Ros2Error> {
        self.publisher
            .publish(Twist::default())
            .map_err(dds("base twist (watchdog)"))
    }
}

/// `reliable, volatile` (DDS defaults where a policy is absent: best effort, volatile).
fn qos_text(q: &ros2_client::dds::rustdds::QosPolicies) -> String {
    use ros2_client::dds::rustdds::policy::{Durability as D, Reliability as R};
    let r = match q.reliability() {
        Some(R::Reliable { .. }) => "reliable",
        _ => "best effort",
    };
    let d = match q.durability() {
        Some(D::TransientLocal) => "transient local",
        Some(D::Transient) => "transient",
        Some(D::Persistent) => "persistent",
        _ => "volatile",
    };
    format!("{r}, {d}")
}

/// The participant's discovery events: remote writers whose QoS our subscriptions cannot accept
/// (DDS then delivers nothing), and the remote readers matched by our command publishers.
pub struct Discovery {
    listener: ros2_client::dds::rustdds::DomainParticipantStatusListener,
    readers: Vec<(GUID, &'static str, String)>,
    /// Our command publishers: (writer, topic, the remote readers matched).
    commands: Vec<(GUID, String, BTreeSet<GUID>)>,
}

impl Discovery {
    /// Read the events since the last call; the QoS mismatches found: (role, message).
    pub fn poll(&mut self) -> Vec<(&'static str, String)> {
        use ros2_client::dds::rustdds::dds::statusevents::{
            DomainParticipantStatusEvent as E, StatusEvented,
        };
        let mut out = Vec::new();
        while let Some(ev) = self.listener.try_recv_status() {
            match ev {
                E::RemoteWriterQosIncompatible {
                    local_reader,
                    requested_qos,
                    offered_qos,
                    ..
                } => {
                    if let Some((_, role, topic)) =
                        self.readers.iter().find(|(g, _, _)| *g == local_reader)
                    {
                        out.push((
                            *role,
                            format!(
                                "{topic}: a publisher offers a QoS our subscription cannot accept (we request {}; it offers {}): check topics.{role}.qos",
                                qos_text(&requested_qos),
                                qos_text(&offered_qos),
                            ),
                        ));
                    }
                }
                E::RemoteReaderMatched {
                    local_writer,
                    remote_reader,
                } => {
                    for (w, _, matched) in &mut self.commands {
                        if *w == local_writer {
                            matched.insert(remote_reader);
                        }
                    }
                }
                E::ReaderLost { guid, .. } => {
                    for (_, _, matched) in &mut self.commands {
                        matched.remove(&guid);
                    }
                }
                E::ParticipantLost { id, .. } => {
                    for (_, _, matched) in &mut self.commands {
                        matched.retain(|g| g.prefix != id);
                    }
                }
                _ => {}
            }
        }
        out
    }

    /// The command topics (arm torque, base twist, hand) with no matched reader yet.
    pub fn unmatched_commands(&self) -> Vec<&str> {
        self.commands
            .iter()
            .filter(|(_, _, m)| m.is_empty())
            .map(|(_, t, _)| t.as_str())
            .collect()
    }
}

/// The roles of the input topics, in order (the index of their streams and writers).
pub const INPUT_ROLES: [&str; 6] = [
    "joint_states",
    "odometry",
    "wrench",
    "clamp_switch",
    "gestures",
    "human_pose",
];
const JS: usize = 0;
const ODOM: usize = 1;
const FT: usize = 2;
const CLAMP: usize = 3;
const GEST: usize = 4;
const POSE: usize = 5;

/// The samples of a stamped stream taken by a poll, waiting for the cycle's time to be checked
/// against (capacity: the topic's depth, allocated once).
struct Staged<T> {
    gate: StampGate,
    samples: Vec<(u64, T)>,
}

impl<T> Staged<T> {
    fn new(gate: StampGate, cap: usize) -> Self {
        Self {
            gate,
            samples: Vec::with_capacity(cap),
        }
    }
    /// Stage a sample; when the stage is full (the depth), the oldest is dropped and counted as
    /// superseded.
    fn push(&mut self, stamp: u64, x: T, role: &'static str, counters: &mut Counters) {
        if self.samples.len() == self.samples.capacity() && !self.samples.is_empty() {
            self.samples.remove(0);
            counters.count::<()>(role, &Err(Reject::Superseded));
        }
        self.samples.push((stamp, x));
    }
}

/// A poll takes at most this many times a topic's depth of messages (validation is a few
/// microseconds each): a driver up to this many times faster than the cycles is drained every
/// cycle, the newest `depth` samples checked and the rest counted as superseded.
const DRAIN_FACTOR: usize = 16;

/// What a poll needs of an input topic beside its subscription: its role, its depth (a poll
/// stages at most that many samples, and takes at most `DRAIN_FACTOR` times as many), who writes
/// on it.
struct Input {
    role: &'static str,
    topic: String,
    cap: usize,
    writers: Writers<Gid>,
}

/// The robot's ROS 2 link.
pub struct Link {
    ctx: Context,
    _node: Node,
    twist_stop: Option<TwistStop>,
    joint_states: Subscription<wire::JointStateIn>,
    odometry: Subscription<wire::OdometryIn>,
    wrench: Subscription<wire::WrenchStampedIn>,
    clamp: Subscription<BoolMsg>,
    gestures: Subscription<wire::StringIn>,
    human_pose: Subscription<wire::PoseStampedIn>,
    arm_torque: Publisher<Float64MultiArray>,
    base_twist: Publisher<Twist>,
    hand: Publisher<Float64Msg>,
    status: Publisher<StringMsg>,
    diagnostics: Option<crate::diagnostics::Publishers>,
    mapper: JointMapper,
    codes: std::collections::BTreeMap<String, String>,
    inputs: [Input; 6],
    policy: MultipleWriters,
    js: Staged<ArmSample>,
    odom: Staged<BaseSample>,
    ft: Staged<([f64; 6], Option<u64>)>,
    pose: Staged<([f64; 3], [f64; 4])>,
    /// The counters, by topic role.
    pub counters: Counters,
    /// The latest good samples.
    pub latest: Latest,
    /// Two writers found on an input topic, in the order found (one message per topic).
    pub conflicts: Vec<String>,
    /// The number of `conflicts` the caller has already reported.
    pub conflicts_reported: usize,
    command_topics: Vec<(GUID, String, BTreeSet<GUID>)>,
    taken: usize,
    checked: usize,
    /// The stamped topics' depths together: the most stamps a poll checks.
    check_cap: usize,
}

/// Take at most `input.cap` messages of `sub`: decoding (bounded, [`wire`]) and writer checks
/// here, then `f` validates and keeps (stages, for a stamped stream); the rejections counted, and
/// the acceptances of an `unstamped` stream.
#[allow(clippy::too_many_arguments)] // disjoint borrows of the link's fields
fn take<M: 'static + serde::de::DeserializeOwned>(
    sub: &Subscription<M>,
    unstamped: bool,
    input: &mut Input,
    taken: &mut usize,
    policy: MultipleWriters,
    counters: &mut Counters,
    conflicts: &mut Vec<String>,
    mut f: impl FnMut(M, &ros2_client::MessageInfo, &mut Counters) -> Result<(), Reject>,
) {
    for _ in 0..input.cap * DRAIN_FACTOR {
        let r = match sub.take() {
            Ok(None) => break,
            Ok(Some((m, info))) => {
                let had = input.writers.conflict.is_some();
                let lost = input
                    .writers
                    .see(info.publisher_gid(), info.sequence_number());
                if lost > 0 {
                    counters.lost(input.role, lost);
                }
                if let (false, Some((a, b))) = (had, input.writers.conflict) {
                    conflicts.push(format!(
                        "{}: two writers publish on this input ({a:?} and {b:?}): {}",
                        input.topic,
                        match policy {
                            MultipleWriters::Fault =>
                                "every sample refused from now on, so the supervisor's watchdog stops the robot (multiple_writers: Fault)",
                            MultipleWriters::Accept =>
                                "samples of both taken, the newest stamp wins (multiple_writers: Accept)",
                        }
                    ));
                }
                if input.writers.conflict.is_some() && policy == MultipleWriters::Fault {
                    Err(Reject::SecondWriter)
                } else {
                    f(m, &info, counters)
                }
            }
            Err(_) if wire::take_oversized() => Err(Reject::Oversized),
            Err(_) => Err(Reject::Undecodable),
        };
        *taken += 1;
        // A stamped stream's accepted samples are counted when their stamps are checked.
        if r.is_err() || unstamped {
            counters.count(input.role, &r);
        }
    }
}

/// Check the staged samples of a stream at `now`: the accepted ones counted, the newest kept;
/// `checked` counts the checks.
fn gate<T: Copy>(
    st: &mut Staged<T>,
    role: &'static str,
    now_ns: u64,
    counters: &mut Counters,
    checked: &mut usize,
    mut keep: impl FnMut(u64, T),
) {
    *checked += st.samples.len();
    for (stamp, x) in st.samples.drain(..) {
        let r = st.gate.check(stamp, now_ns);
        if r.is_ok() {
            keep(stamp, x);
        }
        counters.count(role, &r);
    }
}

impl Link {
    /// Create the node, its subscriptions and publications, on `domain`.
    pub fn new(cfg: &Ros2Config, domain: u16) -> Result<Self, Ros2Error> {
        let ctx =
            Context::from_domain_participant(participant(cfg, domain)?).map_err(dds("context"))?;
        let mut node = ctx
            .new_node(
                NodeName::new("/", &cfg.node_name)
                    .map_err(dds(format!("node name `{}`", cfg.node_name)))?,
                NodeOptions::new(),
            )
            .map_err(dds(format!("node `{}`", cfg.node_name)))?;
        let t = &cfg.topics;
        let types = t.all();
        let ty = |role: &str| {
            types
                .iter()
                .find(|x| x.0 == role)
                .map(|x| x.2)
                .unwrap_or("")
        };
        macro_rules! sub {
            ($field:ident) => {{
                let (n, m) = names(&t.$field, ty(stringify!($field)))?;
                let tp = node
                    .create_topic(&n, m, &qos_of(&t.$field.qos))
                    .map_err(dds(format!("topic {}", t.$field.name)))?;
                node.create_subscription(&tp, Some(qos_of(&t.$field.qos)))
                    .map_err(dds(format!("subscription {}", t.$field.name)))?
            }};
        }
        macro_rules! publ {
            ($field:ident) => {{
                let (n, m) = names(&t.$field, ty(stringify!($field)))?;
                let tp = node
                    .create_topic(&n, m, &qos_of(&t.$field.qos))
                    .map_err(dds(format!("topic {}", t.$field.name)))?;
                node.create_publisher(&tp, Some(qos_of(&t.$field.qos)))
                    .map_err(dds(format!("publisher {}", t.$field.name)))?
            }};
        }
        let joint_states = sub!(joint_states);
        let odometry = sub!(odometry);
        let wrench = sub!(wrench);
        let clamp = sub!(clamp_switch);
        let gestures = sub!(gestures);
        let human_pose = sub!(human_pose);
        let arm_torque = publ!(arm_torque);
        let base_twist = publ!(base_twist);
        let hand = publ!(hand);
        let status = publ!(status);
        let twist_stop = Some(TwistStop {
            publisher: publ!(base_twist),
        });
        let diagnostics = Some(crate::diagnostics::Publishers {
            tree: publ!(tree),
            tree_description: publ!(tree_description),
            health: publ!(diagnostics),
        });
        let command_topics = vec![
            (
                arm_torque.guid(),
                t.arm_torque.name.clone(),
                BTreeSet::new(),
            ),
            (
                base_twist.guid(),
                t.base_twist.name.clone(),
                BTreeSet::new(),
            ),
            (hand.guid(), t.hand.name.clone(), BTreeSet::new()),
        ];
        let s = &cfg.staleness;
        let skew = ns(s.stamp_skew_s);
        let inputs = [
            &t.joint_states,
            &t.odometry,
            &t.wrench,
            &t.clamp_switch,
            &t.gestures,
            &t.human_pose,
        ];
        let cap = |i: usize| inputs[i].qos.depth as usize;
        Ok(Self {
            ctx,
            _node: node,
            twist_stop,
            joint_states,
            odometry,
            wrench,
            clamp,
            gestures,
            human_pose,
            arm_torque,
            base_twist,
            hand,
            status,
            diagnostics,
            mapper: JointMapper::new(&cfg.arm_joint_names),
            codes: cfg.gesture_codes.clone(),
            inputs: std::array::from_fn(|i| Input {
                role: INPUT_ROLES[i],
                topic: inputs[i].name.clone(),
                cap: cap(i),
                writers: Writers::default(),
            }),
            policy: cfg.multiple_writers,
            js: Staged::new(StampGate::new(ns(s.joint_states_s), skew), cap(JS)),
            odom: Staged::new(StampGate::new(ns(s.odometry_s), skew), cap(ODOM)),
            ft: Staged::new(StampGate::new(ns(s.wrench_s), skew), cap(FT)),
            pose: Staged::new(StampGate::new(ns(s.human_pose_s), skew), cap(POSE)),
            counters: Counters::default(),
            latest: Latest::default(),
            conflicts: Vec::new(),
            conflicts_reported: 0,
            command_topics,
            taken: 0,
            checked: 0,
            check_cap: cap(JS) + cap(ODOM) + cap(FT) + cap(POSE),
        })
    }

    /// Drain every subscription, then read the cycle's time from `clock` (the robot's clock, the
    /// stamps' clock) and check the stamps against it: every sample checked was received before
    /// the time it is checked at. Returns that time.
    pub fn poll(&mut self, clock: impl FnOnce() -> u64) -> u64 {
        self.begin_poll();
        self.take_others();
        self.take_joint_states();
        let now = clock();
        self.gate_joint_states(Some(now));
        self.gate_others(now);
        now
    }

    /// Drain every subscription on the joint states' clock (trigger `JointStates`): the other
    /// streams first, then the joint states, whose newest accepted stamp is the cycle's time, and
    /// the others are checked against it (so a sample taken is one received before the joint
    /// state that sets the time). Returns that time, or `None` before any joint state was
    /// accepted.
    pub fn poll_on_joint_states(&mut self) -> Option<u64> {
        self.begin_poll();
        self.take_others();
        self.take_joint_states();
        self.gate_joint_states(None);
        let now = self.latest.arm.map(|a| a.stamp_ns);
        match now {
            Some(n) => self.gate_others(n),
            None => {
                // No time yet: what came before the first joint state is not checked, not kept.
                self.odom.samples.clear();
                self.ft.samples.clear();
                self.pose.samples.clear();
            }
        }
        now
    }

    /// Wake `poll` when a joint state arrives (trigger `JointStates`).
    pub fn register_joint_states(
        &mut self,
        registry: &mio::Registry,
        token: mio::Token,
    ) -> std::io::Result<()> {
        registry.register(&mut self.joint_states, token, mio::Interest::READABLE)
    }

    fn begin_poll(&mut self) {
        self.taken = 0;
        self.checked = 0;
        self.latest.gestures.clear();
        self.latest.wrench_received_ns = None;
        self.latest.new_arm = false;
    }

    fn take_joint_states(&mut self) {
        let (mapper, st) = (&self.mapper, &mut self.js);
        take(
            &self.joint_states,
            false,
            &mut self.inputs[JS],
            &mut self.taken,
            self.policy,
            &mut self.counters,
            &mut self.conflicts,
            |m, _, c| {
                let s = mapper.map(&m.0)?;
                st.push(s.stamp_ns, s, "joint_states", c);
                Ok(())
            },
        );
    }

    fn take_others(&mut self) {
        let (policy, c, k) = (self.policy, &mut self.counters, &mut self.conflicts);
        let tk = &mut self.taken;
        let [_, i_odom, i_ft, i_clamp, i_gest, i_pose] = &mut self.inputs;
        let (odom, ft, pose, latest) = (
            &mut self.odom,
            &mut self.ft,
            &mut self.pose,
            &mut self.latest,
        );
        take(
            &self.odometry,
            false,
            i_odom,
            tk,
            policy,
            c,
            k,
            |m, _, c| {
                let s = inputs::odometry(&m.0)?;
                odom.push(s.stamp_ns, s, "odometry", c);
                Ok(())
            },
        );
        take(&self.wrench, false, i_ft, tk, policy, c, k, |m, info, c| {
            let (t, w) = inputs::wrench(&m.0)?;
            let received = info
                .received_timestamp()
                .map(|r| r.to_nanos().max(0) as u64);
            ft.push(t, (w, received), "wrench", c);
            Ok(())
        });
        take(&self.clamp, true, i_clamp, tk, policy, c, k, |m, _, _| {
            latest.clamp_closed = Some(m.data);
            Ok(())
        });
        take(&self.gestures, true, i_gest, tk, policy, c, k, |m, _, _| {
            let g = inputs::gesture(&m.0, &self.codes)?;
            if latest.gestures.len() < 8 {
                latest.gestures.push(g);
            }
            Ok(())
        });
        take(
            &self.human_pose,
            false,
            i_pose,
            tk,
            policy,
            c,
            k,
            |m, _, c| {
                let (t, p, q) = inputs::pose(&m.0)?;
                pose.push(t, (p, q), "human_pose", c);
                Ok(())
            },
        );
        if policy == MultipleWriters::Fault && i_clamp.writers.conflict.is_some() {
            // Two switch drivers: the switch reads open (conjoined mode ends into the hold).
            latest.clamp_closed = Some(false);
        }
    }

    fn gate_joint_states(&mut self, now_ns: Option<u64>) {
        let latest = &mut self.latest;
        let st = &mut self.js;
        self.checked += st.samples.len();
        for (stamp, s) in st.samples.drain(..) {
            let r = st.gate.check(stamp, now_ns.unwrap_or(stamp));
            if r.is_ok() {
                latest.arm = Some(s);
                latest.new_arm = true;
            }
            self.counters.count("joint_states", &r);
        }
    }

    fn gate_others(&mut self, now_ns: u64) {
        let (c, latest, k) = (&mut self.counters, &mut self.latest, &mut self.checked);
        gate(&mut self.odom, "odometry", now_ns, c, k, |_, s| {
            latest.base = Some(s)
        });
        gate(&mut self.ft, "wrench", now_ns, c, k, |t, (w, received)| {
            latest.wrench = Some((t, w));
            latest.wrench_received_ns = received;
        });
        gate(&mut self.pose, "human_pose", now_ns, c, k, |t, (p, q)| {
            latest.human_pose = Some((t, p, q))
        });
    }

    /// Messages the last poll took, every topic together (at most [`Link::take_bound`]).
    pub fn taken_last_poll(&self) -> usize {
        self.taken
    }

    /// Stamped samples the last poll checked against the cycle's time, every topic together (at
    /// most [`Link::check_bound`]): the rest of what it took was superseded or refused before.
    pub fn checked_last_poll(&self) -> usize {
        self.checked
    }

    /// The most messages a poll takes: `DRAIN_FACTOR` (16) times each input topic's depth,
    /// whatever the drivers' rates.
    pub fn take_bound(&self) -> usize {
        self.inputs.iter().map(|i| i.cap * DRAIN_FACTOR).sum()
    }

    /// The most stamped samples a poll checks: the stamped topics' depths (the staging
    /// capacity at creation), whatever the drivers' rates.
    pub fn check_bound(&self) -> usize {
        self.check_cap
    }

    /// The staging buffers' capacity (fixed at creation: the depths).
    pub fn staging_capacity(&self) -> usize {
        self.js.samples.capacity()
            + self.odom.samples.capacity()
            + self.ft.samples.capacity()
            + self.pose.samples.capacity()
    }

    /// The first and the last sequence numbers taken of an input topic's current writer.
    pub fn sequence_span(&self, role: &str) -> Option<(i64, i64)> {
        self.inputs
            .iter()
            .find(|i| i.role == role)
            .and_then(|i| i.writers.span)
    }

    /// How many writers each input topic has had (by role), from the samples' identities.
    pub fn writers_seen(&self) -> [(&'static str, u32); 6] {
        std::array::from_fn(|i| (self.inputs[i].role, self.inputs[i].writers.distinct))
    }

    /// The publisher the watchdog thread stops the base with (once; `None` after).
    pub fn take_twist_stop(&mut self) -> Option<TwistStop> {
        self.twist_stop.take()
    }

    /// The diagnostics' publishers (the tree, its description, the health; once, `None` after).
    pub fn take_diagnostics(&mut self) -> Option<crate::diagnostics::Publishers> {
        self.diagnostics.take()
    }

    /// The watch of the discovery events (QoS mismatches on our subscriptions, the readers our
    /// command publishers matched). Make it before the peers can match (right after
    /// [`Link::new`]): events are not kept for a watch made later.
    pub fn discovery(&self) -> Discovery {
        let t: Vec<&str> = self.inputs.iter().map(|i| i.topic.as_str()).collect();
        let g = |i: usize, guid| (guid, INPUT_ROLES[i], t[i].to_string());
        Discovery {
            listener: self.ctx.domain_participant().status_listener(),
            readers: vec![
                g(JS, self.joint_states.guid()),
                g(ODOM, self.odometry.guid()),
                g(FT, self.wrench.guid()),
                g(CLAMP, self.clamp.guid()),
                g(GEST, self.gestures.guid()),
                g(POSE, self.human_pose.guid()),
            ],
            commands: self.command_topics.clone(),
        }
    }

    /// Publish the arm torques (N m, the Panda's joint order; gravity excluded: the robot adds it).
    pub fn publish_torque(&self, tau: &[f64; 7]) -> Result<(), Ros2Error> {
        let m = Float64MultiArray {
            layout: MultiArrayLayout {
                dim: vec![MultiArrayDimension {
                    label: "joint".into(),
                    size: 7,
                    stride: 7,
                }],
                data_offset: 0,
            },
            data: tau.to_vec(),
        };
        self.arm_torque.publish(m).map_err(dds("arm torque"))
    }

    /// Publish the base twist, body frame (m/s, rad/s).
    pub fn publish_twist(&self, vx: f64, vy: f64, wz: f64) -> Result<(), Ros2Error> {
        let m = Twist {
            linear: Vector3 {
                x: vx,
                y: vy,
                z: 0.0,
            },
            angular: Vector3 {
                x: 0.0,
                y: 0.0,
                z: wz,
            },
        };
        self.base_twist.publish(m).map_err(dds("base twist"))
    }

    /// Publish the hand closure (0 open .. 1 closed).
    pub fn publish_hand(&self, closure: f64) -> Result<(), Ros2Error> {
        self.hand
            .publish(Float64Msg { data: closure })
            .map_err(dds("hand"))
    }

    /// Publish the status line.
    pub fn publish_status(&self, text: &str) -> Result<(), Ros2Error> {
        self.status
            .publish(StringMsg { data: text.into() })
            .map_err(dds("status"))
    }
}
