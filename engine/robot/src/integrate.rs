//! Configuration integration: `q_next = q + qd dt`.
//!
//! Every joint of [`crate::Model`] is one-dimensional with a Euclidean coordinate (angles of
//! continuous joints and of the base yaw are unbounded reals), so the exponential map of the
//! configuration space reduces to an explicit Euler step per coordinate. The planar base coordinates
//! (x, y, yaw) are world-frame coordinates, so a world-frame base velocity integrates exactly.

/// Write `q + qd * dt_s` into `q_next` (all of length nv; rad or m, rad/s or m/s, s).
pub fn integrate(q: &[f64], qd: &[f64], dt_s: f64, q_next: &mut [f64]) {
    for ((out, q), v) in q_next.iter_mut().zip(q).zip(qd) {
        *out = q + v * dt_s;
    }
}
