//! `<mimic>` joints. Under `mimic = "independent"` and `"coupled"` each
//! `<mimic>` is checked: a finite multiplier with `MIMIC_MIN <= |multiplier|
//! <= MIMIC_MAX`, a finite offset with `|offset| <= MIMIC_MAX` (no
//! subnormals), and a leader other than the joint itself. Coupled (sidecar
//! `mimic = "coupled"`): each mimic joint's body follows its leader's
//! coordinate (`q = multiplier · q_leader + offset`, chains of mimics
//! resolved to the first independent joint, the composed multiplier and
//! offset held to the same bounds) and has no coordinate of its own.
//! Without coupling every body is its own coordinate.

use super::validate::Checker;
use crate::model::error::DiagnosticKind;
use crate::model::sidecar::MimicPolicy;
use crate::model::{Body, Coupling};
use std::collections::HashMap;

/// Largest |multiplier| and |offset| of a `<mimic>` accepted, per joint and
/// composed along a chain of mimics.
pub const MIMIC_MAX: f64 = 1e4;
/// Smallest |multiplier| of a `<mimic>` accepted, per joint and composed
/// along a chain (a joint that follows with a smaller gain barely moves:
/// make it fixed).
pub const MIMIC_MIN: f64 = 1e-6;

/// Most joints of a chain named in a message.
const CHAIN_SHOWN: usize = 8;

/// How a mimic joint resolves to a coordinate (memoized over the chain).
#[derive(Clone, Copy, Debug)]
enum Chain {
    Unseen,
    Visiting,
    /// Follows coordinate body `lead`: `q = mult · q_lead + off`.
    Resolved(usize, f64, f64),
    /// In or behind a cycle, or beyond the bounds (reported once).
    Failed,
}

/// The coordinates (their bodies) and each body's coupling. Problems (numbers
/// out of range, a joint mimicking itself, a leader that is not a moving
/// joint, a cycle of mimics, a chain whose composed multiplier or offset
/// leaves the bounds) are reported to `ck`, naming the joint and its line.
pub(super) fn couple(
    robot: &urdf_rs::Robot,
    bodies: &mut [Body],
    policy: MimicPolicy,
    ck: &mut Checker<'_>,
) -> (Vec<usize>, Vec<Coupling>) {
    let nb = bodies.len();
    let own = |b: usize| Coupling {
        coordinate: b,
        multiplier: 1.0,
        offset: 0.0,
        mimic: false,
    };
    if policy == MimicPolicy::Reject {
        // every <mimic> is already refused by `validate`
        return ((0..nb).collect(), (0..nb).map(own).collect());
    }
    let direct = direct_leaders(robot, bodies, policy, ck);
    if policy != MimicPolicy::Coupled {
        return ((0..nb).collect(), (0..nb).map(own).collect());
    }
    let mut memo = vec![Chain::Unseen; nb];
    for b in 0..nb {
        resolve(b, &direct, bodies, &mut memo, ck);
    }
    let coords: Vec<usize> = (0..nb).filter(|&b| direct[b].is_none()).collect();
    let mut coord_of = vec![usize::MAX; nb];
    for (i, &b) in coords.iter().enumerate() {
        coord_of[b] = i;
    }
    let coupling = (0..nb)
        .map(|b| match memo[b] {
            Chain::Resolved(l, m, o) if direct[b].is_some() => Coupling {
                coordinate: coord_of[l],
                multiplier: m,
                offset: o,
                mimic: true,
            },
            _ => Coupling {
                coordinate: coord_of[b].min(coords.len().saturating_sub(1)),
                ..own(b)
            },
        })
        .collect();
    for (b, body) in bodies.iter_mut().enumerate() {
        if direct[b].is_some() {
            body.actuated = false;
        }
    }
    (coords, coupling)
}

/// Each body's direct leader (body), multiplier and offset, from its
/// `<mimic>`; the per-joint checks (both policies) and, coupled, the
/// leader's existence.
fn direct_leaders(
    robot: &urdf_rs::Robot,
    bodies: &[Body],
    policy: MimicPolicy,
    ck: &mut Checker<'_>,
) -> Vec<Option<(usize, f64, f64)>> {
    let body_of: HashMap<&str, usize> = bodies
        .iter()
        .enumerate()
        .map(|(i, b)| (b.joint_name.as_str(), i))
        .collect();
    let joints: HashMap<&str, &urdf_rs::Joint> =
        robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
    let mut direct = vec![None; bodies.len()];
    for (b, body) in bodies.iter().enumerate() {
        let name = body.joint_name.as_str();
        let Some(m) = joints.get(name).and_then(|j| j.mimic.as_ref()) else {
            continue;
        };
        let line = ck.lines.joint(name);
        let bad = |message: String| DiagnosticKind::BadMimic {
            joint: name.to_string(),
            leader: m.joint.clone(),
            message,
        };
        let (mult, off) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
        if let Some(message) = number_rule(mult, off) {
            ck.push(line, bad(message));
            continue;
        }
        if m.joint == name {
            ck.push(line, bad("the joint mimics itself; name another joint (its leader) in <mimic joint=\"...\">, or remove the <mimic> element".into()));
            continue;
        }
        if policy != MimicPolicy::Coupled {
            continue;
        }
        match body_of.get(m.joint.as_str()) {
            Some(&l) => direct[b] = Some((l, mult, off)),
            None => ck.push(
                line,
                bad("the mimicked joint is not a moving joint of this model; name a revolute, continuous or prismatic joint".into()),
            ),
        }
    }
    direct
}

