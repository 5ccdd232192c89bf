//! Coupled `<mimic>` joints (sidecar `mimic = "coupled"`): each mimic
//! joint's body follows its leader's coordinate (`q = multiplier · q_leader
//! plus offset`, chains of mimics resolved to the first independent joint)
//! and has no coordinate of its own. Without coupling every body is its own
//! coordinate.

use super::validate::Checker;
use crate::model::error::DiagnosticKind;
use crate::model::sidecar::MimicPolicy;
use crate::model::{Body, Coupling};
use std::collections::HashMap;

/// Largest |multiplier| and |offset| of a `<mimic>` accepted.
pub const MIMIC_MAX: f64 = 1e4;

/// The coordinates (their bodies) and each body's coupling. Problems (a
/// leader that is not a moving joint, a cycle of mimics, numbers out of
/// range) are reported to `ck`.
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
    if policy != MimicPolicy::Coupled {
        return ((0..nb).collect(), (0..nb).map(own).collect());
    }
    let body_of: HashMap<&str, usize> = bodies
        .iter()
        .enumerate()
        .map(|(i, b)| (b.joint_name.as_str(), i))
        .collect();
    let joints: HashMap<&str, &urdf_rs::Joint> =
        robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
    // direct leader (body), multiplier, offset of each mimic body
    let mut direct: Vec<Option<(usize, f64, f64)>> = vec![None; nb];
    for (b, body) in bodies.iter().enumerate() {
        let Some(m) = joints
            .get(body.joint_name.as_str())
            .and_then(|j| j.mimic.as_ref())
        else {
            continue;
        };
        let line = ck.lines.joint(&body.joint_name);
        let (mult, off) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
        let bad = |x: f64| !x.is_finite() || x.abs() > MIMIC_MAX;
        if bad(mult) || bad(off) {
            ck.push(
                line,
                DiagnosticKind::BadMimic {
                    joint: body.joint_name.clone(),
                    leader: m.joint.clone(),
                    message: format!(
                        "multiplier {mult:e} and offset {off:e} must be finite with magnitude at most {MIMIC_MAX:e}"
                    ),
                },
            );
            continue;
        }
        match body_of.get(m.joint.as_str()) {
            Some(&l) if l != b => direct[b] = Some((l, mult, off)),
            _ => ck.push(
                line,
                DiagnosticKind::BadMimic {
                    joint: body.joint_name.clone(),
                    leader: m.joint.clone(),
                    message: "the mimicked joint is not a moving joint of this model; name a revolute, continuous or prismatic joint".into(),
                },
            ),
        }
    }
    // resolve chains: q_b = m q_l + o with l itself coupled
    let mut resolved: Vec<Option<(usize, f64, f64)>> = vec![None; nb];
    for b in 0..nb {
        let (mut lead, mut mult, mut off) = (b, 1.0, 0.0);
        let mut steps = 0;
        while let Some((l, m, o)) = direct[lead] {
            // q_lead = m q_l + o, so q_b = mult (m q_l + o) + off
            off += mult * o;
            mult *= m;
            lead = l;
            steps += 1;
            if steps > nb {
                break;
            }
        }
        if steps > nb {
            ck.push(
                ck.lines.joint(&bodies[b].joint_name),
                DiagnosticKind::BadMimic {
                    joint: bodies[b].joint_name.clone(),
                    leader: String::new(),
                    message: "the <mimic> elements form a cycle; one joint of the cycle must be independent".into(),
                },
            );
            continue;
        }
        resolved[b] = Some((lead, mult, off));
    }
    let coords: Vec<usize> = (0..nb).filter(|&b| direct[b].is_none()).collect();
    let mut coord_of = vec![usize::MAX; nb];
    for (i, &b) in coords.iter().enumerate() {
        coord_of[b] = i;
    }
    let coupling = (0..nb)
        .map(|b| match resolved[b] {
            Some((l, m, o)) if direct[b].is_some() => Coupling {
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
