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
}

/// The robot's ROS 2 link.
pub struct Link {
    _node: Node,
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
        let s = &cfg.staleness;
        Ok(Self {
            _node: node,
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
        })
    }

    /// Drain every subscription at `now_ns` (the robot's clock, the stamps' clock): each message
    /// validated, counted, and the good ones kept as the latest.
    pub fn poll(&mut self, now_ns: u64) {
        self.latest.gestures.clear();
        macro_rules! drain {
            ($sub:expr, $role:expr, |$m:ident| $body:expr) => {
                loop {
                    match $sub.take() {
                        Ok(Some(($m, _))) => {
                            let r = $body;
                            self.counters.count($role, &r);
                        }
                        Ok(None) => break,
                        Err(_) => self.counters.count::<()>($role, &Err(Reject::Undecodable)),
                    }
                }
            };
        }
        let (mapper, gates, latest, codes) =
            (&self.mapper, &mut self.gates, &mut self.latest, &self.codes);
        drain!(self.joint_states, "joint_states", |m| {
            mapper.map(&m).and_then(|s| {
                gates[0].check(s.stamp_ns, now_ns)?;
                latest.arm = Some(s);
                Ok(())
            })
        });
        drain!(self.odometry, "odometry", |m| {
            inputs::odometry(&m).and_then(|s| {
                gates[1].check(s.stamp_ns, now_ns)?;
                latest.base = Some(s);
                Ok(())
            })
        });
        drain!(self.wrench, "wrench", |m| {
            inputs::wrench(&m).and_then(|(t, w)| {
                gates[2].check(t, now_ns)?;
                latest.wrench = Some((t, w));
                Ok(())
            })
        });
        drain!(self.clamp, "clamp_switch", |m| {
            latest.clamp_closed = Some(m.data);
            Ok::<(), Reject>(())
        });
        drain!(self.gestures, "gestures", |m| {
            inputs::gesture(&m, codes).map(|g| {
                if latest.gestures.len() < 8 {
                    latest.gestures.push(g);
                }
            })
        });
        drain!(self.human_pose, "human_pose", |m| {
            inputs::pose(&m).and_then(|(t, p, q)| {
                gates[3].check(t, now_ns)?;
                latest.human_pose = Some((t, p, q));
                Ok(())
            })
        });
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
