//! `bench_ddp.png`: the time of every run per method on a log axis, the
//! median marked and written under each method.

use super::{COLORS, FAMILY, FigureError, Ticked, err, log_label, log_range, png};
use plotters::prelude::*;
use std::path::Path;

/// One column of points per method (`series`: name, seconds per run).
pub fn strip(file: &Path, title: &str, series: &[(&str, Vec<f64>)]) -> Result<(), FigureError> {
    let logs: Vec<f64> = series
        .iter()
        .flat_map(|s| {
            s.1.iter()
                .filter(|v| **v > 0.0 && v.is_finite())
                .map(|v| v.log10())
        })
        .collect();
    let (lo, hi) = logs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
            (a.0.min(v), a.1.max(v))
        });
    let (lo, hi) = if lo.is_finite() {
        (lo, hi)
    } else {
        (-1.0, 0.0)
    };
    let (ylo, yhi, yt) = log_range(lo, hi);
    let n = series.len().max(1);
    let medians: Vec<f64> = series
        .iter()
        .map(|(_, v)| {
            let mut s = v.clone();
            s.sort_by(f64::total_cmp);
            s.get(s.len() / 2).copied().unwrap_or(f64::NAN)
        })
        .collect();
    let names: Vec<String> = series
        .iter()
        .zip(&medians)
        .map(|((name, _), m)| format!("{name} (median {})", seconds(*m)))
        .collect();
    png(file, (1000, 620), |root| {
        let xt: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let xfmt = |v: &f64| names.get(v.round() as usize).cloned().unwrap_or_default();
        let yfmt = |v: &f64| log_label(*v);
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FAMILY, 20))
            .margin(12)
            .margin_right(30)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(
                Ticked::new(-0.5, n as f64 - 0.5, xt),
                Ticked::new(ylo, yhi, yt),
            )
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc("method")
            .y_desc("time per run (s, log scale)")
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 15))
            .bold_line_style(BLACK.mix(0.12))
            .light_line_style(TRANSPARENT)
            .draw()
            .map_err(err)?;
        for (i, (_, v)) in series.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            let pts = v
                .iter()
                .enumerate()
                .filter(|(_, y)| **y > 0.0)
                .map(|(j, &y)| {
                    // deterministic jitter so equal times stay visible
                    let dx = (((j * 37) % 21) as f64 - 10.0) * 0.012;
                    Circle::new((i as f64 + dx, y.log10()), 4, c.mix(0.6).filled())
                });
            chart.draw_series(pts).map_err(err)?;
            if medians[i] > 0.0 {
                let m = medians[i].log10();
                let bar = [(i as f64 - 0.25, m), (i as f64 + 0.25, m)];
                chart
                    .draw_series(LineSeries::new(bar, BLACK.stroke_width(3)))
                    .map_err(err)?;
            }
        }
        Ok(())
    })
}

/// A time with three significant digits in s or ms.
fn seconds(s: f64) -> String {
    if !s.is_finite() {
        "–".into()
    } else if s < 1.0 {
        let ms = s * 1e3;
        let d = if ms >= 100.0 {
            0
        } else if ms >= 10.0 {
            1
        } else {
            2
        };
        format!("{ms:.d$} ms")
    } else {
        format!("{s:.3} s")
    }
}
