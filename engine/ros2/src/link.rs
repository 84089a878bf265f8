//! The DDS side: a ROS 2 node (ros2-client on RustDDS) with the configuration's subscriptions and
//! publications, the standard types, the configured QoS; [`Link::poll`] drains every subscription
//! through [`crate::inputs`] and keeps the latest good sample of each stream.

use crate::config::{self, Ros2Config, TopicConfig};
use crate::inputs::{self, ArmSample, BaseSample, Counters, JointMapper, Reject, StampGate};
use mocaman_human::Gesture;
use mocaman_runtime::msgs::{
    BoolMsg, Float64Msg, Float64MultiArray, JointState, MultiArrayDimension, MultiArrayLayout,
    Odometry, PoseStamped, StringMsg, Twist, Vector3, WrenchStamped,
};
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Subscription,
};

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

fn names(t: &TopicConfig, ty: &str) -> Result<(Name, MessageTypeName), String> {
    let (ns, base) = match t.name.rsplit_once('/') {
        Some(("", b)) => ("/", b),
        Some((ns, b)) => (ns, b),
        None => ("/", t.name.as_str()),
    };
    let name = Name::new(ns, base).map_err(|e| format!("topic `{}`: {e:?}", t.name))?;
    let mut parts = ty.split('/');
    let (pkg, _, msg) = (parts.next(), parts.next(), parts.next());
    let (Some(pkg), Some(msg)) = (pkg, msg) else {
        return Err(format!("type `{ty}`"));
    };
    Ok((name, MessageTypeName::new(pkg, msg)))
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
    pub fn publish_zero(&self) -> Result<(), String> {
        self.publisher
            .publish(Twist::default())
            .map_err(|e| format!("base twist (watchdog): {e:?}"))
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

/// Reports a remote writer whose QoS our subscription cannot accept (DDS then delivers nothing).
pub struct QosWatch {
    listener: ros2_client::dds::rustdds::DomainParticipantStatusListener,
    readers: Vec<(ros2_client::dds::rustdds::GUID, &'static str, String)>,
}

impl QosWatch {
    /// The mismatches discovered since the last call: (role, message).
    pub fn poll(&self) -> Vec<(&'static str, String)> {
        use ros2_client::dds::rustdds::dds::statusevents::{
            DomainParticipantStatusEvent as E, StatusEvented,
        };
        let mut out = Vec::new();
        while let Some(ev) = self.listener.try_recv_status() {
            if let E::RemoteWriterQosIncompatible {
                local_reader,
                requested_qos,
                offered_qos,
                ..
            } = ev
                && let Some((_, role, topic)) =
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
        out
    }
}

/// The robot's ROS 2 link.
pub struct Link {
    ctx: Context,
    _node: Node,
    twist_stop: Option<TwistStop>,
    joint_states: Subscription<JointState>,
    odometry: Subscription<Odometry>,
    wrench: Subscription<WrenchStamped>,
    clamp: Subscription<BoolMsg>,
    gestures: Subscription<StringMsg>,
    human_pose: Subscription<PoseStamped>,
    arm_torque: Publisher<Float64MultiArray>,
    base_twist: Publisher<Twist>,
    hand: Publisher<Float64Msg>,
    status: Publisher<StringMsg>,
    mapper: JointMapper,
    codes: std::collections::BTreeMap<String, String>,
    gates: [StampGate; 4],
    /// The counters, by topic role.
    pub counters: Counters,
    /// The latest good samples.
    pub latest: Latest,
    topics: InputTopics,
}

/// The input topics' names, in role order.
struct InputTopics([String; 6]);

/// Take every message of a subscription, validate it with `$body`, count the outcome.
macro_rules! drain {
    ($link:ident, $sub:expr, $role:expr, |$m:ident, $info:ident| $body:expr) => {
        loop {
            match $sub.take() {
                Ok(Some(($m, $info))) => {
                    let r = $body;
                    $link.counters.count($role, &r);
                }
                Ok(None) => break,
                Err(_) => $link.counters.count::<()>($role, &Err(Reject::Undecodable)),
            }
        }
    };
}

fn ns(s: f64) -> u64 {
    (s * 1e9).round() as u64
}

impl Link {
    /// Create the node, its subscriptions and publications, on `domain`.
    pub fn new(cfg: &Ros2Config, domain: u16) -> Result<Self, String> {
        let ctx = Context::with_options(ContextOptions::new().domain_id(domain))
            .map_err(|e| format!("DDS: {e:?}"))?;
        let mut node = ctx
            .new_node(
                NodeName::new("/", &cfg.node_name).map_err(|e| format!("node name: {e:?}"))?,
                NodeOptions::new(),
            )
            .map_err(|e| format!("node: {e:?}"))?;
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
                    .map_err(|e| format!("topic {}: {e:?}", t.$field.name))?;
                node.create_subscription(&tp, Some(qos_of(&t.$field.qos)))
                    .map_err(|e| format!("subscription {}: {e:?}", t.$field.name))?
            }};
        }
        macro_rules! publ {
            ($field:ident) => {{
                let (n, m) = names(&t.$field, ty(stringify!($field)))?;
                let tp = node
                    .create_topic(&n, m, &qos_of(&t.$field.qos))
                    .map_err(|e| format!("topic {}: {e:?}", t.$field.name))?;
                node.create_publisher(&tp, Some(qos_of(&t.$field.qos)))
                    .map_err(|e| format!("publisher {}: {e:?}", t.$field.name))?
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
        let s = &cfg.staleness;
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
            mapper: JointMapper::new(&cfg.arm_joint_names),
            codes: cfg.gesture_codes.clone(),
            gates: [
                StampGate::new(ns(s.joint_states_s)),
                StampGate::new(ns(s.odometry_s)),
                StampGate::new(ns(s.wrench_s)),
                StampGate::new(ns(s.human_pose_s)),
            ],
            counters: Counters::default(),
            latest: Latest::default(),
            topics: InputTopics([
                t.joint_states.name.clone(),
                t.odometry.name.clone(),
                t.wrench.name.clone(),
                t.clamp_switch.name.clone(),
                t.gestures.name.clone(),
                t.human_pose.name.clone(),
            ]),
        })
    }

    /// Drain every subscription at `now_ns` (the robot's clock, the stamps' clock): each message
    /// validated, counted, and the good ones kept as the latest.
    pub fn poll(&mut self, now_ns: u64) {
        self.begin_poll();
        self.drain_joint_states(Some(now_ns));
        self.drain_others(now_ns);
    }

    /// Drain every subscription on the joint states' clock (trigger `JointStates`): the newest
    /// accepted joint state's stamp is the time, and the other streams are checked against it.
    /// Returns that time, or `None` before any joint state was accepted.
    pub fn poll_on_joint_states(&mut self) -> Option<u64> {
        self.begin_poll();
        self.drain_joint_states(None);
        let now = self.latest.arm.map(|a| a.stamp_ns)?;
        self.drain_others(now);
        Some(now)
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
        self.latest.gestures.clear();
        self.latest.wrench_received_ns = None;
        self.latest.new_arm = false;
    }

    fn drain_joint_states(&mut self, now_ns: Option<u64>) {
        let (mapper, gates, latest) = (&self.mapper, &mut self.gates, &mut self.latest);
        drain!(self, self.joint_states, "joint_states", |m, _i| {
            mapper.map(&m).and_then(|s| {
                gates[0].check(s.stamp_ns, now_ns.unwrap_or(s.stamp_ns))?;
                latest.arm = Some(s);
                latest.new_arm = true;
                Ok(())
            })
        });
    }

    fn drain_others(&mut self, now_ns: u64) {
        let (gates, latest, codes) = (&mut self.gates, &mut self.latest, &self.codes);
        drain!(self, self.odometry, "odometry", |m, _i| {
            inputs::odometry(&m).and_then(|s| {
                gates[1].check(s.stamp_ns, now_ns)?;
                latest.base = Some(s);
                Ok(())
            })
        });
        drain!(self, self.wrench, "wrench", |m, info| {
            inputs::wrench(&m).and_then(|(t, w)| {
                gates[2].check(t, now_ns)?;
                latest.wrench = Some((t, w));
                latest.wrench_received_ns = info
                    .received_timestamp()
                    .map(|r| r.to_nanos().max(0) as u64);
                Ok(())
            })
        });
        drain!(self, self.clamp, "clamp_switch", |m, _i| {
            latest.clamp_closed = Some(m.data);
            Ok::<(), Reject>(())
        });
        drain!(self, self.gestures, "gestures", |m, _i| {
            inputs::gesture(&m, codes).map(|g| {
                if latest.gestures.len() < 8 {
                    latest.gestures.push(g);
                }
            })
        });
        drain!(self, self.human_pose, "human_pose", |m, _i| {
            inputs::pose(&m).and_then(|(t, p, q)| {
                gates[3].check(t, now_ns)?;
                latest.human_pose = Some((t, p, q));
                Ok(())
            })
        });
    }

    /// The publisher the watchdog thread stops the base with (once; `None` after).
    pub fn take_twist_stop(&mut self) -> Option<TwistStop> {
        self.twist_stop.take()
    }

    /// The watch of QoS mismatches on our subscriptions (reads the participant's status events;
    /// for a thread other than the control loop's).
    pub fn qos_watch(&self) -> QosWatch {
        let g = |role: &'static str, topic: &str, guid| (guid, role, topic.to_string());
        let t = &self.topics;
        QosWatch {
            listener: self.ctx.domain_participant().status_listener(),
            readers: vec![
                g("joint_states", &t.0[0], self.joint_states.guid()),
                g("odometry", &t.0[1], self.odometry.guid()),
                g("wrench", &t.0[2], self.wrench.guid()),
                g("clamp_switch", &t.0[3], self.clamp.guid()),
                g("gestures", &t.0[4], self.gestures.guid()),
                g("human_pose", &t.0[5], self.human_pose.guid()),
            ],
        }
    }

    /// Publish the arm torques (N m, the Panda's joint order; gravity excluded: the robot adds it).
    pub fn publish_torque(&self, tau: &[f64; 7]) -> Result<(), String> {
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
        self.arm_torque
            .publish(m)
            .map_err(|e| format!("arm torque: {e:?}"))
    }

    /// Publish the base twist, body frame (m/s, rad/s).
    pub fn publish_twist(&self, vx: f64, vy: f64, wz: f64) -> Result<(), String> {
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
        self.base_twist
            .publish(m)
            .map_err(|e| format!("base twist: {e:?}"))
    }

    /// Publish the hand closure (0 open .. 1 closed).
    pub fn publish_hand(&self, closure: f64) -> Result<(), String> {
        self.hand
            .publish(Float64Msg { data: closure })
            .map_err(|e| format!("hand: {e:?}"))
    }

    /// Publish the status line.
    pub fn publish_status(&self, text: &str) -> Result<(), String> {
        self.status
            .publish(StringMsg { data: text.into() })
            .map_err(|e| format!("status: {e:?}"))
    }
}