/// What is wrong with a `<mimic>`'s `multiplier` and `offset`, if anything.
fn number_rule(mult: f64, off: f64) -> Option<String> {
    let range = format!(
        "give a finite multiplier with {MIMIC_MIN:e} <= |multiplier| <= {MIMIC_MAX:e} and a finite offset with |offset| <= {MIMIC_MAX:e}"
    );
    let problem = if !mult.is_finite() || !off.is_finite() {
        format!("multiplier {mult:e} and offset {off:e} must be finite")
    } else if mult == 0.0 {
        format!(
            "multiplier 0 means the joint never moves: make it a fixed joint (its <origin> turned by the offset {off:e}), or"
        )
    } else if mult.abs() < MIMIC_MIN {
        format!(
            "multiplier {mult:e} is so small that the joint barely moves (or is numerically zero): make it fixed, or"
        )
    } else if mult.abs() > MIMIC_MAX {
        format!("multiplier {mult:e} is so large that the dynamics overflow")
    } else if off.abs() > MIMIC_MAX {
        format!("offset {off:e} is so large that the dynamics overflow")
    } else if off != 0.0 && off.abs() < f64::MIN_POSITIVE {
        format!("offset {off:e} is subnormal (numerically zero): write 0, or")
    } else {
        return None;
    };
    let sep = if problem.ends_with(" or") { " " } else { "; " };
    Some(format!("{problem}{sep}{range}"))
}

/// Resolves body `b` (and the chain above it) to its coordinate, reporting a
/// cycle once per joint in it and a chain out of bounds at its first joint
/// beyond them.
fn resolve(
    b: usize,
    direct: &[Option<(usize, f64, f64)>],
    bodies: &[Body],
    memo: &mut [Chain],
    ck: &mut Checker<'_>,
) {
    let mut path = Vec::new();
    let mut cur = b;
    loop {
        match memo[cur] {
            Chain::Unseen => match direct[cur] {
                None => {
                    memo[cur] = Chain::Resolved(cur, 1.0, 0.0);
                    break;
                }
                Some((l, _, _)) => {
                    memo[cur] = Chain::Visiting;
                    path.push(cur);
                    cur = l;
                }
            },
            Chain::Visiting => {
                let start = path.iter().position(|&p| p == cur).unwrap_or(0);
                report_cycle(&path[start..], bodies, ck);
                for &p in &path {
                    memo[p] = Chain::Failed;
                }
                return;
            }
            Chain::Resolved(..) | Chain::Failed => break,
        }
    }
    for &p in path.iter().rev() {
        let Some((l, m, o)) = direct[p] else {
            continue;
        };
        memo[p] = match memo[l] {
            Chain::Resolved(lead, ml, ol) => {
                // q_p = m q_l + o = m (ml q_lead + ol) + o
                let (mult, off) = (m * ml, m * ol + o);
                if (MIMIC_MIN..=MIMIC_MAX).contains(&mult.abs()) && off.abs() <= MIMIC_MAX {
                    Chain::Resolved(lead, mult, off)
                } else {
                    report_bounds(p, lead, (mult, off), direct, bodies, ck);
                    Chain::Failed
                }
            }
            _ => Chain::Failed,
        };
    }
}

/// The joint names of the chain from body `b` up to its coordinate `lead`
/// (the middle elided when long).
fn chain_names(
    b: usize,
    lead: usize,
    direct: &[Option<(usize, f64, f64)>],
    bodies: &[Body],
) -> String {
    let mut names = vec![bodies[b].joint_name.as_str()];
    let mut cur = b;
    while let Some((l, _, _)) = direct[cur] {
        cur = l;
        names.push(bodies[cur].joint_name.as_str());
        if cur == lead || names.len() > bodies.len() {
            break;
        }
    }
    if names.len() > CHAIN_SHOWN {
        let last = names[names.len() - 1];
        names.truncate(CHAIN_SHOWN - 1);
        names.extend(["...", last]);
    }
    names.join(" -> ")
}

/// A chain whose composed multiplier or offset leaves the bounds, at its
/// first joint beyond them.
fn report_bounds(
    p: usize,
    lead: usize,
    (mult, off): (f64, f64),
    direct: &[Option<(usize, f64, f64)>],
    bodies: &[Body],
    ck: &mut Checker<'_>,
) {
    let joint = bodies[p].joint_name.clone();
    let leader = direct[p].map_or(String::new(), |(l, _, _)| bodies[l].joint_name.clone());
    let chain = chain_names(p, lead, direct, bodies);
    let lead_name = &bodies[lead].joint_name;
    ck.push(
        ck.lines.joint(&joint),
        DiagnosticKind::BadMimic {
            joint,
            leader,
            message: format!(
                "along the chain of mimics {chain}, q = {mult:e} * q['{lead_name}'] + {off:e}: the composed |multiplier| must be in [{MIMIC_MIN:e}, {MIMIC_MAX:e}] and the composed |offset| at most {MIMIC_MAX:e}; use multipliers whose product stays in range, or end the chain (remove a <mimic>, or mimic = \"independent\")"
            ),
        },
    );
}

/// One problem per joint of a cycle of mimics.
fn report_cycle(cycle: &[usize], bodies: &[Body], ck: &mut Checker<'_>) {
    let mut names: Vec<&str> = cycle
        .iter()
        .map(|&p| bodies[p].joint_name.as_str())
        .collect();
    names.push(names[0]);
    let shown = names.join(" -> ");
    for (k, &p) in cycle.iter().enumerate() {
        let joint = bodies[p].joint_name.clone();
        ck.push(
            ck.lines.joint(&joint),
            DiagnosticKind::BadMimic {
                joint,
                leader: names[k + 1].to_string(),
                message: format!(
                    "the <mimic> elements form a cycle ({shown}); one joint of the cycle must be independent: remove its <mimic>"
                ),
            },
        );
    }
}
