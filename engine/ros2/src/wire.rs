//! Bounded decoding of the incoming messages: the same CDR layout as the standard types
//! (`mocaman_runtime::msgs`), but a sequence longer than [`MAX_ELEMENTS`] or a string longer than
//! [`MAX_STRING_BYTES`] is refused while decoding, before its elements are built: a misbehaving
//! driver's JointState with 10^5 joints or a 1 MB frame id costs the control loop a few length
//! reads and no allocation beyond the limit, and is counted as
//! [`Reject::Oversized`](crate::inputs::Reject::Oversized).
//!
//! The limits are far above what MOCA's drivers send (a Panda and its hand: 9 joints; frame ids of
//! a few tens of bytes).

use mocaman_runtime::msgs::{
    Header, JointState, Odometry, Pose, PoseStamped, PoseWithCovariance, StringMsg, Time,
    TwistWithCovariance, Wrench, WrenchStamped,
};
use serde::Deserialize;
use serde::de::{self, DeserializeSeed, Deserializer, SeqAccess, Visitor};
use std::cell::Cell;
use std::fmt;
use std::marker::PhantomData;

/// The longest sequence accepted (joint names, positions, ...).
pub const MAX_ELEMENTS: usize = 64;
/// The longest string accepted (bytes): joint names, frame ids, gestures.
pub const MAX_STRING_BYTES: usize = 256;

thread_local! {
    static OVERSIZED: Cell<bool> = const { Cell::new(false) };
}

/// Whether the last decoding on this thread was refused for a size over the limits (and clear it).
pub fn take_oversized() -> bool {
    OVERSIZED.with(|c| c.replace(false))
}

fn oversized<E: de::Error>(what: &str, n: usize, max: usize) -> E {
    OVERSIZED.with(|c| c.set(true));
    E::custom(format_args!("oversized {what}: {n} > {max}"))
}

/// A string of at most [`MAX_STRING_BYTES`].
#[derive(Clone, Copy)]
struct BStr;

impl<'de> DeserializeSeed<'de> for BStr {
    type Value = String;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<String, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = String;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "a string of at most {MAX_STRING_BYTES} bytes")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<String, E> {
                if v.len() > MAX_STRING_BYTES {
                    return Err(oversized("string", v.len(), MAX_STRING_BYTES));
                }
                Ok(v.to_owned())
            }
        }
        d.deserialize_str(V)
    }
}

/// A sequence of at most [`MAX_ELEMENTS`], each decoded with `S`.
#[derive(Clone, Copy)]
struct BSeq<S>(S);

impl<'de, S: DeserializeSeed<'de> + Copy> DeserializeSeed<'de> for BSeq<S> {
    type Value = Vec<S::Value>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        struct V<S>(S);
        impl<'de, S: DeserializeSeed<'de> + Copy> Visitor<'de> for V<S> {
            type Value = Vec<S::Value>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "a sequence of at most {MAX_ELEMENTS} elements")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
                if let Some(n) = a.size_hint()
                    && n > MAX_ELEMENTS
                {
                    return Err(oversized("sequence", n, MAX_ELEMENTS));
                }
                let mut out = Vec::with_capacity(a.size_hint().unwrap_or(0));
                while let Some(x) = a.next_element_seed(self.0)? {
                    if out.len() == MAX_ELEMENTS {
                        return Err(oversized("sequence", MAX_ELEMENTS + 1, MAX_ELEMENTS));
                    }
                    out.push(x);
                }
                Ok(out)
            }
        }
        d.deserialize_seq(V(self.0))
    }
}

/// A fixed-size value decoded as usual.
struct Plain<T>(PhantomData<T>);

impl<T> Clone for Plain<T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<T> Copy for Plain<T> {}

impl<'de, T: Deserialize<'de>> DeserializeSeed<'de> for Plain<T> {
    type Value = T;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<T, D::Error> {
        T::deserialize(d)
    }
}

fn plain<T>() -> Plain<T> {
    Plain(PhantomData)
}

/// A message type of `msgs` decoded with bounded fields: `$wrap(pub $msg)`, fields in CDR order.
macro_rules! bounded {
    ($(#[$doc:meta])* $wrap:ident, $msg:ident, { $($field:ident: $seed:expr),* $(,)? }) => {
        $(#[$doc])*
        #[derive(Clone, Debug, PartialEq)]
        pub struct $wrap(pub $msg);

        impl<'de> Deserialize<'de> for $wrap {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                struct V;
                impl<'de> Visitor<'de> for V {
                    type Value = $wrap;
                    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                        f.write_str(stringify!($msg))
                    }
                    fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<$wrap, A::Error> {
                        $(
                            let $field = a.next_element_seed($seed)?.ok_or_else(|| {
                                de::Error::custom(concat!("missing field ", stringify!($field)))
                            })?;
                        )*
                        Ok($wrap($msg { $($field),* }))
                    }
                }
                const FIELDS: &[&str] = &[$(stringify!($field)),*];
                d.deserialize_struct(stringify!($msg), FIELDS, V)
            }
        }
    };
}

