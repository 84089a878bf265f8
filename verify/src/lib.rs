//! mocaman-verify: static checks and exhaustive model checking of task trees.
//!
//! - [`checks`]: static checks on a loaded tree (one file per check), run by `mocaman check` and
//!   `mocaman verify`.
//! - [`model`] and [`search`]: the explicit-state model checker. It runs the engine's own tick
//!   and the supervisor's own step, with abstract leaves that follow the contracts declared next to
//!   each behaviour's manifest, over every environment event.
//! - [`props`]: the properties the model decides: the task's written ones (`mocaman-props`, the
//!   evaluator the run-time monitor shares) and the reachability ones.
//! - [`trace`]: counterexamples as tick-by-tick traces and as simulator scenarios.

pub mod checks;
pub mod model;
pub mod props;
pub mod search;
pub mod trace;

pub use model::{Model, State};
pub use props::{Observation, Property};
pub use search::{Counterexample, Report, explore};
