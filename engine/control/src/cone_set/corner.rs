//! Two held cones that meet at a corner: the base's acceleration `|h_a + G_a x| <= r_a` and speed
//! `|h_s + G_s x| <= r_s` act on the same two variables (the base's planar acceleration), each a
//! circle in their plane. When both bind, Newton's method on their multipliers from where they
//! stand can diverge (the speed cone's `G` is `dt I`: its multiplier lives on a scale a million
//! times the acceleration cone's, and the step from one to the other overshoots by orders of
//! magnitude; BENCHMARKS.md, issue 18). The corner itself is known in closed form: the circles'
//! intersection. Held there (two equality rows), the working set's solve gives the pins'
//! multipliers, and these decompose along the cones' normals into the two cones' multipliers:
//! the exact `eta` of both, at which the next solve meets both surfaces.

use super::eq::eq_solve;
use super::problem::*;

/// A cone of two components on two variables `j` whose block `B` is a multiple of an orthogonal
/// matrix (`B^T B = s^2 I`): the circle `|z - center| = radius` in those variables
/// `z = (x_j0, x_j1)`.
struct Circle {
    j: [usize; 2],
    center: [f64; 2],
    radius: f64,
}

fn circle(cone: &Cone) -> Option<Circle> {
    if cone.dim != 2 {
        return None;
    }
    let mut j = [0usize; 2];
    let mut n = 0;
    for col in 0..10 {
        if cone.g[0][col] != 0.0 || cone.g[1][col] != 0.0 {
            if n == 2 {
                return None;
            }
            j[n] = col;
            n += 1;
        }
    }
    if n != 2 {
        return None;
    }
    let b = [
        [cone.g[0][j[0]], cone.g[0][j[1]]],
        [cone.g[1][j[0]], cone.g[1][j[1]]],
    ];
    let b00 = b[0][0] * b[0][0] + b[1][0] * b[1][0];
    let b11 = b[0][1] * b[0][1] + b[1][1] * b[1][1];
    let b01 = b[0][0] * b[0][1] + b[1][0] * b[1][1];
    if b00.is_nan() || b00 <= 0.0 || (b00 - b11).abs() > 1e-12 * b00 || b01.abs() > 1e-12 * b00 {
        return None;
    }
    // |h + B z| = |B (z + B^-1 h)| = s |z + B^T h / s^2|.
    let h = [cone.h[0], cone.h[1]];
    let center = [
        -(b[0][0] * h[0] + b[1][0] * h[1]) / b00,
        -(b[0][1] * h[0] + b[1][1] * h[1]) / b00,
    ];
    Some(Circle {
        j,
        center,
        radius: cone.r / b00.sqrt(),
    })
}

/// The two points where the circles meet (none when they are apart, nested or concentric).
fn intersections(a: &Circle, b: &Circle) -> Option<[[f64; 2]; 2]> {
    let d = [b.center[0] - a.center[0], b.center[1] - a.center[1]];
    let dist = d[0].hypot(d[1]);
    if dist.is_nan()
        || dist <= 0.0
        || dist > a.radius + b.radius
        || dist < (a.radius - b.radius).abs()
    {
        return None;
    }
    // Along d from a's center, and across it.
    let along = ((a.radius - b.radius) * (a.radius + b.radius) + dist * dist) / (2.0 * dist);
    let across = (a.radius * a.radius - along * along).max(0.0).sqrt();
    let (u, v) = ([d[0] / dist, d[1] / dist], [-d[1] / dist, d[0] / dist]);
    let base = [a.center[0] + along * u[0], a.center[1] + along * u[1]];
    Some([
        [base[0] + across * v[0], base[1] + across * v[1]],
        [base[0] - across * v[0], base[1] - across * v[1]],
    ])
}

