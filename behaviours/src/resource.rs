//! The resources a leaf may command (its manifest's `resources`): no two leaves that can run at
//! the same time command the same one (`mocaman verify`'s `resources` check).

/// The EE motion reference (hold, trajectory, follow).
pub const REFERENCE: &str = "reference";
/// The arm/base priority in conjoined mode.
pub const PRIORITY: &str = "priority";
/// The Cartesian stiffness.
pub const STIFFNESS: &str = "stiffness";
/// The SoftHand.
pub const HAND: &str = "hand";
/// The mode request to the supervisor.
pub const MODE: &str = "mode";
/// Every resource.
pub const ALL: [&str; 5] = [REFERENCE, PRIORITY, STIFFNESS, HAND, MODE];
