//! The recording of a run: MCAP files in the ROS 2 layout (CDR-encoded standard messages with
//! their `ros2msg` schemas) plus the `metadata.yaml` that makes the folder a rosbag2 bag, so it
//! opens with `ros2 bag`, PyPI `rosbags` and Foxglove.
//!
//! Topics, at the tree's 100 Hz: `/joint_states` (base x, y, yaw and the arm; effort = commanded
//! arm torque), `/ft_sensor/wrench` (raw, sensor frame), `/interaction_force` (compensated, world
//! axes, the moment about the sensor's origin), `/cmd_vel` (the base twist), `/ee_pose`, `/ee_pose_desired`, `/human_wrist` (ground
//! truth), `/base_pose` (world), `/arm_torque_cmd`, `/supervisor/mode`, `/tree/active_node`,
//! `/controller/gains` (the gains in effect: K (N/m x3, N m/rad x3), W (10), the corrections'
//! W (10)), `/worker_force` (the force the worker applies at the clamp, world axes: the
//! simulator's ground truth, absent on the robot).
//! Times are the simulator's clock (the run starts at 0).
//!
//! Crash safety: the bag is split, as rosbag2 splits bags, into one complete MCAP file per
//! [`SPLIT_NS`] of simulated time (`NAME_0.mcap`, `NAME_1.mcap`, ...); `metadata.yaml` lists the
//! closed files and is replaced (write, then rename) each time one closes. A run killed at any
//! point leaves a bag that reads up to its last closed file; a normal end, or Ctrl-C (which ends
//! the loop), closes the last one.

pub use crate::error::RecordError;
use crate::msgs::*;
use crate::tick::Tick;
use mocaman_robot::Se3;
use nalgebra::UnitQuaternion;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The topics: (name, type).
pub const TOPICS: &[(&str, &str)] = &[
    ("/joint_states", "sensor_msgs/msg/JointState"),
    ("/ft_sensor/wrench", "geometry_msgs/msg/WrenchStamped"),
    ("/interaction_force", "geometry_msgs/msg/WrenchStamped"),
    ("/cmd_vel", "geometry_msgs/msg/Twist"),
    ("/ee_pose", "geometry_msgs/msg/PoseStamped"),
    ("/ee_pose_desired", "geometry_msgs/msg/PoseStamped"),
    ("/human_wrist", "geometry_msgs/msg/PoseStamped"),
    ("/base_pose", "geometry_msgs/msg/PoseStamped"),
    ("/arm_torque_cmd", "std_msgs/msg/Float64MultiArray"),
    ("/supervisor/mode", "std_msgs/msg/String"),
    ("/tree/active_node", "std_msgs/msg/String"),
    ("/controller/gains", "std_msgs/msg/Float64MultiArray"),
    ("/worker_force", "geometry_msgs/msg/WrenchStamped"),
];

/// The topic of the property violations (added at the first one).
pub const PROPERTIES_TOPIC: &str = "/mocaman/properties";

const JOINTS: [&str; 10] = [
    "base_x",
    "base_y",
    "base_yaw",
    "panda_joint1",
    "panda_joint2",
    "panda_joint3",
    "panda_joint4",
    "panda_joint5",
    "panda_joint6",
    "panda_joint7",
];

/// Simulated time per bag file (ns).
pub const SPLIT_NS: u64 = 10_000_000_000;

/// A closed file of the bag.
#[derive(Clone, Debug, PartialEq)]
struct ClosedFile {
    name: String,
    start_ns: u64,
    end_ns: u64,
    messages: u64,
    /// Messages per topic in this and the earlier files.
    topic_counts: Vec<u64>,
}

/// A topic of the bag beyond [`TOPICS`] (a backend's own: the ROS 2 backend's inputs and
/// commands as they crossed the wire): its name, type and `ros2msg` schema.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtraTopic {
    /// Name.
    pub name: String,
    /// ROS type (`sensor_msgs/msg/JointState`).
    pub ty: String,
    /// The `ros2msg` schema text.
    pub schema: String,
}

fn channel(
    w: &mut mcap::Writer<BufWriter<File>>,
    dir: &Path,
    topic: &str,
    ty: &str,
    text: &str,
) -> Result<u16, RecordError> {
    let sid = w
        .add_schema(ty, "ros2msg", text.as_bytes())
        .map_err(io(dir, "schema"))?;
    w.add_channel(sid, topic, "cdr", &BTreeMap::new())
        .map_err(io(dir, "channel"))
}

/// Writes a run's bag.
pub struct Recorder {
    dir: PathBuf,
    stem: String,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    extra: Vec<ExtraTopic>,
    channels: Vec<u16>,
    counts: Vec<u64>,
    sequence: u32,
    closed: Vec<ClosedFile>,
    file_start_ns: Option<u64>,
    file_messages: u64,
    last_ns: u64,
}

