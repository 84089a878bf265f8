//! The human side of MOCA-MAN: the admittance interface that turns the worker's push and pull on the
//! clamp into the robot's desired end-effector motion (paper eq. 8), and the gesture events.
//! Pure computation, no IO, no allocation per tick.

pub mod admittance;
pub mod gestures;

pub use admittance::{
    AdmittanceConfig, AdmittanceConfigError, AdmittanceFault, AdmittanceInterface, AdmittanceOutput,
};
pub use gestures::{Gesture, GestureDecoder, GestureEvent};
