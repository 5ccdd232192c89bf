//! The solver's convergence per iteration (from its `IterationStats`):
//! cost, control gradient, regularization, step length, constraint
//! violations and the expected and actual decrease, with the
//! augmented-Lagrangian updates marked. A cost that reaches 0 or below
//! (log barriers) is plotted as cost − its minimum + a floor, labelled so,
//! on the same log axis ([`cost_series`]).

use super::{COLORS, FigureError, Line, Panel, png};
use rbdgen_ddp::IterationStats;
use std::path::Path;

/// What the cost panel plots: the points `(iteration, value)`, the panel's
/// title and the y axis's description.
#[derive(Clone, Debug, PartialEq)]
pub struct CostSeries {
    /// `(iteration, plotted value)`; a non-finite cost stays non-finite (a gap).
    pub points: Vec<(f64, f64)>,
    /// The panel's title.
    pub title: String,
    /// The y axis's description.
    pub y_desc: String,
}

/// The cost per iteration as the log axis can show it: the cost itself when
/// every finite cost is positive, else cost − min(cost) + a floor (10⁻⁶ of
/// the costs' range, or of max(|min|, 1) when they are all equal), so every
/// finite point is finite and positive, with the minimum and the floor in
/// the title.
pub fn cost_series(history: &[IterationStats]) -> CostSeries {
    let pts: Vec<(f64, f64)> = history
        .iter()
        .map(|h| (h.iteration as f64, h.cost))
        .collect();
    let finite = pts.iter().map(|p| p.1).filter(|c| c.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |a, c| {
        (a.0.min(c), a.1.max(c))
    });
    // (no finite cost: lo = +inf, the plain series of gaps)
    if lo > 0.0 {
        return CostSeries {
            points: pts,
            title: "cost (costs + barriers + AL terms)".into(),
            y_desc: "cost (–)".into(),
        };
    }
    let range = hi - lo;
    let floor = 1e-6
        * if range > 0.0 {
            range
        } else {
            lo.abs().max(1.0)
        };
    let floor = if floor.is_finite() && floor > 0.0 {
        floor
    } else {
        f64::MIN_POSITIVE
    };
    CostSeries {
        points: pts.iter().map(|&(i, c)| (i, c - lo + floor)).collect(),
        title: format!("cost − its minimum (min {lo:.4e} ≤ 0; floor {floor:.1e} added)"),
        y_desc: "cost − min + floor (–)".into(),
    }
}

/// `convergence.png`: six panels over the iterations of `history`.
pub fn convergence(
    file: &Path,
    title: &str,
    history: &[IterationStats],
) -> Result<(), FigureError> {
    let it: Vec<f64> = history.iter().map(|h| h.iteration as f64).collect();
    let x = (
        it.first().copied().unwrap_or(0.0).min(1.0),
        it.last().copied().unwrap_or(1.0).max(2.0),
    );
    let series = |f: &dyn Fn(&IterationStats) -> f64| -> Vec<(f64, f64)> {
        it.iter().zip(history).map(|(&i, h)| (i, f(h))).collect()
    };
    // the first iteration of each augmented-Lagrangian update after the first
    let marks: Vec<f64> = history
        .windows(2)
        .filter(|w| w[1].outer != w[0].outer)
        .map(|w| w[1].iteration as f64 - 0.5)
        .collect();
    let panel = |title: &str, y: &str, log: bool, lines: Vec<Line>| Panel {
        title: title.into(),
        x_desc: "iteration".into(),
        y_desc: y.into(),
        x,
        lines,
        log_y: log,
        marks: marks.clone(),
        marks_label: Some("AL multiplier update".into()),
        integer_x: true,
        ..Panel::default()
    };
    let cost = cost_series(history);
    let mut step = Line::solid("step α", COLORS[0], series(&|h| h.alpha));
    step.markers = true;
    let panels = [
        panel(
            &cost.title,
            &cost.y_desc,
            true,
            vec![Line::solid("cost", COLORS[0], cost.points.clone())],
        ),
        panel(
            "control gradient",
            "max |Q_u| (–)",
            true,
            vec![Line::solid("|grad|", COLORS[0], series(&|h| h.grad))],
        ),
        panel(
            "regularization",
            "μ (–)",
            true,
            vec![Line::solid("regularization", COLORS[0], series(&|h| h.reg))],
        ),
        Panel {
            y_fixed: Some((0.0, 1.05)),
            ..panel("accepted step length", "α (–)", false, vec![step])
        },
        panel(
            "constraint violation",
            "violation (N, N·m or m)",
            true,
            vec![
                Line::solid(
                    "inequality (torque, friction)",
                    COLORS[0],
                    series(&|h| h.violation),
                ),
                Line::solid("switching |g| (m)", COLORS[1], series(&|h| h.switching)),
                Line::solid("gaps max|f(x,u) − x⁺|", COLORS[2], series(&|h| h.gaps)),
            ],
        ),
        panel(
            "decrease per iteration",
            "cost decrease (–)",
            true,
            vec![
                Line::solid("expected −ΔV(α)", COLORS[0], series(&|h| h.dv_expected)),
                Line::solid("actual", COLORS[1], series(&|h| h.dv)),
            ],
        ),
    ];
    png(file, (1500, 1250), |root| {
        let (top, rest) = root.split_vertically(40);
        let style = plotters::style::TextStyle::from((super::FAMILY, 20).into_font());
        top.draw_text(&format!("Convergence: {title}"), &style, (16, 10))
            .map_err(super::err)?;
        for (p, area) in panels.iter().zip(rest.split_evenly((3, 2)).iter()) {
            p.draw(area, None)?;
        }
        Ok(())
    })
}

use plotters::style::IntoFont;
