//! The plots of a run, like the paper's Fig. 6: EE position and orientation in the world, the EE
//! in the arm-base frame, the base in the world (desired dashed, measured solid), and the measured
//! interaction force, with the phases marked by the gestures that started them; below them the
//! controller's gains in effect (the stiffness, the plan's and the corrections' weights). PNG and
//! SVG.

use mocaman_robot::Se3;
use mocaman_runtime::Tick;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Why the plots could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Drawing failed (plotters' error, as it describes itself).
    #[error("plot: {0}")]
    Draw(String),
    /// The finished figure could not be written to its file.
    #[error("{}: {message}", path.display())]
    File {
        /// The figure's file (`plots.png`, `effort.svg`, ...).
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

/// Draw the same figure into `NAME.png` and `NAME.svg` in `dir` (a macro: the drawing code is
/// generic over the backend, a closure cannot be).
macro_rules! render {
    ($dir:expr, $name:expr, $size:expr, $root:ident => $draw:expr) => {{
        let png = $dir.join(format!("{}.png", $name));
        let svg = $dir.join(format!("{}.svg", $name));
        {
            let $root = BitMapBackend::new(&png, $size).into_drawing_area();
            $draw?;
            $root.present().map_err(|e| PlotError::File {
                path: png.clone(),
                message: e.to_string(),
            })?;
        }
        let $root = SVGBackend::new(&svg, $size).into_drawing_area();
        $draw?;
        $root.present().map_err(|e| PlotError::File {
            path: svg.clone(),
            message: e.to_string(),
        })?;
    }};
}

/// One panel: title, unit, measured and desired series, axis labels.
type Panel<'a> = (
    &'a str,
    &'a str,
    &'a Vec<[f64; 3]>,
    &'a Vec<[f64; 3]>,
    [&'a str; 3],
);

/// The series a plot needs, sampled at 100 Hz.
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// Time (s).
    pub t: Vec<f64>,
    /// EE position, world (m): measured and desired.
    pub ee: Vec<[f64; 3]>,
    /// See above.
    pub ee_des: Vec<[f64; 3]>,
    /// EE orientation, world, roll-pitch-yaw (rad): measured and desired.
    pub rpy: Vec<[f64; 3]>,
    /// See above.
    pub rpy_des: Vec<[f64; 3]>,
    /// EE position in the arm-base frame (m): measured and desired.
    pub ee_arm: Vec<[f64; 3]>,
    /// See above.
    pub ee_arm_des: Vec<[f64; 3]>,
    /// Base x, y (m), yaw (rad): measured and desired (the commanded twist integrated).
    pub base: Vec<[f64; 3]>,
    /// See above.
    pub base_des: Vec<[f64; 3]>,
    /// Interaction force, world axes (N).
    pub force: Vec<[f64; 3]>,
    /// The stiffness in effect, x, y, z (N/m).
    pub stiffness: Vec<[f64; 3]>,
    /// The weights in effect, log10: the plan's base (x) and arm (joint 1), the corrections' base.
    pub weights: Vec<[f64; 3]>,
    /// Phase marks: (time, label).
    pub marks: Vec<(f64, String)>,
    /// While an object is held: (time, |worker's force| with MOCA-MAN, force alone) (s, N, N).
    pub effort: Vec<(f64, f64, f64)>,
}

fn rpy(t: &Se3) -> [f64; 3] {
    let r = &t.rot;
    [
        r[(2, 1)].atan2(r[(2, 2)]),
        (-r[(2, 0)]).clamp(-1.0, 1.0).asin(),
        r[(1, 0)].atan2(r[(0, 0)]),
    ]
}

fn unwrap(prev: Option<&[f64; 3]>, mut x: [f64; 3]) -> [f64; 3] {
    if let Some(p) = prev {
        for i in 0..3 {
            while x[i] - p[i] > std::f64::consts::PI {
                x[i] -= 2.0 * std::f64::consts::PI;
            }
            while x[i] - p[i] < -std::f64::consts::PI {
                x[i] += 2.0 * std::f64::consts::PI;
            }
        }
    }
    x
}

impl Series {
    /// Add a tick.
    pub fn push(&mut self, k: &Tick) {
        let t = k.now_ns as f64 * 1e-9;
        let v = |s: &Se3| [s.trans.x, s.trans.y, s.trans.z];
        let dt = match self.t.last() {
            Some(p) => t - p,
            None => 0.0,
        };
        self.t.push(t);
        self.ee.push(v(&k.world_from_ee));
        self.ee_des.push(v(&k.world_from_ee_desired));
        let r = unwrap(self.rpy.last(), rpy(&k.world_from_ee));
        self.rpy.push(r);
        let rd = unwrap(self.rpy_des.last(), rpy(&k.world_from_ee_desired));
        self.rpy_des.push(rd);
        self.ee_arm.push(v(&k.arm_base_from_ee));
        self.ee_arm_des.push(v(&k.arm_base_from_ee_desired));
        self.base.push([k.q[0], k.q[1], k.q[2]]);
        let last = self
            .base_des
            .last()
            .copied()
            .unwrap_or([k.q[0], k.q[1], k.q[2]]);
        let (s, c) = last[2].sin_cos();
        let b = k.base_twist;
        self.base_des.push([
            last[0] + dt * (c * b[0] - s * b[1]),
            last[1] + dt * (s * b[0] + c * b[1]),
            last[2] + dt * b[2],
        ]);
        self.force.push(k.force_world);
        let g = &k.gains;
        self.stiffness
            .push([g.stiffness[0], g.stiffness[1], g.stiffness[2]]);
        self.weights.push([
            g.weights[0].log10(),
            g.weights[3].log10(),
            g.correction_weights[0].log10(),
        ]);
        if let (Some(w), Some(a)) = (k.effort_with_robot_n, k.effort_alone_n) {
            self.effort.push((t, w, a));
        }
    }

    /// Write `plots.png` and `plots.svg` into `dir`.
    pub fn write(&self, dir: &Path, title: &str) -> Result<(), PlotError> {
        // The PNG backend needs a font: the embedded DejaVu Sans.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let size = (1400, 2350);
        render!(dir, "plots", size, root => self.draw(&root, title));
        if !self.effort.is_empty() {
            render!(dir, "effort", (1400, 500), root => self.draw_effort(&root, title));
        }
        Ok(())
    }

    /// The worker's force while an object is held, with MOCA-MAN and alone.
    fn draw_effort<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        title: &str,
    ) -> Result<(), PlotError> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| PlotError::Draw(format!("{e:?}"));
        root.fill(&WHITE).map_err(err)?;
        let t0 = self.effort.first().map(|e| e.0).unwrap_or(0.0);
        let t1 = self
            .effort
            .last()
            .map(|e| e.0)
            .unwrap_or(1.0)
            .max(t0 + 1e-3);
        let top = self
            .effort
            .iter()
            .map(|e| e.1.max(e.2))
            .fold(1.0_f64, f64::max)
            * 1.1;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{title}: the worker's force while the object is held"),
                ("sans-serif", 20),
            )
            .margin(10)
            .x_label_area_size(32)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("|F| (N)")
            .draw()
            .map_err(err)?;
        let blue = RGBColor(31, 119, 180);
        let red = RGBColor(214, 39, 40);
        chart
            .draw_series(LineSeries::new(
                self.effort.iter().map(|e| (e.0, e.1)),
                blue.stroke_width(2),
            ))
            .map_err(err)?
            .label("with MOCA-MAN (at the clamp)")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], blue.stroke_width(2))
            });
        chart
            .draw_series(LineSeries::new(
                self.effort.iter().map(|e| (e.0, e.2)),
                red.stroke_width(2),
            ))
            .map_err(err)?
            .label("alone: |m (a - g)| along the same path")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], red.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.3))
            .draw()
            .map_err(err)
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        title: &str,
    ) -> Result<(), PlotError> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| PlotError::Draw(format!("{e:?}"));
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 26)).map_err(err)?;
        let panels = root.split_evenly((7, 1));
        let rows: [Panel; 7] = [
            (
                "EE position in the world",
                "m",
                &self.ee,
                &self.ee_des,
                ["x", "y", "z"],
            ),
            (
                "EE orientation in the world",
                "rad",
                &self.rpy,
                &self.rpy_des,
                ["roll", "pitch", "yaw"],
            ),
            (
                "EE in the arm-base frame",
                "m",
                &self.ee_arm,
                &self.ee_arm_des,
                ["x", "y", "z"],
            ),
            (
                "base in the world",
                "m, rad",
                &self.base,
                &self.base_des,
                ["x", "y", "yaw"],
            ),
            (
                "measured interaction force (world axes)",
                "N",
                &self.force,
                &self.force,
                ["Fx", "Fy", "Fz"],
            ),
            (
                "stiffness in effect (the controller's)",
                "N/m",
                &self.stiffness,
                &self.stiffness,
                ["Kx", "Ky", "Kz"],
            ),
            (
                "weights in effect (log10)",
                "log10 w",
                &self.weights,
                &self.weights,
                ["W base", "W arm", "W corrections, base"],
            ),
        ];
        let t_max = self.t.last().copied().unwrap_or(1.0).max(1e-3);
        let colors = [
            RGBColor(31, 119, 180),
            RGBColor(214, 39, 40),
            RGBColor(44, 160, 44),
        ];
        for (area, (name, unit, meas, des, labels)) in panels.iter().zip(rows.iter()) {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for p in meas.iter().chain(des.iter()) {
                for v in p {
                    if v.is_finite() {
                        lo = lo.min(*v);
                        hi = hi.max(*v);
                    }
                }
            }
            if !lo.is_finite() || !hi.is_finite() {
                lo = -1.0;
                hi = 1.0;
            }
            let pad = ((hi - lo) * 0.08).max(0.02);
            let mut chart = ChartBuilder::on(area)
                .caption(*name, ("sans-serif", 18))
                .margin(8)
                .x_label_area_size(28)
                .y_label_area_size(60)
                .build_cartesian_2d(0.0..t_max, (lo - pad)..(hi + pad))
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(*unit)
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(err)?;
            for i in 0..3 {
                let c = colors[i];
                let pts: Vec<(f64, f64)> = self
                    .t
                    .iter()
                    .zip(meas.iter())
                    .map(|(t, p)| (*t, p[i]))
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                    .map_err(err)?
                    .label(labels[i])
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2))
                    });
                if !std::ptr::eq(*meas, *des) {
                    let pts: Vec<(f64, f64)> = self
                        .t
                        .iter()
                        .zip(des.iter())
                        .map(|(t, p)| (*t, p[i]))
                        .collect();
                    chart
                        .draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(1)))
                        .map_err(err)?;
                }
            }
            for (t, label) in &self.marks {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(*t, lo - pad), (*t, hi + pad)],
                        BLACK.mix(0.4),
                    )))
                    .map_err(err)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        label.clone(),
                        (*t, hi + pad * 0.5),
                        ("sans-serif", 13),
                    )))
                    .map_err(err)?;
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK.mix(0.3))
                .draw()
                .map_err(err)?;
        }
        Ok(())
    }
}
