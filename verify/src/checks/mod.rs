//! Static checks on a loaded tree, one file per check. Each finding names the node (file:line:col)
//! and says what is wrong and what to do. Errors fail `mocaman check` and `mocaman verify`;
//! warnings are printed.
//!
//! The checks over-approximate what can run at the same time (any two leaves under different
//! children of a `Parallel`) and what can finish (from the manifests and contracts, see
//! [`outcomes`]); the model checker decides the rest exactly.

pub mod common;
pub mod condition_checked_once;
pub mod conjoined_after_clamp;
pub mod grasp_release;
pub mod human_waits;
pub mod outcomes;
pub mod resources;
pub mod shared_keys;
pub mod timeout_over_holding;
pub mod unreachable;
pub mod written_before_read;

pub use common::{
    Finding, Severity, ancestors, concurrent_conflicts, concurrent_pairs, leaf, leaves_under,
    sequenced_before,
};
use mocaman_tree::TreeSpec;

/// Every static check's findings, errors first, then by position in the tree.
pub fn run(spec: &TreeSpec) -> Vec<Finding> {
    let mut out = Vec::new();
    out.extend(resources::check(spec));
    out.extend(shared_keys::check(spec));
    out.extend(grasp_release::check(spec));
    out.extend(conjoined_after_clamp::check(spec));
    out.extend(human_waits::check(spec));
    out.extend(unreachable::check(spec));
    out.extend(condition_checked_once::check(spec));
    out.extend(written_before_read::check(spec));
    out.extend(timeout_over_holding::check(spec));
    out.sort_by_key(|f| (std::cmp::Reverse(f.severity), f.node));
    out
}
