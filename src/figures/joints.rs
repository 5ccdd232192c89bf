//! Joint positions and velocities with their URDF limits, and torques with
//! their limits, over time: one row of panels per group of coordinates
//! (the base's translation, its rotation, each leg).

use super::{COLORS, FigureError, Line, Panel, Phases, png};
use crate::ddp::files::Run;
use plotters::prelude::*;
use std::path::Path;

/// Coordinates drawn together, with their units.
#[derive(Clone, Debug)]
pub struct JointGroup {
    /// Panel title.
    pub title: String,
    /// Coordinate indices.
    pub coords: Vec<usize>,
    /// Unit of position (`m` or `rad`).
    pub unit: &'static str,
}

/// Groups of `run`'s coordinates: the root's translations, its rotations,
/// then one group per subtree hanging off the root (a leg), named after
/// the contact in it if there is one. `model` gives the tree and the joint
/// kinds; without it, non-root coordinates form one group.
pub fn groups(run: &Run, model: Option<&rbdgen_codegen::Model>) -> Vec<JointGroup> {
    let names = &run.coordinates;
    let is_root = |i: usize| names[i].starts_with("root_");
    let mut out = Vec::new();
    let trans: Vec<usize> = (0..names.len())
        .filter(|&i| is_root(i) && !names[i].starts_with("root_r"))
        .collect();
    let rot: Vec<usize> = (0..names.len())
        .filter(|&i| names[i].starts_with("root_r"))
        .collect();
    if !trans.is_empty() {
        out.push(JointGroup {
            title: "base translation".into(),
            coords: trans,
            unit: "m",
        });
    }
    if !rot.is_empty() {
        out.push(JointGroup {
            title: "base rotation (Z-Y-X Euler angles)".into(),
            coords: rot,
            unit: "rad",
        });
    }
    let rest: Vec<usize> = (0..names.len()).filter(|&i| !is_root(i)).collect();
    let Some(m) = model.filter(|m| m.bodies.len() == names.len()) else {
        if !rest.is_empty() {
            out.push(JointGroup {
                title: "joints".into(),
                coords: rest,
                unit: "rad",
            });
        }
        return out;
    };
    // the top of each coordinate's branch below the root chain
    let top = |mut i: usize| {
        while let Some(p) = m.bodies[i].parent.filter(|&p| !is_root(p)) {
            i = p;
        }
        i
    };
    let mut tops: Vec<usize> = Vec::new();
    for &i in &rest {
        let t = top(i);
        if !tops.contains(&t) {
            tops.push(t);
        }
    }
    for t in tops {
        let coords: Vec<usize> = rest.iter().copied().filter(|&i| top(i) == t).collect();
        let contact = m.contacts.iter().find(|c| {
            m.links
                .iter()
                .find(|l| l.name == c.link)
                .and_then(|l| l.body)
                .is_some_and(|b| top(b) == t && !is_root(b))
        });
        let prismatic = coords.iter().all(|&i| {
            matches!(
                m.bodies[i].joint,
                rbdgen_codegen::model::JointKind::Prismatic { .. }
            )
        });
        out.push(JointGroup {
            title: match contact {
                Some(c) => format!("leg of {}", c.name),
                None => format!("joints below {}", names[t]),
            },
            coords,
            unit: if prismatic { "m" } else { "rad" },
        });
    }
    out
}

/// Steps of a piecewise-constant signal over the running nodes: `(t_k, v)`
/// and `(t_k+1, v)` per node with a value, a gap (NaN) elsewhere.
pub(crate) fn steps(time: &[f64], values: impl Iterator<Item = Option<f64>>) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for (k, v) in values.enumerate() {
        match v {
            Some(v) if k + 1 < time.len() => {
                out.push((time[k], v));
                out.push((time[k + 1], v));
            }
            _ => out.push((time[k], f64::NAN)),
        }
    }
    out
}

/// Dashed limit lines per joint `(name, colour, (lower, upper))`: joints
/// sharing a pair of limits get one black pair labelled with its value, a
/// joint with limits of its own a pair in its colour.
fn limit_lines(limits: &[(&str, RGBColor, (f64, f64))], unit: &str, t1: f64, out: &mut Vec<Line>) {
    let mut pairs: Vec<(f64, f64)> = Vec::new();
    for l in limits {
        if !pairs.contains(&l.2) {
            pairs.push(l.2);
        }
    }
    for pair in pairs {
        let with: Vec<_> = limits.iter().filter(|l| l.2 == pair).collect();
        if let [(name, c, _)] = with[..] {
            limit_pair(format!("{name} limits"), *c, pair, t1, out);
        } else {
            let (lo, hi) = pair;
            let text = if lo == -hi {
                format!("limit ±{hi} {unit}")
            } else {
                format!("limits [{lo}, {hi}] {unit}")
            };
            limit_pair(text, BLACK, pair, t1, out);
        }
    }
}

