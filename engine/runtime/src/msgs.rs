//! The standard ROS 2 messages the recording uses, as serde structs for CDR, with their `ros2msg`
//! definitions (field for field the `.msg` files of ROS 2 Jazzy; comments and constants omitted).

use serde::{Deserialize, Serialize};

/// builtin_interfaces/msg/Time.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds.
    pub nanosec: u32,
}

impl Time {
    /// From ns.
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: (ns / 1_000_000_000) as i32,
            nanosec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// std_msgs/msg/Header.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Header {
    /// Stamp.
    pub stamp: Time,
    /// Frame.
    pub frame_id: String,
}

/// sensor_msgs/msg/JointState.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct JointState {
    /// Header.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions (m, rad).
    pub position: Vec<f64>,
    /// Velocities.
    pub velocity: Vec<f64>,
    /// Efforts (N m).
    pub effort: Vec<f64>,
}

/// geometry_msgs/msg/Vector3 (also Point).
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// geometry_msgs/msg/Quaternion.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

/// geometry_msgs/msg/Wrench.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Wrench {
    /// Force (N).
    pub force: Vector3,
    /// Torque (N m).
    pub torque: Vector3,
}

/// geometry_msgs/msg/WrenchStamped.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct WrenchStamped {
    /// Header.
    pub header: Header,
    /// Wrench.
    pub wrench: Wrench,
}

/// geometry_msgs/msg/Twist.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct Twist {
    /// m/s.
    pub linear: Vector3,
    /// rad/s.
    pub angular: Vector3,
}

/// geometry_msgs/msg/Pose.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Pose {
    /// m.
    pub position: Vector3,
    /// Unit quaternion.
    pub orientation: Quaternion,
}

/// geometry_msgs/msg/PoseStamped.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PoseStamped {
    /// Header.
    pub header: Header,
    /// Pose.
    pub pose: Pose,
}

/// std_msgs/msg/MultiArrayDimension.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MultiArrayDimension {
    /// Label.
    pub label: String,
    /// Size.
    pub size: u32,
    /// Stride.
    pub stride: u32,
}

/// std_msgs/msg/MultiArrayLayout.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct MultiArrayLayout {
    /// Dimensions.
    pub dim: Vec<MultiArrayDimension>,
    /// Offset.
    pub data_offset: u32,
}

/// std_msgs/msg/Float64MultiArray.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Float64MultiArray {
    /// Layout.
    pub layout: MultiArrayLayout,
    /// Data.
    pub data: Vec<f64>,
}

/// std_msgs/msg/Bool.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct BoolMsg {
    /// Value.
    pub data: bool,
}

/// std_msgs/msg/Float64.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct Float64Msg {
    /// Value.
    pub data: f64,
}

/// geometry_msgs/msg/PoseWithCovariance.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PoseWithCovariance {
    /// Pose.
    pub pose: Pose,
    /// Row-major 6 x 6 covariance (a fixed array of 36 on the wire: nested arrays, no length).
    pub covariance: [[f64; 6]; 6],
}

/// geometry_msgs/msg/TwistWithCovariance.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TwistWithCovariance {
    /// Twist.
    pub twist: Twist,
    /// Row-major 6 x 6 covariance.
    pub covariance: [[f64; 6]; 6],
}

/// nav_msgs/msg/Odometry.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Odometry {
    /// Header (`frame_id`: the odometry frame).
    pub header: Header,
    /// The body frame of the twist.
    pub child_frame_id: String,
    /// `odom_from_base`.
    pub pose: PoseWithCovariance,
    /// The velocity in `child_frame_id`.
    pub twist: TwistWithCovariance,
}

/// std_msgs/msg/String.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct StringMsg {
    /// Text.
    pub data: String,
}

