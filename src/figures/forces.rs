//! Contact forces per contact over time: the normal force, the tangential
//! magnitude and the friction-cone bound `μ f_n`, touchdowns marked.

use super::joints::steps;
use super::{COLORS, FigureError, Line, Panel, Phases, png};
use crate::ddp::files::Run;
use std::path::Path;

/// `forces.png`: one panel per contact.
pub fn forces(file: &Path, run: &Run) -> Result<(), FigureError> {
    let phases = Phases::of(run);
    let n = run.contacts.len().max(1);
    let cols = 2usize.min(n);
    let rows = n.div_ceil(cols);
    let (w, head, row) = (1500u32, phases.diagram_height(), 320u32);
    let t1 = phases.end;
    png(file, (w, head + rows as u32 * row), |root| {
        let (top, rest) = root.split_vertically(head);
        phases.draw_diagrams(&top, cols)?;
        let cells = rest.split_evenly((rows, cols));
        for (i, (c, area)) in run.contacts.iter().zip(&cells).enumerate() {
            let normal: Vec<Option<f64>> = run
                .forces
                .iter()
                .map(|f| f.as_ref().map(|f| f[i][2]))
                .collect();
            let tangential: Vec<Option<f64>> = run
                .forces
                .iter()
                .map(|f| f.as_ref().map(|f| f[i][0].hypot(f[i][1])))
                .collect();
            let tname = match (c.axes.contains('x'), c.axes.contains('y')) {
                (true, true) => "|tangential| √(fx² + fy²)",
                _ => "|tangential| |fx|",
            };
            let mut lines = vec![
                Line::solid(
                    "normal fz",
                    COLORS[0],
                    steps(&run.time, normal.iter().copied()),
                ),
                Line::solid(tname, COLORS[1], steps(&run.time, tangential.into_iter())),
            ];
            if let Some(mu) = run.friction {
                let bound = normal.iter().map(|f| f.map(|f| mu * f.max(0.0)));
                let mut l = Line::solid(
                    format!("friction bound μ·fz (μ = {mu})"),
                    COLORS[1],
                    steps(&run.time, bound),
                );
                l.dashed = true;
                lines.push(l);
            }
            Panel {
                title: format!("contact force on {}", c.name),
                x_desc: "time (s)".into(),
                y_desc: "force (N)".into(),
                x: (0.0, t1),
                lines,
                marks: phases.impacts.clone(),
                marks_label: Some("touchdown (impulse)".into()),
                include_y: vec![0.0],
                ..Panel::default()
            }
            .draw(area, Some(&phases))?;
        }
        Ok(())
    })
}