/// What the corner says of two held cones ([`pin_corner`]).
pub(super) enum Corner {
    /// Not two circles on the same variables, or they do not meet: Newton goes on as it stands.
    None,
    /// Both multipliers at the corner are non-negative: written into the working set's `eta`.
    Pinned,
    /// At neither corner are both multipliers non-negative: the optimum is not at a corner, and
    /// this cone (the most negative at the nearest corner) leaves the working set, as a held row
    /// whose multiplier turns negative.
    Leave(usize),
}

/// When two cones held on their surface are circles on the same two variables and one of them is
/// off its surface at `x` (the working set's solution at the current `eta`): their multipliers at
/// the corner nearest `x`, or else at the other. One linear solve of the budget per corner tried.
pub(super) fn pin_corner(p: &Problem, ws: &mut WorkingSet, x: &V10, solves: &mut u32) -> Corner {
    for a in 0..N_CONES {
        for b in a + 1..N_CONES {
            if ws.cone[a] == ConeState::Surface
                && ws.cone[b] == ConeState::Surface
                && let (Some(ca), Some(cb)) = (circle(&p.cones[a]), circle(&p.cones[b]))
                && ca.j == cb.j
            {
                return pin_pair(p, ws, x, solves, [a, b], [&ca, &cb]);
            }
        }
    }
    Corner::None
}

fn pin_pair(
    p: &Problem,
    ws: &mut WorkingSet,
    x: &V10,
    solves: &mut u32,
    idx: [usize; 2],
    circles: [&Circle; 2],
) -> Corner {
    // Both already on their surface (another cone is what Newton has left to do): nothing here.
    let on_surface = |c: usize| {
        let cone = &p.cones[c];
        (cone_y(cone, x).1 - cone.r).abs() <= TOL * cone.r.max(1e-12)
    };
    if on_surface(idx[0]) && on_surface(idx[1]) {
        return Corner::None;
    }
    let Some(mut points) = intersections(circles[0], circles[1]) else {
        return Corner::None;
    };
    let j = circles[0].j;
    let dist2 = |z: &[f64; 2]| (z[0] - x[j[0]]).powi(2) + (z[1] - x[j[1]]).powi(2);
    if dist2(&points[1]) < dist2(&points[0]) {
        points.swap(0, 1);
    }
    // The nearest corner first, then the other: the reduced problem is strictly convex, so at
    // most one corner has both multipliers non-negative (then it is the optimum over the lens).
    let mut leave = None;
    for z in points {
        match split_at(p, ws, solves, idx, j, z) {
            Some((eta_pair, pull)) if pull[0] >= 0.0 && pull[1] >= 0.0 => {
                ws.eta[idx[0]] = eta_pair[0];
                ws.eta[idx[1]] = eta_pair[1];
                return Corner::Pinned;
            }
            // The most negative leaves (the nearest corner's verdict).
            Some((_, pull)) => {
                leave = leave.or(Some(if pull[0] <= pull[1] { idx[0] } else { idx[1] }));
            }
            None => return Corner::None,
        }
    }
    leave.map_or(Corner::None, Corner::Leave)
}

