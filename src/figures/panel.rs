//! One chart of lines over a shared x axis (time or iteration), with
//! optional phase shading, vertical marks and a legend.

use super::{FAMILY, Phases, Ticked, err, label, log_label, log_range, nice_range, ticks};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One series.
#[derive(Clone, Debug)]
pub struct Line {
    /// Legend entry (`None`: not in the legend).
    pub label: Option<String>,
    /// Colour.
    pub color: RGBColor,
    /// Points `(x, y)`; non-finite ones are skipped (a gap).
    pub points: Vec<(f64, f64)>,
    /// Dashed (limits, bounds).
    pub dashed: bool,
    /// Drawn as markers instead of a line.
    pub markers: bool,
}

impl Line {
    /// A solid line.
    pub fn solid(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Line {
        Line {
            label: Some(label.into()),
            color,
            points,
            dashed: false,
            markers: false,
        }
    }

    /// A dashed horizontal line at `y` over `[x0, x1]`.
    pub fn level(label: Option<String>, color: RGBColor, y: f64, x0: f64, x1: f64) -> Line {
        Line {
            label,
            color,
            points: vec![(x0, y), (x1, y)],
            dashed: true,
            markers: false,
        }
    }
}

/// A chart's content and axes.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// x-axis description with unit.
    pub x_desc: String,
    /// y-axis description with unit.
    pub y_desc: String,
    /// x range.
    pub x: (f64, f64),
    /// The series.
    pub lines: Vec<Line>,
    /// Log-scaled y (values ≤ 0 are skipped).
    pub log_y: bool,
    /// Vertical dashed marks `(x, colour)`, with one legend entry.
    pub marks: Vec<f64>,
    /// The marks' legend entry.
    pub marks_label: Option<String>,
    /// Integer ticks only on x (iterations).
    pub integer_x: bool,
    /// y values the range must include (e.g. 0).
    pub include_y: Vec<f64>,
    /// A fixed linear y range instead of the data's.
    pub y_fixed: Option<(f64, f64)>,
}

/// Width (px) of the legend column right of a panel's chart.
pub(crate) const LEGEND: i32 = 240;

/// Width (px) of the y labels and description left of a chart.
pub(crate) const Y_LABELS: u32 = 78;

/// Legend entries (name, colour, dashed) in a column beside the chart.
fn draw_legend<DB: DrawingBackend>(
    key: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor, bool)],
) -> Result<(), String> {
    let style = TextStyle::from((FAMILY, 12).into_font()).color(&BLACK);
    for (i, (name, c, dashed)) in entries.iter().enumerate() {
        let y = 44 + 20 * i as i32;
        if *dashed {
            for x in [4, 14, 24] {
                key.draw(&PathElement::new(
                    vec![(x, y), (x + 6, y)],
                    c.stroke_width(2),
                ))
                .map_err(err)?;
            }
        } else {
            key.draw(&PathElement::new(vec![(4, y), (30, y)], c.stroke_width(3)))
                .map_err(err)?;
        }
        key.draw_text(name, &style, (36, y - 7)).map_err(err)?;
    }
    Ok(())
}

fn finite_points(l: &Line, log: bool) -> Vec<(f64, f64)> {
    l.points
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite() && (!log || p.1 > 0.0))
        .map(|&(x, y)| (x, if log { y.log10() } else { y }))
        .collect()
}

/// Splits a series at non-finite points so gaps are not bridged.
fn segments(l: &Line, log: bool) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![Vec::new()];
    for &(x, y) in &l.points {
        let ok = x.is_finite() && y.is_finite() && (!log || y > 0.0);
        if ok {
            if let Some(s) = out.last_mut() {
                s.push((x, if log { y.log10() } else { y }));
            }
        } else if out.last().is_some_and(|s| !s.is_empty()) {
            out.push(Vec::new());
        }
    }
    out.retain(|s| !s.is_empty());
    out
}

