//! The figures of `rbdgen ddp` and `rbdgen bench-ddp`, drawn with plotters
//! into PNG files: joint positions and velocities with their limits
//! ([`joints`]), torques with their limits and contact forces with the
//! friction cone ([`forces`]), convergence ([`convergence`]), the motion
//! as snapshots ([`motion`]) and the benchmark's times ([`bench`]).
//!
//! Every time axis carries the phase sequence: a gait diagram (stance bars
//! per contact, phase names) on top of the figure and each phase shaded in
//! every panel in the colour of its contact set. Ticks are at 1, 2, 5 ×
//! 10ᵏ steps (decades on log axes), labelled as a person writes them.
//! Text uses DejaVu Sans compiled into the binary (`assets/fonts/`), never
//! a system font.

pub mod bench;
#[cfg(test)]
mod content_tests;
pub mod convergence;
pub mod forces;
pub mod joints;
pub mod motion;
mod panel;

pub use panel::{Line, Panel};

use crate::ddp::files::{Kind, Run};
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// DejaVu Sans (Bitstream Vera license, `assets/fonts/LICENSE-DejaVu`).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The font family every text of the figures uses.
pub const FAMILY: &str = "sans-serif";

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("cannot draw {}: {message}", file.display())]
pub struct FigureError {
    /// The file.
    pub file: PathBuf,
    /// What failed.
    pub message: String,
}

/// Registers the embedded font (once per process).
fn init_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // the embedded file is a valid TrueType font; a failure would only
        // leave the text out
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// Draws `(width, height)` pixels into the PNG `file` with `draw`.
pub fn png(
    file: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
) -> Result<(), FigureError> {
    init_font();
    let fail = |message: String| FigureError {
        file: file.to_path_buf(),
        message,
    };
    let root = BitMapBackend::new(file, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    draw(&root).map_err(fail)?;
    root.present().map_err(|e| fail(e.to_string()))
}

/// A drawing error as text.
pub(crate) fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Series colours (a colour-blind friendly palette).
pub const COLORS: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

/// Light fills of the phases, one per distinct contact set.
const BANDS: [RGBColor; 6] = [
    RGBColor(222, 235, 247),
    RGBColor(254, 230, 206),
    RGBColor(229, 245, 224),
    RGBColor(239, 237, 245),
    RGBColor(255, 247, 188),
    RGBColor(240, 240, 240),
];

/// The phase sequence of a run on its time axis.
#[derive(Clone, Debug)]
pub struct Phases {
    /// `(start, end, fill, phase name, active contacts)` per phase, in order.
    pub bands: Vec<(f64, f64, RGBColor, String, Vec<String>)>,
    /// Times of the touchdown impacts (s).
    pub impacts: Vec<f64>,
    /// Every contact name.
    pub contacts: Vec<String>,
    /// The end of the motion (s).
    pub end: f64,
}

impl Phases {
    /// The phases of `run`: consecutive running nodes of one phase make a
    /// band; the fill is keyed by the contact set (flight is grey).
    pub fn of(run: &Run) -> Phases {
        let mut sets: Vec<Vec<String>> = Vec::new();
        let mut bands: Vec<(f64, f64, RGBColor, String, Vec<String>)> = Vec::new();
        let mut impacts = Vec::new();
        let end = run.time.last().copied().unwrap_or(1.0);
        for (k, kind) in run.kind.iter().enumerate() {
            match kind {
                Kind::Impact => impacts.push(run.time[k]),
                Kind::Terminal => {}
                Kind::Running => {
                    let (t0, t1) = (run.time[k], run.time[k + 1]);
                    let same = bands
                        .last()
                        .is_some_and(|b| b.3 == run.phase[k] && (b.1 - t0).abs() < 1e-12);
                    if same {
                        if let Some(b) = bands.last_mut() {
                            b.1 = t1;
                        }
                        continue;
                    }
                    let set = run.active[k].clone();
                    let fill = if set.is_empty() {
                        BANDS[5]
                    } else {
                        let i = sets.iter().position(|s| *s == set).unwrap_or_else(|| {
                            sets.push(set.clone());
                            sets.len() - 1
                        });
                        BANDS[i % 5]
                    };
                    bands.push((t0, t1, fill, run.phase[k].clone(), set));
                }
            }
        }
        Phases {
            bands,
            impacts,
            contacts: run.contacts.iter().map(|c| c.name.clone()).collect(),
            end,
        }
    }

    /// The gait diagram above each of `cols` columns of panels, its time
    /// axis aligned with theirs (same label area, margins and legend
    /// column as [`Panel`]).
    pub fn draw_diagrams<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        cols: usize,
    ) -> Result<(), String> {
        for a in area.split_evenly((1, cols.max(1))) {
            let w = a.dim_in_pixel().0 as i32;
            let (a, _) = a.split_horizontally(w - panel::LEGEND);
            self.draw_diagram(&a, panel::Y_LABELS)?;
        }
        Ok(())
    }

    /// Height (px) of the gait diagram drawn by [`Phases::draw_diagram`].
    pub fn diagram_height(&self) -> u32 {
        70 + 22 * self.contacts.len() as u32
    }

    /// The gait diagram: one row per contact, a bar where it is active, in
    /// the phase's fill, the phase names above where they fit.
    pub fn draw_diagram<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, plotters::coord::Shift>,
        y_label_area: u32,
    ) -> Result<(), String> {
        let n = self.contacts.len().max(1);
        let (xt, step) = ticks(0.0, self.end, 10);
        let yt: Vec<f64> = (0..n).map(|i| i as f64 + 0.5).collect();
        let names = self.contacts.clone();
        let yfmt = move |v: &f64| {
            let i = v.floor() as usize;
            names.get(n - 1 - i.min(n - 1)).cloned().unwrap_or_default()
        };
        let xfmt = |v: &f64| label(*v, step);
        let mut chart = ChartBuilder::on(area)
            .margin_left(6)
            .margin_right(20)
            .margin_top(34)
            .x_label_area_size(22)
            .y_label_area_size(y_label_area)
            .build_cartesian_2d(
                Ticked::new(0.0, self.end, xt),
                Ticked::new(0.0, n as f64, yt),
            )
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .label_style((FAMILY, 14))
            .draw()
            .map_err(err)?;
        for (t0, t1, fill, _, set) in &self.bands {
            for (i, c) in self.contacts.iter().enumerate() {
                if set.contains(c) {
                    let y = (n - 1 - i) as f64;
                    let r = Rectangle::new([(*t0, y + 0.15), (*t1, y + 0.85)], fill.filled());
                    chart.draw_series([r]).map_err(err)?;
                    let r = Rectangle::new([(*t0, y + 0.15), (*t1, y + 0.85)], BLACK.mix(0.4));
                    chart.draw_series([r]).map_err(err)?;
                }
            }
        }
        let plot = chart.plotting_area();
        let origin = area.get_pixel_range().0.start;
        let px = plot.get_pixel_range().0;
        let (px0, px1) = (px.start - origin, px.end - origin);
        let scale = (px1 - px0) as f64 / self.end.max(1e-9);
        let mut right = i32::MIN;
        let style = TextStyle::from((FAMILY, 13).into_font()).color(&BLACK);
        for (t0, t1, _, name, _) in &self.bands {
            let width = ((t1 - t0) * scale) as i32;
            let text = area.estimate_text_size(name, &style).map_err(err)?.0 as i32;
            let left = px0 + (t0 * scale) as i32 + (width - text) / 2;
            if text < width + 30 && left > right + 4 {
                area.draw_text(name, &style, (left, 12)).map_err(err)?;
                right = left + text;
            }
        }
        Ok(())
    }
}