fn limit_pair(text: String, c: RGBColor, (lo, hi): (f64, f64), t1: f64, out: &mut Vec<Line>) {
    let label = Some(text);
    if lo.is_finite() {
        out.push(Line::level(label.clone(), c, lo, 0.0, t1));
    }
    if hi.is_finite() {
        out.push(Line::level(
            if lo.is_finite() { None } else { label },
            c,
            hi,
            0.0,
            t1,
        ));
    }
}

/// `joints.png`: positions (left) and velocities (right) per group, with
/// the URDF limits dashed in the joint's colour.
pub fn joints(file: &Path, run: &Run, groups: &[JointGroup]) -> Result<(), FigureError> {
    let phases = Phases::of(run);
    let rows = groups.len().max(1) as u32;
    let (w, head, row) = (1500u32, phases.diagram_height(), 300u32);
    let nv = run.nv();
    let t1 = phases.end;
    png(file, (w, head + rows * row), |root| {
        let (top, rest) = root.split_vertically(head);
        phases.draw_diagrams(&top, 2)?;
        let cells = rest.split_evenly((rows as usize, 2));
        for (g, pair) in groups.iter().zip(cells.chunks(2)) {
            let labels: Vec<&String> = g.coords.iter().map(|&i| &run.coordinates[i]).collect();
            for (col, area) in pair.iter().enumerate() {
                let mut lines = Vec::new();
                let mut limits = Vec::new();
                for (j, &i) in g.coords.iter().enumerate() {
                    let c = COLORS[j % COLORS.len()];
                    let off = if col == 0 { i } else { nv + i };
                    let pts = run
                        .time
                        .iter()
                        .zip(&run.xs)
                        .map(|(&t, x)| (t, x[off]))
                        .collect();
                    lines.push(Line::solid(labels[j].as_str(), c, pts));
                    let lim = if col == 0 {
                        run.position_limits[i]
                    } else {
                        let v = run.velocity_limits[i];
                        (-v, v)
                    };
                    limits.push((labels[j].as_str(), c, lim));
                }
                let (what, unit) = if col == 0 {
                    ("position", g.unit.to_string())
                } else {
                    ("velocity", format!("{}/s", g.unit))
                };
                let finite: Vec<_> = limits
                    .into_iter()
                    .filter(|l| l.2.0.is_finite() || l.2.1.is_finite())
                    .collect();
                let base = g
                    .coords
                    .iter()
                    .all(|&i| run.coordinates[i].starts_with("root_"));
                let note = if finite.is_empty() && !base {
                    " (no URDF limits)"
                } else {
                    ""
                };
                limit_lines(&finite, &unit, t1, &mut lines);
                Panel {
                    title: format!("{}: {what}{note}", g.title),
                    x_desc: "time (s)".into(),
                    y_desc: format!("{what} ({unit})"),
                    x: (0.0, t1),
                    lines,
                    ..Panel::default()
                }
                .draw(area, Some(&phases))?;
            }
        }
        Ok(())
    })
}

/// `torques.png`: the controls per group (piecewise constant over each
/// running step), with the torque limits dashed.
pub fn torques(file: &Path, run: &Run, groups: &[JointGroup]) -> Result<(), FigureError> {
    let phases = Phases::of(run);
    let groups: Vec<&JointGroup> = groups
        .iter()
        .filter(|g| g.coords.iter().any(|i| run.actuated.contains(i)))
        .collect();
    let cols = 2usize.min(groups.len().max(1));
    let rows = groups.len().div_ceil(cols).max(1);
    let (w, head, row) = (1500u32, phases.diagram_height(), 320u32);
    let t1 = phases.end;
    png(file, (w, head + rows as u32 * row), |root| {
        let (top, rest) = root.split_vertically(head);
        phases.draw_diagrams(&top, cols)?;
        let cells = rest.split_evenly((rows, cols));
        for (g, area) in groups.iter().zip(&cells) {
            let mut lines = Vec::new();
            let mut limits = Vec::new();
            let unit = if g.unit == "m" { "N" } else { "N·m" };
            for (j, &i) in g.coords.iter().enumerate() {
                let Some(u) = run.actuated.iter().position(|&a| a == i) else {
                    continue;
                };
                let c = COLORS[j % COLORS.len()];
                let name = &run.coordinates[i];
                let pts = steps(&run.time, run.us.iter().map(|x| x.as_ref().map(|x| x[u])));
                lines.push(Line::solid(name.clone(), c, pts));
                if let Some((lim, _)) = &run.torque_limits {
                    limits.push((name.as_str(), c, lim[u]));
                }
            }
            limit_lines(&limits, unit, t1, &mut lines);
            let source = run
                .torque_limits
                .as_ref()
                .map_or(String::new(), |(_, s)| format!(" (limits: {s})"));
            Panel {
                title: format!("{}: torque{source}", g.title),
                x_desc: "time (s)".into(),
                y_desc: format!("torque ({unit})"),
                x: (0.0, t1),
                lines,
                include_y: vec![0.0],
                ..Panel::default()
            }
            .draw(area, Some(&phases))?;
        }
        Ok(())
    })
}
