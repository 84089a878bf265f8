//! Node manifests: what a leaf behaviour declares about itself (docs/tree.md, "Leaves").
//!
//! The loader, the checker, the model checker and the generated node reference all read these
//! static tables; nothing about a leaf is known anywhere else. The `const` constructors below
//! keep a manifest to one line per parameter or port.

use crate::blackboard::BbType;

/// The type of a leaf parameter, with its unit and range where it has them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamType {
    /// A real number in `[min, max]`, in `unit` (also the suffix of the parameter's name).
    Float {
        /// Unit, e.g. "m/s" (the name says it too: `max_speed_m_per_s`).
        unit: &'static str,
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
    },
    /// An integer in `[min, max]`.
    Int {
        /// Smallest accepted value.
        min: i64,
        /// Largest accepted value.
        max: i64,
    },
    /// `true` / `false`.
    Bool,
    /// One name out of a closed list (written bare: `priority: base`).
    Enum(&'static [&'static str]),
    /// Three reals `(x, y, z)`, each in `[min, max]`, in `unit`.
    Vec3 {
        /// Unit of each component.
        unit: &'static str,
        /// Smallest accepted component.
        min: f64,
        /// Largest accepted component.
        max: f64,
    },
    /// A list of statuses `[Running, Success, Failure]` (scripted leaves).
    Statuses,
}

impl ParamType {
    /// How the type is written in messages and in the node reference.
    pub fn describe(&self) -> String {
        match self {
            ParamType::Float { unit, min, max } => format!("float in [{min}, {max}] {unit}"),
            ParamType::Int { min, max } => format!("integer in [{min}, {max}]"),
            ParamType::Bool => "bool".into(),
            ParamType::Enum(names) => format!("one of {}", names.join(" | ")),
            ParamType::Vec3 { unit, min, max } => {
                format!("(x, y, z), each in [{min}, {max}] {unit}")
            }
            ParamType::Statuses => "list of Running | Success | Failure".into(),
        }
    }
}

/// A default value as written in a manifest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Default {
    /// The parameter must be given.
    Required,
    /// The parameter may be left out and is then absent (the leaf documents what that means).
    Optional,
    /// A float default.
    Float(f64),
    /// An integer default.
    Int(i64),
    /// A bool default.
    Bool(bool),
    /// An enum default (one of the names).
    Enum(&'static str),
    /// A vector default.
    Vec3([f64; 3]),
}

/// A leaf parameter: a literal fixed in the task file (or a subtree parameter).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    /// Name, with the unit as its suffix when it has one (`timeout_s`).
    pub name: &'static str,
    /// Type, unit and range.
    pub ty: ParamType,
    /// Default.
    pub default: Default,
    /// One line for the reference.
    pub doc: &'static str,
}

impl ParamSpec {
    /// A real number in `[range[0], range[1]]` `unit`.
    pub const fn float(
        name: &'static str,
        unit: &'static str,
        range: [f64; 2],
        default: Default,
        doc: &'static str,
    ) -> Self {
        Self {
            name,
            ty: ParamType::Float {
                unit,
                min: range[0],
                max: range[1],
            },
            default,
            doc,
        }
    }
    /// One name of `names`.
    pub const fn choice(
        name: &'static str,
        names: &'static [&'static str],
        default: Default,
        doc: &'static str,
    ) -> Self {
        Self {
            name,
            ty: ParamType::Enum(names),
            default,
            doc,
        }
    }
    /// Any other type.
    pub const fn of(
        name: &'static str,
        ty: ParamType,
        default: Default,
        doc: &'static str,
    ) -> Self {
        Self {
            name,
            ty,
            default,
            doc,
        }
    }
}

/// Whether a leaf reads or writes a blackboard key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// The leaf reads the key.
    In,
    /// The leaf writes the key.
    Out,
}

/// A port: a typed blackboard key a leaf reads or writes; the task file binds it to a key name.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PortSpec {
    /// Port name (the field name in the task file).
    pub name: &'static str,
    /// Read or written.
    pub dir: Direction,
    /// Value type.
    pub ty: BbType,
    /// Whether the task file must bind it.
    pub required: bool,
    /// One line for the reference.
    pub doc: &'static str,
}

