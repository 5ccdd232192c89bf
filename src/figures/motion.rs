//! The motion as snapshots: a grid of side views `(x, z)` (and front views
//! `(y, z)` where the figures have them) at evenly spaced
//! times, each with metre axes at one scale, the ground, the time and
//! phase, and a marker on every foot (filled: in contact).

use super::{COLORS, FAMILY, FigureError, Ticked, err, label, nice_step, png, ticks};
use crate::ddp::files::{Kind, Run};
use crate::ddp::frames::{Side, Stick};
use plotters::prelude::*;
use std::path::Path;

/// Node indices of `count` snapshots evenly spaced in time (impacts
/// skipped: the state after one is the next node's).
fn picks(run: &Run, count: usize) -> Vec<usize> {
    let end = run.time.last().copied().unwrap_or(0.0);
    let mut out: Vec<usize> = Vec::new();
    for i in 0..count {
        let t = end * i as f64 / (count - 1).max(1) as f64;
        let k = (0..run.time.len())
            .filter(|&k| run.kind[k] != Kind::Impact)
            .min_by(|&a, &b| (run.time[a] - t).abs().total_cmp(&(run.time[b] - t).abs()))
            .unwrap_or(0);
        if !out.contains(&k) {
            out.push(k);
        }
    }
    out
}

/// `motion.png`: `count` snapshots of `frames` (one per node) in a grid.
pub fn motion(file: &Path, run: &Run, frames: &[Stick], count: usize) -> Result<(), FigureError> {
    let ks: Vec<usize> = picks(run, count)
        .into_iter()
        .filter(|&k| k < frames.len())
        .collect();
    let cols = if frames.iter().any(|s| !s.front.is_empty()) {
        3
    } else {
        4
    };
    let rows = ks.len().div_ceil(cols).max(1);
    // one window size for all: the widest figure around its own centre
    let pts = |s: &Stick| s.lines.iter().flat_map(|l| l.1.clone()).collect::<Vec<_>>();
    let mut half_w: f64 = 0.1;
    let (mut zlo, mut zhi) = (run.ground, run.ground + 0.1);
    for s in frames {
        let p = pts(s);
        let (lo, hi) = p.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, q| {
            (a.0.min(q.0), a.1.max(q.0))
        });
        half_w = half_w.max((hi - lo) / 2.0);
        for q in &p {
            zlo = zlo.min(q.1);
            zhi = zhi.max(q.1);
        }
    }
    let half_w = half_w * 1.25;
    // the front view's half-width: the widest figure's, at least 0.2 m
    let mut front_half: f64 = 0.0;
    for s in frames {
        let ys = s.front.iter().flat_map(|l| l.1.iter().map(|q| q.0));
        let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |a, y| {
            (a.0.min(y), a.1.max(y))
        });
        if hi >= lo {
            front_half = front_half.max((hi - lo) / 2.0);
        }
    }
    let front_half = (front_half * 1.25).max(0.2);
    let (zlo, zhi) = (zlo - 0.05, zhi + 0.08);
    let has_front = frames.iter().any(|s| !s.front.is_empty());
    let (pw, ph) = (if has_front { 560u32 } else { 360 }, 360u32);
    let head = 40u32;
    let has_left = frames
        .iter()
        .any(|s| s.lines.iter().any(|l| l.0 == Side::Left));
    png(file, (cols as u32 * pw, head + rows as u32 * ph), |root| {
        let (top, rest) = root.split_vertically(head);
        let key = if has_left {
            "blue: right legs, orange: left legs, black: trunk; ● foot in contact, ○ in the air"
        } else {
            "blue: legs, black: trunk; ● foot in contact, ○ in the air"
        };
        let style = TextStyle::from((FAMILY, 18).into_font());
        top.draw_text(
            &format!("{}: snapshots. {key}", run.title),
            &style,
            (12, 10),
        )
        .map_err(err)?;
        let cells = rest.split_evenly((rows, cols));
        for (&k, area) in ks.iter().zip(&cells) {
            let s = &frames[k];
            let title = format!("t = {:.3} s, {}", run.time[k], run.phase[k]);
            let active = &run.active[k];
            let p = pts(s);
            let cx = p.iter().map(|q| q.0).sum::<f64>() / p.len().max(1) as f64;
            let z = (zlo, zhi);
            if s.front.is_empty() {
                let v = View {
                    lines: &s.lines,
                    feet: &s.feet,
                    centre: cx,
                    half: half_w,
                    z,
                };
                v.draw(area, &title, "x (m)", active, run.ground)?;
            } else {
                let w = area.dim_in_pixel().0 as i32;
                let (side, front) = area.split_horizontally(w * 3 / 5);
                let v = View {
                    lines: &s.lines,
                    feet: &s.feet,
                    centre: cx,
                    half: half_w,
                    z,
                };
                v.draw(&side, &title, "x (m)", active, run.ground)?;
                let fp: Vec<f64> = s
                    .front
                    .iter()
                    .flat_map(|l| l.1.iter().map(|q| q.0))
                    .collect();
                let cy = fp.iter().sum::<f64>() / fp.len().max(1) as f64;
                let v = View {
                    lines: &s.front,
                    feet: &s.front_feet,
                    centre: cy,
                    half: front_half,
                    z,
                };
                v.draw(&front, "front view", "y (m)", active, run.ground)?;
            }
        }
        Ok(())
    })
}