bounded!(
    /// std_msgs/Header with a bounded frame id.
    HeaderIn, Header, { stamp: plain::<Time>(), frame_id: BStr }
);

#[derive(Clone, Copy)]
struct HeaderSeed;

impl<'de> DeserializeSeed<'de> for HeaderSeed {
    type Value = Header;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Header, D::Error> {
        HeaderIn::deserialize(d).map(|h| h.0)
    }
}

bounded!(
    /// sensor_msgs/JointState, bounded.
    JointStateIn, JointState, {
        header: HeaderSeed,
        name: BSeq(BStr),
        position: BSeq(plain::<f64>()),
        velocity: BSeq(plain::<f64>()),
        effort: BSeq(plain::<f64>()),
    }
);

bounded!(
    /// nav_msgs/Odometry, bounded.
    OdometryIn, Odometry, {
        header: HeaderSeed,
        child_frame_id: BStr,
        pose: plain::<PoseWithCovariance>(),
        twist: plain::<TwistWithCovariance>(),
    }
);

bounded!(
    /// geometry_msgs/WrenchStamped, bounded.
    WrenchStampedIn, WrenchStamped, { header: HeaderSeed, wrench: plain::<Wrench>() }
);

bounded!(
    /// geometry_msgs/PoseStamped, bounded.
    PoseStampedIn, PoseStamped, { header: HeaderSeed, pose: plain::<Pose>() }
);

bounded!(
    /// std_msgs/String, bounded.
    StringIn, StringMsg, { data: BStr }
);

#[cfg(test)]
mod tests {
    use super::*;
    use byteorder::LittleEndian;
    use mocaman_runtime::msgs::{Quaternion, Twist, Vector3};

    fn v3(x: f64) -> Vector3 {
        Vector3 { x, y: 0.0, z: 0.0 }
    }

    fn header(frame: usize) -> Header {
        Header {
            stamp: Time::from_ns(7),
            frame_id: "f".repeat(frame),
        }
    }

    fn js(n: usize, frame: usize) -> JointState {
        JointState {
            header: header(frame),
            name: (0..n).map(|i| format!("j{i}")).collect(),
            position: vec![0.5; n],
            velocity: vec![0.0; n],
            effort: vec![],
        }
    }

    fn decode<T: for<'de> Deserialize<'de>>(m: &impl serde::Serialize) -> Result<T, String> {
        let bytes = cdr_encoding::to_vec::<_, LittleEndian>(m).map_err(|e| e.to_string())?;
        cdr_encoding::from_bytes::<T, LittleEndian>(&bytes)
            .map(|x| x.0)
            .map_err(|e| e.to_string())
    }

    #[test]
    fn within_the_limits_the_standard_types_decode_unchanged() {
        let m = js(9, 20);
        assert_eq!(decode::<JointStateIn>(&m).map(|x| x.0), Ok(m));
        assert!(!take_oversized());
        let mut o = Odometry {
            header: header(9),
            child_frame_id: "base_link".into(),
            pose: PoseWithCovariance {
                pose: Pose {
                    position: v3(1.5),
                    orientation: Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: 0.0,
                        w: 1.0,
                    },
                },
                covariance: [[0.0; 6]; 6],
            },
            twist: TwistWithCovariance {
                twist: Twist {
                    linear: v3(0.5),
                    angular: v3(0.0),
                },
                covariance: [[0.0; 6]; 6],
            },
        };
        o.twist.covariance[5][5] = 0.25;
        assert_eq!(decode::<OdometryIn>(&o).map(|x| x.0), Ok(o));
        let s = StringMsg {
            data: "fist".into(),
        };
        assert_eq!(decode::<StringIn>(&s).map(|x| x.0), Ok(s));
    }

    #[test]
    fn oversized_messages_are_refused_and_flagged() {
        let e = decode::<JointStateIn>(&js(100_000, 3)).unwrap_err();
        assert!(e.contains("oversized sequence: 65 > 64"), "{e}");
        assert!(take_oversized());
        assert!(!take_oversized(), "the flag clears");
        let e = decode::<JointStateIn>(&js(7, 1 << 20)).unwrap_err();
        assert!(e.contains("oversized string: 1048576 > 256"), "{e}");
        assert!(take_oversized());
        let w = WrenchStamped {
            header: header(MAX_STRING_BYTES + 1),
            wrench: Wrench {
                force: v3(1.0),
                torque: v3(0.0),
            },
        };
        assert!(decode::<WrenchStampedIn>(&w).is_err() && take_oversized());
        // Malformed, not oversized: truncated bytes.
        let bytes = cdr_encoding::to_vec::<_, LittleEndian>(&js(7, 3)).unwrap_or_default();
        let r = cdr_encoding::from_bytes::<JointStateIn, LittleEndian>(&bytes[..bytes.len() / 2]);
        assert!(r.is_err() && !take_oversized());
    }
}