/// A linear axis `[lo, hi]` whose ticks (and grid lines) are exactly
/// `ticks`.
#[derive(Clone, Debug)]
pub struct Ticked {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ticked {
    /// The axis (an empty range is widened by one).
    pub fn new(lo: f64, hi: f64, ticks: Vec<f64>) -> Ticked {
        let hi = if hi > lo { hi } else { lo + 1.0 };
        Ticked { lo, hi, ticks }
    }
}

impl plotters::coord::ranged1d::Ranged for Ticked {
    type FormatOption = plotters::coord::ranged1d::DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let r = (v - self.lo) / (self.hi - self.lo);
        limit.0 + (r * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<H: plotters::coord::ranged1d::KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.max_num_points() == 0 {
            return Vec::new();
        }
        self.ticks.clone()
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

/// Ticks at a 1, 2 or 5 × 10ᵏ step inside `[lo, hi]`, about `target` of
/// them, and the step.
pub fn ticks(lo: f64, hi: f64, target: usize) -> (Vec<f64>, f64) {
    let step = nice_step((hi - lo).abs(), target);
    let first = (lo / step - 1e-9).ceil();
    let mut t = Vec::new();
    let mut i = first;
    while times(i, step) <= hi + 1e-9 * step && t.len() < 1000 {
        t.push(times(i, step));
        i += 1.0;
    }
    (t, step)
}

/// `k · step` without the rounding noise of a decimal step (`-3 · 0.05` is
/// `-3 / 20 = -0.15`, not `-0.15000000000000002`).
fn times(k: f64, step: f64) -> f64 {
    if step < 1.0 {
        k / (1.0 / step).round()
    } else {
        k * step
    }
}

/// A 1, 2 or 5 × 10ᵏ step dividing `span` into about `target` parts.
pub fn nice_step(span: f64, target: usize) -> f64 {
    let span = if span.is_finite() && span > 0.0 {
        span
    } else {
        1.0
    };
    let raw = span / target.max(1) as f64;
    let e = raw.log10().floor();
    let base = 10f64.powf(e);
    let f = raw / base;
    let m = if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * base
}

/// `[lo, hi]` widened to multiples of a nice step, with its ticks.
pub fn nice_range(lo: f64, hi: f64, target: usize) -> (f64, f64, Vec<f64>, f64) {
    let (lo, hi) = if hi - lo > 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        (lo, hi)
    } else {
        let d = lo.abs().max(1e-3) * 0.1;
        (lo - d, hi + d)
    };
    let step = nice_step(hi - lo, target);
    let (lo, hi) = (
        times((lo / step).floor(), step),
        times((hi / step).ceil(), step),
    );
    let (t, step) = ticks(lo, hi, ((hi - lo) / step).round() as usize);
    (lo, hi, t, step)
}

fn superscript(n: i32) -> String {
    let digits = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if n < 0 {
        s.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        s.push(digits[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// A tick value on a linear axis with step `step`: as many decimals as
/// the step needs, `m×10ᵏ` beyond ±10⁵ or below 10⁻³.
pub fn label(v: f64, step: f64) -> String {
    if v.abs() < step * 1e-6 {
        return "0".into();
    }
    let big = v.abs() >= 1e5 || step < 1e-3;
    if big {
        let e = v.abs().log10().floor() as i32;
        let m = v / 10f64.powi(e);
        let digits = ((e as f64) - step.log10().floor()).clamp(0.0, 6.0) as usize;
        let m = format!("{m:.digits$}");
        let m = m.trim_end_matches('0').trim_end_matches('.');
        return if m == "1" {
            format!("10{}", superscript(e))
        } else {
            format!("{m}×10{}", superscript(e))
        };
    }
    let decimals = (-(step.log10() + 1e-9).floor()).max(0.0) as usize;
    format!("{v:.decimals$}")
}

/// A tick on a log axis given as its exponent `e` (value `10^e`).
pub fn log_label(e: f64) -> String {
    let k = e.floor();
    let m = 10f64.powf(e - k);
    let k = k as i32;
    let mant = m.round() as i32;
    if (-3..=4).contains(&k) {
        let v = mant as f64 * 10f64.powi(k);
        let decimals = (-k).max(0) as usize;
        return format!("{v:.decimals$}");
    }
    if mant == 1 {
        format!("10{}", superscript(k))
    } else {
        format!("{mant}×10{}", superscript(k))
    }
}

/// A log axis over `[lo, hi]` (exponents): whole decades, with 2× and 5×
/// when it spans fewer than three; the range widened to the ticks.
pub fn log_range(lo: f64, hi: f64) -> (f64, f64, Vec<f64>) {
    let (lo, hi) = if hi - lo < 1e-9 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    };
    let (a, b) = (lo.floor(), hi.ceil());
    let decades = (b - a) as usize;
    let every = decades.div_ceil(8).max(1);
    let mut t = Vec::new();
    let mut k = a;
    while k <= b + 1e-9 {
        t.push(k);
        if decades < 3 && k < b {
            t.push(k + 2f64.log10());
            t.push(k + 5f64.log10());
        }
        k += every as f64;
    }
    (a, b, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_one_two_or_five_times_a_power_of_ten() {
        assert_eq!(nice_step(171.1, 5), 50.0);
        assert_eq!(nice_step(0.35, 8), 0.05);
        assert_eq!(nice_step(3.0, 3), 1.0);
        assert!((nice_step(1.7e-4, 5) - 5e-5).abs() < 1e-18);
        let (t, step) = ticks(0.0, 171.1, 5);
        assert_eq!((t, step), (vec![0.0, 50.0, 100.0, 150.0], 50.0));
        let (lo, hi, t, _) = nice_range(-0.13, 0.021, 5);
        assert_eq!((lo, hi), (-0.15, 0.05));
        assert_eq!(t.len(), 5);
    }

    #[test]
    fn labels_read_as_a_person_writes_them() {
        // floating-point noise never shows
        assert_eq!(label(0.1 + 0.2, 0.05), "0.30");
        assert_eq!(label(-1e-17, 0.05), "0");
        assert_eq!(label(150.0, 50.0), "150");
        assert_eq!(label(2e5, 1e5), "2×10⁵");
        assert_eq!(label(1e6, 5e5), "10⁶");
        assert_eq!(log_label(-4.0), "10⁻⁴");
        assert_eq!(log_label(2f64.log10()), "2");
        assert_eq!(log_label(-2.0), "0.01");
        assert_eq!(log_label(5.0 + 5f64.log10()), "5×10⁵");
        let (a, b, t) = log_range(1.0, 2.2);
        assert_eq!((a, b), (1.0, 3.0));
        assert_eq!(t.len(), 7, "two decades: 1, 2, 5 in each, and the top");
    }
}