/// One projection of a stick figure at one scale on both axes.
struct View<'a> {
    lines: &'a [(Side, Vec<(f64, f64)>)],
    feet: &'a [(String, (f64, f64))],
    /// Horizontal centre and smallest half-width of the window (m).
    centre: f64,
    half: f64,
    /// Vertical range (m).
    z: (f64, f64),
}

impl View<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        title: &str,
        x_desc: &str,
        active: &[String],
        ground: f64,
    ) -> Result<(), String> {
        let (pw, ph) = area.dim_in_pixel();
        // equal scale: the window's aspect follows the plot area's
        let plot_w = (pw as f64 - 70.0).max(10.0);
        let plot_h = (ph as f64 - 80.0).max(10.0);
        let (zlo, zhi) = self.z;
        let span_x = (2.0 * self.half).max((zhi - zlo) * plot_w / plot_h);
        let span_z = span_x * plot_h / plot_w;
        let (x0, x1) = (self.centre - span_x / 2.0, self.centre + span_x / 2.0);
        let (z0, z1) = (zlo, zlo + span_z);
        let target = if pw < 300 { 2 } else { 4 };
        let (xt, xs) = ticks(x0, x1, target);
        let (zt, zs) = ticks(z0, z1, 4);
        let xs = xs.max(nice_step(span_x, target));
        let xfmt = |v: &f64| label(*v, xs);
        let zfmt = |v: &f64| label(*v, zs);
        let mut chart = ChartBuilder::on(area)
            .caption(title, (FAMILY, 15))
            .margin(6)
            .x_label_area_size(36)
            .y_label_area_size(52)
            .build_cartesian_2d(Ticked::new(x0, x1, xt), Ticked::new(z0, z1, zt))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("z (m)")
            .x_label_formatter(&xfmt)
            .y_label_formatter(&zfmt)
            .label_style((FAMILY, 12))
            .axis_desc_style((FAMILY, 13))
            .bold_line_style(BLACK.mix(0.1))
            .light_line_style(TRANSPARENT)
            .draw()
            .map_err(err)?;
        let soil = Rectangle::new([(x0, z0), (x1, ground)], RGBColor(200, 200, 200).filled());
        chart.draw_series([soil]).map_err(err)?;
        // left legs first (behind), then the trunk, then the right legs
        for side in [Side::Left, Side::Body, Side::Right] {
            let (c, w) = match side {
                Side::Left => (COLORS[1], 3),
                Side::Body => (BLACK, 5),
                Side::Right => (COLORS[0], 3),
            };
            for (_, line) in self.lines.iter().filter(|l| l.0 == side) {
                // a closed outline (a trunk of the kinematic tree) is filled
                // (edge by edge: a thick polyline folding back on itself
                // is drawn hollow)
                if side == Side::Body && line.len() >= 4 && line.first() == line.last() {
                    let fill = Polygon::new(line.clone(), BLACK.mix(0.3).filled());
                    chart.draw_series([fill]).map_err(err)?;
                    for e in line.windows(2) {
                        chart
                            .draw_series(LineSeries::new(e.to_vec(), c.stroke_width(w)))
                            .map_err(err)?;
                    }
                    continue;
                }
                chart
                    .draw_series(LineSeries::new(line.clone(), c.stroke_width(w)))
                    .map_err(err)?;
            }
        }
        for (name, q) in self.feet {
            let style = if active.contains(name) {
                RGBColor(200, 0, 0).filled()
            } else {
                RGBColor(200, 0, 0).stroke_width(2)
            };
            chart
                .draw_series([Circle::new(*q, 5, style)])
                .map_err(err)?;
        }
        Ok(())
    }
}
