//! Typed setup errors of the robot model (URDF and configuration). Run-time algorithms cannot fail.

use std::fmt;

/// Where in a file something is: `file:line:col` (1-based).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file as the user named it.
    pub file: String,
    /// Line, 1-based.
    pub line: u32,
    /// Column, 1-based.
    pub col: u32,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.col)
    }
}

/// What is wrong with a URDF element.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UrdfProblem {
    /// Not well-formed XML.
    #[error("malformed XML: {0}")]
    Xml(String),
    /// The root element is not `<robot>`.
    #[error("the root element must be <robot>, found <{0}>")]
    NotARobot(String),
    /// A `type` that URDF does not define.
    #[error(
        "unknown joint type '{0}' (URDF defines revolute, continuous, prismatic, fixed, floating, planar)"
    )]
    UnknownJointType(String),
    /// A URDF joint type this model does not support.
    #[error(
        "unsupported joint type '{0}': supported are revolute, continuous, prismatic and fixed (add a mobile base through the robot configuration instead)"
    )]
    UnsupportedJointType(String),
    /// A required attribute is missing.
    #[error("missing attribute '{0}'")]
    MissingAttribute(String),
    /// A required child element is missing.
    #[error("missing child element <{0}>")]
    MissingElement(String),
    /// An attribute that should hold numbers does not.
    #[error("attribute '{attribute}' = \"{value}\": expected {expected}")]
    BadNumber {
        /// Attribute name.
        attribute: String,
        /// Its text.
        value: String,
        /// What was expected ("a finite number", "3 finite numbers").
        expected: String,
    },
    /// Two links or two joints share a name.
    #[error("duplicate name (first defined at {0})")]
    DuplicateName(String),
    /// A joint names a link that does not exist.
    #[error("link '{0}' does not exist")]
    UnknownLink(String),
    /// A link is the child of two joints.
    #[error("link '{link}' is already the child of joint '{other}': a URDF must be a tree")]
    TwoParents {
        /// The link.
        link: String,
        /// The first joint that claimed it.
        other: String,
    },
    /// The joints form a loop.
    #[error("the joints form a cycle through links {0}")]
    Cycle(String),
    /// More than one link has no parent joint.
    #[error("link '{0}' is not connected to the root link '{1}'")]
    Disconnected(String, String),
    /// Negative or non-finite mass.
    #[error("mass {0} kg is not physical (must be finite and >= 0)")]
    BadMass(f64),
    /// Inertia tensor not positive definite or breaking the triangle inequality.
    #[error("non-physical inertia: {0}")]
    NonPhysicalInertia(String),
    /// Joint axis of zero length.
    #[error("the joint axis has zero length")]
    ZeroAxis,
    /// Inconsistent or missing limits.
    #[error("bad <limit>: {0}")]
    BadLimits(String),
    /// The joint moves no mass: the mass matrix would be singular.
    #[error(
        "the subtree moved by this joint has no mass or no inertia about its axis: the mass matrix would be singular"
    )]
    MasslessSubtree,
    /// A name clashes with the configured mobile base.
    #[error("name clashes with the mobile base from the robot configuration")]
    ClashesWithBase,
    /// urdf-rs rejected what the pre-check accepted.
    #[error("urdf-rs: {0}")]
    Parser(String),
}

/// A problem in a URDF element, located.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{at}: {element}: {problem}")]
pub struct UrdfError {
    /// Position of the element.
    pub at: Location,
    /// The element, e.g. `joint 'panda_joint3'`.
    pub element: String,
    /// What is wrong.
    pub problem: UrdfProblem,
}

impl ModelError {
    /// A located URDF problem.
    pub fn urdf(at: Location, element: impl Into<String>, problem: UrdfProblem) -> Self {
        ModelError::Urdf(Box::new(UrdfError {
            at,
            element: element.into(),
            problem,
        }))
    }
}

/// Errors building a [`crate::Model`] or reading a robot configuration.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file cannot be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A problem in a URDF, with where it is and which element.
    #[error("{0}")]
    Urdf(Box<UrdfError>),
    /// A problem in a robot configuration (RON): unreadable, malformed or a value out of range,
    /// at `file:line:col` with the quoted line.
    #[error("{0}")]
    Config(#[from] mocaman_input::RonError),
    /// A frame name that does not exist.
    #[error("unknown frame '{name}'; nearest names: {}", suggestions.join(", "))]
    UnknownFrame {
        /// The name asked for.
        name: String,
        /// The closest existing names.
        suggestions: Vec<String>,
    },
    /// The joint moves no mass (a model built without a URDF position).
    #[error("joint '{joint}': the subtree it moves has no mass: the mass matrix would be singular")]
    MasslessSubtree {
        /// The joint.
        joint: String,
    },
}
