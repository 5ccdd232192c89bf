//! The motion as snapshots: a grid of side views `(x, z)` at evenly spaced
//! times, each with metre axes at one scale, the ground, the time and
//! phase, and a marker on every foot (filled: in contact).

use super::{COLORS, FAMILY, FigureError, Ticked, err, label, nice_step, png, ticks};
use crate::ddp_files::{Kind, Run};
use crate::ddp_frames::{Side, Stick};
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
    let cols = 4usize;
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
    let (zlo, zhi) = (zlo - 0.05, zhi + 0.08);
    let (pw, ph) = (360u32, 360u32);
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
            &format!("{}: snapshots (side view). {key}", run.title),
            &style,
            (12, 10),
        )
        .map_err(err)?;
        let cells = rest.split_evenly((rows, cols));
        for (&k, area) in ks.iter().zip(&cells) {
            let s = &frames[k];
            let p = pts(s);
            let cx = p.iter().map(|q| q.0).sum::<f64>() / p.len().max(1) as f64;
            // equal scale: the window's aspect follows the panel's plot area
            let plot_w = pw as f64 - 70.0;
            let plot_h = ph as f64 - 80.0;
            let span_x = (2.0 * half_w).max((zhi - zlo) * plot_w / plot_h);
            let span_z = span_x * plot_h / plot_w;
            let (x0, x1) = (cx - span_x / 2.0, cx + span_x / 2.0);
            let (z0, z1) = (zlo, zlo + span_z);
            let (xt, xs) = ticks(x0, x1, 4);
            let (zt, zs) = ticks(z0, z1, 4);
            let xs = xs.max(nice_step(span_x, 4));
            let xfmt = |v: &f64| label(*v, xs);
            let zfmt = |v: &f64| label(*v, zs);
            let title = format!("t = {:.3} s, {}", run.time[k], run.phase[k]);
            let mut chart = ChartBuilder::on(area)
                .caption(title, (FAMILY, 15))
                .margin(6)
                .x_label_area_size(36)
                .y_label_area_size(52)
                .build_cartesian_2d(Ticked::new(x0, x1, xt), Ticked::new(z0, z1, zt))
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("x (m)")
                .y_desc("z (m)")
                .x_label_formatter(&xfmt)
                .y_label_formatter(&zfmt)
                .label_style((FAMILY, 12))
                .axis_desc_style((FAMILY, 13))
                .bold_line_style(BLACK.mix(0.1))
                .light_line_style(TRANSPARENT)
                .draw()
                .map_err(err)?;
            let ground = Rectangle::new(
                [(x0, z0), (x1, run.ground)],
                RGBColor(200, 200, 200).filled(),
            );
            chart.draw_series([ground]).map_err(err)?;
            // left legs first (behind), then the trunk, then the right legs
            for side in [Side::Left, Side::Body, Side::Right] {
                let (c, w) = match side {
                    Side::Left => (COLORS[1], 3),
                    Side::Body => (BLACK, 5),
                    Side::Right => (COLORS[0], 3),
                };
                for (_, line) in s.lines.iter().filter(|l| l.0 == side) {
                    chart
                        .draw_series(LineSeries::new(line.clone(), c.stroke_width(w)))
                        .map_err(err)?;
                }
            }
            for (name, q) in &s.feet {
                let on = run.active[k].contains(name);
                let style = if on {
                    RGBColor(200, 0, 0).filled()
                } else {
                    RGBColor(200, 0, 0).stroke_width(2)
                };
                chart
                    .draw_series([Circle::new(*q, 5, style)])
                    .map_err(err)?;
            }
        }
        Ok(())
    })
}
