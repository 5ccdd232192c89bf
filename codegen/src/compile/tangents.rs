//! Forward-mode tangents with either engine (scalar tangents or lane
//! vectors) and the lanes' layout over the coordinates: what tracing the
//! primal and the task-space functions share.

use crate::compile::ad;
use crate::compile::ir::{Graph, NodeId};
use crate::compile::lanes::{self, Elem, LaneGraph, LaneTangent};
use crate::model::Model;

/// The outputs of a trace without a lane graph, as scalar nodes.
pub(super) fn scalars(outs: &[Elem]) -> Vec<NodeId> {
    outs.iter()
        .map(|e| match e {
            Elem::Scalar(x) => *x,
            Elem::Lane(..) => unreachable!("no lanes without a lane graph"),
        })
        .collect()
}

/// Forward mode with either engine: scalar tangents ([`ad::forward`]) or
/// lane vectors ([`lanes::forward`]) when `lg` is given.
pub(crate) fn forward_any(
    g: &mut Graph,
    lg: &mut Option<LaneGraph>,
    seeds: &[(NodeId, u16)],
    targets: &[NodeId],
) -> Vec<lanes::LaneTangent> {
    match lg {
        Some(lg) => lanes::forward(g, lg, seeds, targets),
        None => ad::forward(g, seeds, targets)
            .into_iter()
            .map(|t| t.into_iter().map(|(l, x)| (l, Elem::Scalar(x))).collect())
            .collect(),
    }
}

/// Where each coordinate's forward-mode lanes sit: `per` lanes per
/// coordinate (its q lane, then its v lane), side by side in body order,
/// each branch of the tree starting a new block of the lane graph's width
/// (4 without one) so that a
/// subtree's lanes share vector blocks (the lane numbers are free: only the
/// outputs' placement reads them).
pub(crate) struct Layout {
    first: Vec<u16>,
    coord: std::collections::HashMap<u16, (usize, usize)>,
}

impl Layout {
    pub(crate) fn new(model: &Model, per: usize, lg: &Option<LaneGraph>) -> Layout {
        let width = lg.as_ref().map_or(4, |l| l.width);
        let mut first = Vec::with_capacity(model.nv());
        let mut coord = std::collections::HashMap::new();
        let mut next = 0usize;
        for (i, b) in model.coordinate_bodies().iter().enumerate() {
            if i > 0 && b.parent != Some(i - 1) {
                next = next.div_ceil(width) * width;
            }
            let l = u16::try_from(next).expect("fewer than 2^16 tangent lanes");
            first.push(l);
            for w in 0..per {
                coord.insert(l + w as u16, (w, i));
            }
            next += per;
        }
        Layout { first, coord }
    }

    /// The lane of coordinate `k`'s tangent `which` (0: q, 1: v).
    pub(crate) fn lane(&self, k: usize, which: usize) -> u16 {
        self.first[k] + which as u16
    }

    /// Coordinate `k`'s (first) lane of tangent `t`, `zero` when absent.
    pub(crate) fn entry(&self, t: &LaneTangent, k: usize, zero: Elem) -> Elem {
        let lane = self.lane(k, 0);
        t.iter().find(|e| e.0 == lane).map_or(zero, |e| e.1)
    }

    /// `(which, coordinate)` of a lane.
    pub(crate) fn coord(&self, lane: u16) -> (usize, usize) {
        self.coord[&lane]
    }
}