impl Panel {
    /// Draws the panel into `area`, with `phases` shaded (time axes).
    pub fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        phases: Option<&Phases>,
    ) -> Result<(), String> {
        let log = self.log_y;
        let mut ys: Vec<f64> = self
            .lines
            .iter()
            .flat_map(|l| finite_points(l, log))
            .map(|p| p.1)
            .collect();
        ys.extend(
            self.include_y
                .iter()
                .filter(|y| y.is_finite() && (!log || **y > 0.0))
                .map(|&y| if log { y.log10() } else { y }),
        );
        let (lo, hi) = ys
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| {
                (a.min(y), b.max(y))
            });
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        let (ylo, yhi, yt, ystep) = if let Some((a, b)) = self.y_fixed {
            let (t, step) = ticks(a, b, 5);
            (a, b, t, step)
        } else if log {
            let (a, b, t) = log_range(lo, hi);
            (a, b, t, 1.0)
        } else {
            // a little air, but never across zero
            let pad = 0.03 * (hi - lo);
            let a = if lo >= 0.0 && lo - pad < 0.0 {
                0.0
            } else {
                lo - pad
            };
            let b = if hi <= 0.0 && hi + pad > 0.0 {
                0.0
            } else {
                hi + pad
            };
            nice_range(a, b, 5)
        };
        let (x0, x1) = if self.x.1 > self.x.0 {
            self.x
        } else {
            (self.x.0, self.x.0 + 1.0)
        };
        let (mut xt, mut xstep) = ticks(x0, x1, 8);
        if self.integer_x && xstep < 1.0 {
            (xt, xstep) = ticks(x0, x1, ((x1 - x0).round() as usize).max(1));
            xstep = xstep.max(1.0);
            xt.retain(|v| v.fract() == 0.0);
        }
        let legend: Vec<(String, RGBColor, bool)> = self
            .marks_label
            .iter()
            .filter(|_| !self.marks.is_empty())
            .map(|l| (l.clone(), RGBColor(90, 90, 90), true))
            .chain(
                self.lines
                    .iter()
                    .filter(|l| !segments(l, log).is_empty())
                    .filter_map(|l| l.label.clone().map(|n| (n, l.color, l.dashed))),
            )
            .collect();
        let (area, key) = if legend.is_empty() {
            (area.clone(), None)
        } else {
            let w = area.dim_in_pixel().0 as i32;
            let (a, b) = area.split_horizontally(w - LEGEND);
            (a, Some(b))
        };
        let area = &area;
        let xfmt = |v: &f64| label(*v, xstep);
        let yfmt = |v: &f64| if log { log_label(*v) } else { label(*v, ystep) };
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, (FAMILY, 17))
            .margin(6)
            .margin_right(20)
            .x_label_area_size(42)
            .y_label_area_size(Y_LABELS)
            .build_cartesian_2d(Ticked::new(x0, x1, xt), Ticked::new(ylo, yhi, yt))
            .map_err(err)?;
        if let Some(p) = phases {
            let bands = p.bands.iter().map(|(t0, t1, fill, _, _)| {
                Rectangle::new([(t0.max(x0), ylo), (t1.min(x1), yhi)], fill.filled())
            });
            chart.draw_series(bands).map_err(err)?;
        }
        chart
            .configure_mesh()
            .x_desc(&self.x_desc)
            .y_desc(&self.y_desc)
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .label_style((FAMILY, 13))
            .axis_desc_style((FAMILY, 14))
            .bold_line_style(BLACK.mix(0.12))
            .light_line_style(TRANSPARENT)
            .draw()
            .map_err(err)?;
        for &m in &self.marks {
            let s =
                DashedLineSeries::new([(m, ylo), (m, yhi)], 4, 4, BLACK.mix(0.6).stroke_width(1));
            chart.draw_series(s).map_err(err)?;
        }
        for l in &self.lines {
            let style = l.color.stroke_width(if l.dashed { 1 } else { 2 });
            for seg in segments(l, log) {
                if l.markers {
                    let dots = seg.into_iter().map(|p| Circle::new(p, 3, l.color.filled()));
                    chart.draw_series(dots).map_err(err)?;
                } else if l.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(seg, 6, 4, style))
                        .map_err(err)?;
                } else {
                    chart
                        .draw_series(LineSeries::new(seg, style))
                        .map_err(err)?;
                }
            }
        }
        if let Some(key) = key {
            draw_legend(&key, &legend)?;
        }
        Ok(())
    }
}