/// The two cones' `eta` at the corner `z` (of the variables `j`), and each multiplier as the force it puts on the pair
/// (`lambda |B^T y| / |y| = eta |u|`). One linear solve; `None` when the budget is spent, the
/// pinned set is singular, or the circles touch (parallel normals: the split is not unique).
fn split_at(
    p: &Problem,
    ws: &WorkingSet,
    solves: &mut u32,
    idx: [usize; 2],
    j: [usize; 2],
    z: [f64; 2],
) -> Option<([f64; 2], [f64; 2])> {
    if *solves >= MAX_SOLVES {
        return None;
    }
    *solves += 1;
    // The working set without the two cones, the pair held at the corner.
    let mut free = *ws;
    let mut eta = ws.eta;
    for &c in &idx {
        free.cone[c] = ConeState::Free;
        eta[c] = 0.0;
    }
    let mut pins = [([0.0; 10], z[0]), ([0.0; 10], z[1])];
    pins[0].0[j[0]] = 1.0;
    pins[1].0[j[1]] = 1.0;
    let (sol, _) = eq_solve(p, &free, &eta, &pins)?;
    // The pins' multipliers mu (stationarity H x + f + E^T mu = 0) are the cones' pull,
    // sum_c eta_c B_c^T y_c: a 2 x 2 system in the two eta.
    let mu = [sol.mu[sol.n_rows - 2], sol.mu[sol.n_rows - 1]];
    // u[c] = B_c^T y_c at the corner (the pinned solution holds the pair there): the pair's
    // entries of G_c^T y_c, G_c being zero elsewhere.
    let u = idx.map(|c| {
        let cone = &p.cones[c];
        let gty = cone_gty(cone, &cone_y(cone, &sol.x).0);
        [gty[j[0]], gty[j[1]]]
    });
    let det = u[0][0] * u[1][1] - u[1][0] * u[0][1];
    let scale = u[0][0].hypot(u[0][1]) * u[1][0].hypot(u[1][1]);
    if det.is_nan() || det.abs() <= 1e-9 * scale {
        return None;
    }
    let eta_pair = [
        (mu[0] * u[1][1] - u[1][0] * mu[1]) / det,
        (u[0][0] * mu[1] - mu[0] * u[0][1]) / det,
    ];
    if !eta_pair.iter().all(|e| e.is_finite()) {
        return None;
    }
    let pull = [
        eta_pair[0] * u[0][0].hypot(u[0][1]),
        eta_pair[1] * u[1][0].hypot(u[1][1]),
    ];
    Some((eta_pair, pull))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cone(g: [[f64; 2]; 2], h: [f64; 2], r: f64) -> Cone {
        let mut gg = [[0.0; 10]; 3];
        for i in 0..2 {
            gg[i][0] = g[i][0];
            gg[i][1] = g[i][1];
        }
        Cone {
            g: gg,
            h: [h[0], h[1], 0.0],
            dim: 2,
            r,
            cap: f64::INFINITY,
        }
    }

    /// The speed cone's scale (dt I) and a rotated block: both corners lie on both surfaces.
    #[test]
    fn the_corners_lie_on_both_cones() {
        let (c, s) = (0.6_f64, 0.8_f64);
        let acc = cone([[-c, s], [-s, -c]], [0.3, -5.2], 3.0);
        let speed = cone([[-0.001, 0.0], [0.0, -0.001]], [1.48, 0.23], 1.5);
        let (a, b) = (circle(&acc).unwrap(), circle(&speed).unwrap());
        let points = intersections(&a, &b).unwrap();
        for z in points {
            let mut x = V10::zeros();
            x[0] = z[0];
            x[1] = z[1];
            for k in [&acc, &speed] {
                let n = cone_y(k, &x).1;
                assert!((n - k.r).abs() < 1e-9 * k.r, "|y| = {n}, r = {}", k.r);
            }
        }
        assert!((points[0][0] - points[1][0]).abs() + (points[0][1] - points[1][1]).abs() > 1e-6);
    }

    /// A block that is not a scaled rotation (an ellipse) or a cone on three variables is not a
    /// circle; circles apart have no corner.
    #[test]
    fn only_circles_that_meet_have_corners() {
        assert!(circle(&cone([[1.0, 0.0], [0.0, 2.0]], [0.0, 0.0], 1.0)).is_none());
        let mut three = cone([[1.0, 0.0], [0.0, 1.0]], [0.0, 0.0], 1.0);
        three.g[0][5] = 0.1;
        assert!(circle(&three).is_none());
        let a = circle(&cone([[1.0, 0.0], [0.0, 1.0]], [0.0, 0.0], 1.0)).unwrap();
        let b = circle(&cone([[1.0, 0.0], [0.0, 1.0]], [-3.0, 0.0], 1.0)).unwrap();
        assert!(intersections(&a, &b).is_none());
        let inner = circle(&cone([[1.0, 0.0], [0.0, 1.0]], [0.0, 0.0], 0.2)).unwrap();
        assert!(intersections(&a, &inner).is_none());
    }
}
