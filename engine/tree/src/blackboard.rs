//! The typed blackboard: a fixed set of keys declared in the tree, each with one type.
//!
//! Keys are resolved to indices at load time; a tick reads and writes by index and never allocates.

/// The type of a blackboard key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BbType {
    /// `true` / `false`.
    Bool,
    /// A signed integer.
    Int,
    /// A real number.
    Float,
    /// Three reals.
    Vec3,
    /// A pose: position (m) and orientation (unit quaternion `w, x, y, z`), frame given by the key's
    /// documentation (the shipped keys are all `world_from_*`).
    Pose,
}

impl BbType {
    /// All types, in the order of the reference.
    pub const ALL: [BbType; 5] = [
        BbType::Bool,
        BbType::Int,
        BbType::Float,
        BbType::Vec3,
        BbType::Pose,
    ];
    /// Name in task files.
    pub fn name(self) -> &'static str {
        match self {
            BbType::Bool => "Bool",
            BbType::Int => "Int",
            BbType::Float => "Float",
            BbType::Vec3 => "Vec3",
            BbType::Pose => "Pose",
        }
    }
    /// The type called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == name)
    }
}

/// A pose value: `world_from_x` as position and unit quaternion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseValue {
    /// Position (m).
    pub xyz_m: [f64; 3],
    /// Orientation, unit quaternion `[w, x, y, z]`.
    pub quat_wxyz: [f64; 4],
}

/// A blackboard value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// Bool.
    Bool(bool),
    /// Int.
    Int(i64),
    /// Float.
    Float(f64),
    /// Vec3.
    Vec3([f64; 3]),
    /// Pose.
    Pose(PoseValue),
}

impl Value {
    /// The value's type.
    pub fn ty(&self) -> BbType {
        match self {
            Value::Bool(_) => BbType::Bool,
            Value::Int(_) => BbType::Int,
            Value::Float(_) => BbType::Float,
            Value::Vec3(_) => BbType::Vec3,
            Value::Pose(_) => BbType::Pose,
        }
    }
    /// The zero of a type (the value of a key before its first write; never read, see
    /// [`Blackboard::get`]).
    pub fn zero(ty: BbType) -> Self {
        match ty {
            BbType::Bool => Value::Bool(false),
            BbType::Int => Value::Int(0),
            BbType::Float => Value::Float(0.0),
            BbType::Vec3 => Value::Vec3([0.0; 3]),
            BbType::Pose => Value::Pose(PoseValue {
                xyz_m: [0.0; 3],
                quat_wxyz: [1.0, 0.0, 0.0, 0.0],
            }),
        }
    }
}

/// Index of a key (resolved at load time).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct KeyId(pub u16);

/// The blackboard's values. Its layout (names, types) is in the tree's spec.
#[derive(Clone, Debug, PartialEq)]
pub struct Blackboard {
    values: Vec<Value>,
    set: Vec<bool>,
}

impl Blackboard {
    /// Keys of the given types, none set.
    pub fn new(types: &[BbType]) -> Self {
        Self {
            values: types.iter().map(|t| Value::zero(*t)).collect(),
            set: vec![false; types.len()],
        }
    }
    /// The value of `key`, if it has been written (or has an initial value, or its external source
    /// delivered one). A key that is not set reads as `None`.
    pub fn get(&self, key: KeyId) -> Option<Value> {
        let i = key.0 as usize;
        if *self.set.get(i)? {
            self.values.get(i).copied()
        } else {
            None
        }
    }
    /// Write `key`. Returns false (and writes nothing) when the type differs from the key's.
    pub fn set(&mut self, key: KeyId, v: Value) -> bool {
        let i = key.0 as usize;
        match self.values.get_mut(i) {
            Some(slot) if slot.ty() == v.ty() => {
                *slot = v;
                self.set[i] = true;
                true
            }
            _ => false,
        }
    }
    /// Mark `key` as not set (an external source that went stale).
    pub fn clear(&mut self, key: KeyId) {
        if let Some(s) = self.set.get_mut(key.0 as usize) {
            *s = false;
        }
    }
    /// Read a pose.
    pub fn pose(&self, key: KeyId) -> Option<PoseValue> {
        match self.get(key)? {
            Value::Pose(p) => Some(p),
            _ => None,
        }
    }
    /// Read a bool.
    pub fn bool(&self, key: KeyId) -> Option<bool> {
        match self.get(key)? {
            Value::Bool(b) => Some(b),
            _ => None,
        }
    }
    /// Number of keys.
    pub fn len(&self) -> usize {
        self.values.len()
    }
    /// No keys.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}