/// diagnostic_msgs/msg/KeyValue.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct KeyValue {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// diagnostic_msgs/msg/DiagnosticStatus.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct DiagnosticStatus {
    /// `OK` 0, `WARN` 1, `ERROR` 2, `STALE` 3.
    pub level: u8,
    /// What is reported on (a node's path, a part of the backend).
    pub name: String,
    /// A short text.
    pub message: String,
    /// The hardware, if any.
    pub hardware_id: String,
    /// Key values.
    pub values: Vec<KeyValue>,
}

/// diagnostic_msgs/msg/DiagnosticArray.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct DiagnosticArray {
    /// Header.
    pub header: Header,
    /// One status per thing reported on.
    pub status: Vec<DiagnosticStatus>,
}

const SEP: &str =
    "================================================================================\n";
const TIME: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
const HEADER: &str = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
const VECTOR3: &str = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";
const POINT: &str = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";
const QUAT: &str =
    "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";

/// The `ros2msg` schema text of a type (the type's fields, then each dependency).
pub fn schema(ty: &str) -> String {
    let deps = |main: &str, parts: &[&str]| {
        let mut s = main.to_string();
        for p in parts {
            s.push_str(SEP);
            s.push_str(p);
        }
        s
    };
    match ty {
        "sensor_msgs/msg/JointState" => deps(
            "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n",
            &[HEADER, TIME],
        ),
        "geometry_msgs/msg/WrenchStamped" => deps(
            "std_msgs/Header header\ngeometry_msgs/Wrench wrench\n",
            &[
                HEADER,
                TIME,
                "MSG: geometry_msgs/Wrench\ngeometry_msgs/Vector3 force\ngeometry_msgs/Vector3 torque\n",
                VECTOR3,
            ],
        ),
        "geometry_msgs/msg/Twist" => deps(
            "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
            &[VECTOR3],
        ),
        "geometry_msgs/msg/PoseStamped" => deps(
            "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
            &[
                HEADER,
                TIME,
                "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
                POINT,
                QUAT,
            ],
        ),
        "std_msgs/msg/Float64MultiArray" => deps(
            "std_msgs/MultiArrayLayout layout\nfloat64[] data\n",
            &[
                "MSG: std_msgs/MultiArrayLayout\nstd_msgs/MultiArrayDimension[] dim\nuint32 data_offset\n",
                "MSG: std_msgs/MultiArrayDimension\nstring label\nuint32 size\nuint32 stride\n",
            ],
        ),
        "std_msgs/msg/String" => "string data\n".to_string(),
        "std_msgs/msg/Bool" => "bool data\n".to_string(),
        "std_msgs/msg/Float64" => "float64 data\n".to_string(),
        "nav_msgs/msg/Odometry" => deps(
            "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
            &[
                HEADER,
                TIME,
                "MSG: geometry_msgs/PoseWithCovariance\ngeometry_msgs/Pose pose\nfloat64[36] covariance\n",
                "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
                POINT,
                QUAT,
                "MSG: geometry_msgs/TwistWithCovariance\ngeometry_msgs/Twist twist\nfloat64[36] covariance\n",
                "MSG: geometry_msgs/Twist\ngeometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
                VECTOR3,
            ],
        ),
        "diagnostic_msgs/msg/DiagnosticArray" => deps(
            "std_msgs/Header header\ndiagnostic_msgs/DiagnosticStatus[] status\n",
            &[
                HEADER,
                TIME,
                "MSG: diagnostic_msgs/DiagnosticStatus\nbyte level\nstring name\nstring message\nstring hardware_id\ndiagnostic_msgs/KeyValue[] values\n",
                "MSG: diagnostic_msgs/KeyValue\nstring key\nstring value\n",
            ],
        ),
        _ => String::new(),
    }
}

/// CDR (little endian) with the 4-byte encapsulation header, as ROS 2 puts on the wire and in bags.
pub fn cdr<T: Serialize>(msg: &T) -> Result<Vec<u8>, cdr_encoding::Error> {
    let body = cdr_encoding::to_vec::<T, byteorder::LittleEndian>(msg)?;
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
    out.extend_from_slice(&body);
    Ok(out)
}