impl PortSpec {
    /// A key the leaf reads; the task file must bind it.
    pub const fn input(name: &'static str, ty: BbType, doc: &'static str) -> Self {
        Self {
            name,
            dir: Direction::In,
            ty,
            required: true,
            doc,
        }
    }
    /// A key the leaf writes; the task file must bind it.
    pub const fn output(name: &'static str, ty: BbType, doc: &'static str) -> Self {
        Self {
            name,
            dir: Direction::Out,
            ty,
            required: true,
            doc,
        }
    }
}

/// Which statuses a leaf's tick may return.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Outcomes {
    /// May return Running (a leaf that never does is instantaneous and may be a guard's condition).
    pub running: bool,
    /// May return Success.
    pub success: bool,
    /// May return Failure.
    pub failure: bool,
}

impl Outcomes {
    /// Running, then success or failure.
    pub const ANY: Self = Self {
        running: true,
        success: true,
        failure: true,
    };
    /// Running until it succeeds; never fails.
    pub const UNTIL_SUCCESS: Self = Self {
        running: true,
        success: true,
        failure: false,
    };
    /// Instantaneous success or failure (a guard's condition).
    pub const CONDITION: Self = Self {
        running: false,
        success: true,
        failure: true,
    };
    /// Instantaneous success (an action that cannot fail).
    pub const INSTANT: Self = Self {
        running: false,
        success: true,
        failure: false,
    };
}

/// Everything a leaf behaviour declares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Manifest {
    /// Node name in task files (`Approach`).
    pub name: &'static str,
    /// What it does, for the reference (one paragraph).
    pub summary: &'static str,
    /// Parameters, in order.
    pub params: &'static [ParamSpec],
    /// Blackboard ports, in order.
    pub ports: &'static [PortSpec],
    /// Statuses it may return.
    pub outcomes: Outcomes,
    /// The failure reasons it may give.
    pub failure_reasons: &'static [&'static str],
    /// Resources it commands while running (e.g. "reference", "hand"); no two leaves that can run at
    /// the same time may command the same one.
    pub resources: &'static [&'static str],
    /// Ticks its halt may take after the tick that asks for it (0: done in that tick).
    pub halt_ticks: u32,
}

impl Manifest {
    /// What a manifest leaves out when it writes `..Manifest::BLANK`: no parameters, ports,
    /// failure reasons or resources, a halt done in its tick (its name, summary and outcomes are
    /// always written).
    pub const BLANK: Self = Self {
        name: "",
        summary: "",
        params: &[],
        ports: &[],
        outcomes: Outcomes::INSTANT,
        failure_reasons: &[],
        resources: &[],
        halt_ticks: 0,
    };
    /// The parameter called `name`.
    pub fn param(&self, name: &str) -> Option<(usize, &ParamSpec)> {
        self.params.iter().enumerate().find(|(_, p)| p.name == name)
    }
    /// The port called `name`.
    pub fn port(&self, name: &str) -> Option<(usize, &PortSpec)> {
        self.ports.iter().enumerate().find(|(_, p)| p.name == name)
    }
}

/// What the loader needs to know about the leaves: their manifests and the external blackboard
/// sources the runtime fills before each tick (e.g. the human's wrist from motion capture).
pub trait Catalogue {
    /// Every leaf manifest.
    fn manifests(&self) -> &[&'static Manifest];
    /// External sources: (name, type, meaning).
    fn external_sources(&self) -> &[(&'static str, BbType, &'static str)];
    /// The manifest of the leaf called `name`.
    fn manifest(&self, name: &str) -> Option<&'static Manifest> {
        self.manifests().iter().copied().find(|m| m.name == name)
    }
}

/// A control-flow node's entry in the reference: its fields and its rules.
#[derive(Clone, Copy, Debug)]
pub struct ControlDoc {
    /// Node name in task files.
    pub name: &'static str,
    /// `composite` or `decorator`.
    pub class: &'static str,
    /// Fields: (name, type, default, meaning).
    pub fields: &'static [(&'static str, &'static str, &'static str, &'static str)],
    /// One rule per child outcome, and what halting does.
    pub rules: &'static [&'static str],
}