fn io<'a, E: std::fmt::Display>(
    path: &'a Path,
    what: &'static str,
) -> impl Fn(E) -> RecordError + 'a {
    move |e| RecordError::Io {
        path: path.display().to_string(),
        what,
        message: e.to_string(),
    }
}

fn pose(t: &Se3) -> Pose {
    // A pose with no measurement (NaN) is recorded as NaN: `from_matrix` would never converge.
    let q = if t.rot.iter().all(|v| v.is_finite()) {
        UnitQuaternion::from_matrix(&t.rot).into_inner()
    } else {
        nalgebra::Quaternion::new(f64::NAN, f64::NAN, f64::NAN, f64::NAN)
    };
    Pose {
        position: Vector3 {
            x: t.trans.x,
            y: t.trans.y,
            z: t.trans.z,
        },
        orientation: Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}

impl Recorder {
    /// Create the bag folder `dir` (it must not exist or be empty).
    pub fn create(dir: &Path) -> Result<Self, RecordError> {
        if dir.exists()
            && std::fs::read_dir(dir)
                .map(|mut d| d.next().is_some())
                .unwrap_or(true)
        {
            return Err(RecordError::NotEmpty(dir.display().to_string()));
        }
        std::fs::create_dir_all(dir).map_err(io(dir, "cannot create the recording folder"))?;
        let stem = dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into());
        let mut r = Self {
            dir: dir.to_path_buf(),
            stem,
            writer: None,
            extra: Vec::new(),
            channels: Vec::new(),
            counts: vec![0; TOPICS.len()],
            sequence: 0,
            closed: Vec::new(),
            file_start_ns: None,
            file_messages: 0,
            last_ns: 0,
        };
        r.open_file()?;
        r.write_metadata()?;
        Ok(r)
    }

    /// The MCAP files written so far (closed ones and the open one), in order.
    pub fn file_names(&self) -> Vec<String> {
        (0..=self.closed.len()).map(|i| self.file_name(i)).collect()
    }

    fn file_name(&self, index: usize) -> String {
        format!("{}_{index}.mcap", self.stem)
    }

    fn open_file(&mut self) -> Result<(), RecordError> {
        let name = self.file_name(self.closed.len());
        let path = self.dir.join(&name);
        let file = File::create(&path).map_err(io(&path, "cannot create the MCAP file"))?;
        let mut writer = mcap::WriteOptions::new()
            .compression(None)
            .profile("ros2")
            .library("mocaman")
            .create(BufWriter::new(file))
            .map_err(io(&path, "cannot start the MCAP file"))?;
        self.channels.clear();
        let extra = self
            .extra
            .iter()
            .map(|t| (t.name.as_str(), t.ty.as_str(), t.schema.clone()));
        for (topic, ty, text) in TOPICS.iter().map(|(n, t)| (*n, *t, schema(t))).chain(extra) {
            self.channels
                .push(channel(&mut writer, &self.dir, topic, ty, &text)?);
        }
        self.writer = Some(writer);
        self.file_start_ns = None;
        self.file_messages = 0;
        Ok(())
    }

    /// Add a topic beyond [`TOPICS`] (from now on, and in every later file of the bag); its index
    /// for [`Recorder::put_cdr`].
    pub fn add_topic(&mut self, topic: ExtraTopic) -> Result<usize, RecordError> {
        let Some(w) = self.writer.as_mut() else {
            return Err(RecordError::Closed);
        };
        self.channels.push(channel(
            w,
            &self.dir,
            &topic.name,
            &topic.ty,
            &topic.schema,
        )?);
        self.extra.push(topic);
        self.counts.push(0);
        Ok(self.channels.len() - 1)
    }

    /// Write a property violation (`name at t s: why; what its propositions were`) on
    /// `/mocaman/properties` (std_msgs/msg/String), at `now_ns`. The topic is added at the first
    /// violation: a run without one records exactly the topics it always did.
    pub fn property_violation(&mut self, now_ns: u64, text: &str) -> Result<(), RecordError> {
        let topic = match self.extra.iter().position(|t| t.name == PROPERTIES_TOPIC) {
            Some(i) => TOPICS.len() + i,
            None => self.add_topic(ExtraTopic {
                name: PROPERTIES_TOPIC.into(),
                ty: "std_msgs/msg/String".into(),
                schema: schema("std_msgs/msg/String"),
            })?,
        };
        self.put(
            topic,
            now_ns,
            &StringMsg {
                data: text.to_string(),
            },
        )
    }

    /// Write a message already encoded (CDR with its encapsulation header) on topic `topic` (an
    /// index from [`Recorder::add_topic`]), at `log_ns` on the bag's clock, with the MCAP
    /// `sequence` given (what the backend links it by).
    pub fn put_cdr(
        &mut self,
        topic: usize,
        log_ns: u64,
        sequence: u32,
        cdr: &[u8],
    ) -> Result<(), RecordError> {
        let Some(&channel_id) = self.channels.get(topic) else {
            return Err(RecordError::NoTopic(topic));
        };
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: log_ns,
            publish_time: log_ns,
        };
        let Some(w) = self.writer.as_mut() else {
            return Err(RecordError::Closed);
        };
        w.write_to_known_channel(&header, cdr)
            .map_err(io(&self.dir, "write"))?;
        self.counts[topic] += 1;
        self.file_messages += 1;
        Ok(())
    }

    fn close_file(&mut self) -> Result<(), RecordError> {
        if let Some(mut w) = self.writer.take() {
            w.finish().map_err(io(&self.dir, "finish"))?;
            let name = self.file_name(self.closed.len());
            let start = self.file_start_ns.unwrap_or(self.last_ns);
            self.closed.push(ClosedFile {
                name,
                start_ns: start,
                end_ns: self.last_ns,
                messages: self.file_messages,
                topic_counts: self.counts.clone(),
            });
        }
        Ok(())
    }

    fn put<T: serde::Serialize>(
        &mut self,
        topic: usize,
        now_ns: u64,
        msg: &T,
    ) -> Result<(), RecordError> {
        let data = cdr(msg).map_err(RecordError::Encode)?;
        self.sequence = self.sequence.wrapping_add(1);
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[topic],
            sequence: self.sequence,
            log_time: now_ns,
            publish_time: now_ns,
        };
        let Some(w) = self.writer.as_mut() else {
            return Err(RecordError::Closed);
        };
        w.write_to_known_channel(&header, &data)
            .map_err(io(&self.dir, "write"))?;
        self.counts[topic] += 1;
        self.file_messages += 1;
        Ok(())
    }

    /// Record one tick (the caller decides the rate).
    pub fn record(&mut self, t: &Tick, mode: &str, active_node: &str) -> Result<(), RecordError> {
        let now = t.now_ns;
        // A new file every SPLIT_NS: close (complete) the current one first.
        if let Some(start) = self.file_start_ns
            && now >= start + SPLIT_NS
        {
            self.close_file()?;
            self.write_metadata()?;
            self.open_file()?;
        }
        self.file_start_ns.get_or_insert(now);
        self.last_ns = now;
        let h = |frame: &str| Header {
            stamp: Time::from_ns(now),
            frame_id: frame.to_string(),
        };
        let mut effort = vec![0.0; 10];
        effort[3..].copy_from_slice(&t.arm_torque_nm);
        self.put(
            0,
            now,
            &JointState {
                header: h(""),
                name: JOINTS.iter().map(|s| s.to_string()).collect(),
                position: t.q.to_vec(),
                velocity: t.qd.to_vec(),
                effort,
            },
        )?;
        let f = t.ft_raw;
        let v = |a: f64, b: f64, c: f64| Vector3 { x: a, y: b, z: c };
        self.put(
            1,
            now,
            &WrenchStamped {
                header: h("moca_ft_sensor"),
                wrench: Wrench {
                    force: v(f[0], f[1], f[2]),
                    torque: v(f[3], f[4], f[5]),
                },
            },
        )?;
        let (g, gm) = (t.force_world, t.moment_world);
        self.put(
            2,
            now,
            &WrenchStamped {
                header: h("world"),
                wrench: Wrench {
                    force: v(g[0], g[1], g[2]),
                    torque: v(gm[0], gm[1], gm[2]),
                },
            },
        )?;
        let b = t.base_twist;
        self.put(
            3,
            now,
            &Twist {
                linear: v(b[0], b[1], 0.0),
                angular: v(0.0, 0.0, b[2]),
            },
        )?;
        self.put(
            4,
            now,
            &PoseStamped {
                header: h("world"),
                pose: pose(&t.world_from_ee),
            },
        )?;
        self.put(
            5,
            now,
            &PoseStamped {
                header: h("world"),
                pose: pose(&t.world_from_ee_desired),
            },
        )?;
        self.put(
            6,
            now,
            &PoseStamped {
                header: h("world"),
                pose: pose(&t.world_from_wrist),
            },
        )?;
        let (sy, cy) = (t.q[2] * 0.5).sin_cos();
        self.put(
            7,
            now,
            &PoseStamped {
                header: h("world"),
                pose: Pose {
                    position: v(t.q[0], t.q[1], 0.0),
                    orientation: Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: sy,
                        w: cy,
                    },
                },
            },
        )?;
        let layout = MultiArrayLayout {
            dim: vec![MultiArrayDimension {
                label: "panda_joint1..7 (N m)".into(),
                size: 7,
                stride: 7,
            }],
            data_offset: 0,
        };
        self.put(
            8,
            now,
            &Float64MultiArray {
                layout,
                data: t.arm_torque_nm.to_vec(),
            },
        )?;
        self.put(
            9,
            now,
            &StringMsg {
                data: mode.to_string(),
            },
        )?;
        self.put(
            10,
            now,
            &StringMsg {
                data: active_node.to_string(),
            },
        )?;
        let g = &t.gains;
        let dim = |label: &str, size: u32| MultiArrayDimension {
            label: label.into(),
            size,
            stride: size,
        };
        let mut data = Vec::with_capacity(26);
        data.extend_from_slice(&g.stiffness);
        data.extend_from_slice(&g.weights);
        data.extend_from_slice(&g.correction_weights);
        self.put(
            11,
            now,
            &Float64MultiArray {
                layout: MultiArrayLayout {
                    dim: vec![
                        dim("stiffness K: x y z (N/m), rx ry rz (N m/rad)", 6),
                        dim("weights W: base x y yaw, panda_joint1..7", 10),
                        dim("correction weights: base x y yaw, panda_joint1..7", 10),
                    ],
                    data_offset: 0,
                },
                data,
            },
        )?;
        let w = t.human_force_world;
        if w.iter().all(|v| v.is_finite()) {
            self.put(
                12,
                now,
                &WrenchStamped {
                    header: h("world"),
                    wrench: Wrench {
                        force: v(w[0], w[1], w[2]),
                        torque: v(0.0, 0.0, 0.0),
                    },
                },
            )?;
        }
        Ok(())
    }

    /// The metadata of the closed files (a reader takes the messages from the files it lists).
    fn write_metadata(&self) -> Result<(), RecordError> {
        let start = self.closed.first().map(|f| f.start_ns).unwrap_or(0);
        let end = self.closed.last().map(|f| f.end_ns).unwrap_or(0);
        let duration = end.saturating_sub(start);
        let total: u64 = self.closed.iter().map(|f| f.messages).sum();
        let mut y = String::new();
        y.push_str("rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n");
        y.push_str(&format!("  duration:\n    nanoseconds: {duration}\n  starting_time:\n    nanoseconds_since_epoch: {start}\n  message_count: {total}\n"));
        y.push_str("  topics_with_message_count:\n");
        // Per-topic counts of the closed files (the last one carries the running totals).
        let zeros = vec![0; self.counts.len()];
        let per_topic = self.closed.last().map_or(&zeros, |f| &f.topic_counts);
        let extra = self.extra.iter().map(|t| (t.name.as_str(), t.ty.as_str()));
        let all = TOPICS.iter().copied().chain(extra);
        for ((topic, ty), n) in all.zip(per_topic.iter().chain(std::iter::repeat(&0))) {
            y.push_str(&format!("    - topic_metadata:\n        name: {topic}\n        type: {ty}\n        serialization_format: cdr\n        offered_qos_profiles: ''\n      message_count: {n}\n"));
        }
        y.push_str("  compression_format: ''\n  compression_mode: ''\n");
        if self.closed.is_empty() {
            y.push_str("  relative_file_paths: []\n  files: []\n");
        } else {
            y.push_str("  relative_file_paths:\n");
            for f in &self.closed {
                y.push_str(&format!("    - {}\n", f.name));
            }
            y.push_str("  files:\n");
            for f in &self.closed {
                y.push_str(&format!(
                    "    - path: {}\n      starting_time:\n        nanoseconds_since_epoch: {}\n      duration:\n        nanoseconds: {}\n      message_count: {}\n",
                    f.name,
                    f.start_ns,
                    f.end_ns - f.start_ns,
                    f.messages
                ));
            }
        }
        // Write then rename, so a crash never leaves a half-written metadata file.
        let tmp = self.dir.join("metadata.yaml.tmp");
        let mut f = File::create(&tmp).map_err(io(&self.dir, "metadata"))?;
        f.write_all(y.as_bytes())
            .map_err(io(&self.dir, "metadata"))?;
        f.sync_all().ok();
        std::fs::rename(&tmp, self.dir.join("metadata.yaml")).map_err(io(&self.dir, "metadata"))
    }

    /// Close the last file and write the final metadata.
    pub fn finish(mut self) -> Result<PathBuf, RecordError> {
        self.close_file()?;
        self.write_metadata()?;
        Ok(self.dir.clone())
    }
}
