//! `rbdgen info`: what a user checks first about a model, as text, every
//! number finite and readable at any magnitude.

use crate::finite::NotFinite;
use rbdgen_codegen::Model;
use rbdgen_codegen::model::JointKind;

/// A number for `info`: fixed six decimals in the usual range, otherwise
/// the shortest exponent form (a tiny mass is not shown as 0, a huge one is
/// not 300 digits long).
fn num(x: f64) -> String {
    if x == 0.0 || (1e-4..1e9).contains(&x.abs()) {
        format!("{x:.6}")
    } else {
        format!("{x:e}")
    }
}

/// A limit or other exact value for `info`: shortest form, exponent when
/// extreme.
fn short(x: f64) -> String {
    if x == 0.0 || (1e-4..1e9).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn fmt_v3(v: [f64; 3]) -> String {
    format!("[{}, {}, {}]", num(v[0]), num(v[1]), num(v[2]))
}

/// `rbdgen info`'s text: coordinates, bodies, links and contacts; fails
/// naming the first number it would print that is not finite.
pub fn info(model: &Model) -> Result<String, NotFinite> {
    use std::fmt::Write;
    // every printed number passes through `fin`, which records the first
    // non-finite one
    let mut bad: Option<String> = None;
    let mut fin = |what: &dyn Fn() -> String, xs: &[f64]| {
        if bad.is_none() && xs.iter().any(|x| !x.is_finite()) {
            bad = Some(what());
        }
    };
    let mut s = String::new();
    let _ = writeln!(s, "robot      {}", model.name);
    let _ = writeln!(s, "root       {}", model.root);
    let _ = writeln!(s, "coords     {}", model.nv());
    let total = model.total_mass();
    fin(&|| "total mass".into(), &[total]);
    let _ = writeln!(s, "total mass {} kg", num(total));
    let _ = writeln!(
        s,
        "\ncoordinates (index, name, joint, axis, parent body, actuated, limits):"
    );
    for (i, b) in (0..model.nv()).map(|i| (i, model.coordinate(i))) {
        let (kind, axis) = match b.joint {
            JointKind::Revolute { axis } => ("revolute", axis),
            JointKind::Prismatic { axis } => ("prismatic", axis),
        };
        fin(&|| format!("coordinate '{}' axis", b.joint_name), &axis);
        let parent = b
            .parent
            .map_or("world".to_string(), |p| model.bodies[p].name.clone());
        let limits = b.limits.map_or("-".to_string(), |[lo, hi]| {
            fin(
                &|| format!("coordinate '{}' limits", b.joint_name),
                &[lo, hi],
            );
            format!("[{}, {}]", short(lo), short(hi))
        });
        let _ = writeln!(
            s,
            "  {i:>3}  {:<28} {kind:<9} {} parent {:<20} {} {limits}",
            b.joint_name,
            fmt_v3(axis),
            parent,
            if b.actuated { "actuated" } else { "passive " },
        );
    }
    let mimics: Vec<_> = model
        .coupling
        .iter()
        .zip(&model.bodies)
        .filter(|(c, _)| c.mimic)
        .collect();
    if !mimics.is_empty() {
        let _ = writeln!(
            s,
            "\ncoupled mimic joints (name, q = multiplier * q[coordinate] + offset):"
        );
        for (c, b) in mimics {
            fin(
                &|| format!("mimic '{}'", b.joint_name),
                &[c.multiplier, c.offset],
            );
            let _ = writeln!(
                s,
                "  {:<28} {} * q[{}] + {}",
                b.joint_name,
                short(c.multiplier),
                c.coordinate,
                short(c.offset)
            );
        }
    }
    let _ = writeln!(
        s,
        "\nbodies (name, mass incl. merged links, centre of mass in body frame):"
    );
    for b in &model.bodies {
        let m = b.inertia.m;
        let com = if m > 0.0 {
            b.inertia.h.map(|x| x / m)
        } else {
            [0.0; 3]
        };
        fin(&|| format!("body '{}' mass", b.name), &[m]);
        fin(&|| format!("body '{}' centre of mass", b.name), &com);
        let _ = writeln!(s, "  {:<28} {:>10} kg  com {}", b.name, num(m), fmt_v3(com));
    }
    let _ = writeln!(s, "\nlinks (name, carried by body, own mass):");
    for l in &model.links {
        let body = l
            .body
            .map_or("world".to_string(), |b| model.bodies[b].name.clone());
        fin(&|| format!("link '{}' mass", l.name), &[l.mass]);
        let _ = writeln!(s, "  {:<28} on {:<28} {:>10} kg", l.name, body, num(l.mass));
    }
    let _ = writeln!(s, "\ncontacts (name, link, point in link frame, axes):");
    if model.contacts.is_empty() {
        let _ = writeln!(s, "  (none declared)");
    }
    for c in &model.contacts {
        fin(&|| format!("contact '{}' point", c.name), &c.point);
        let _ = writeln!(
            s,
            "  {:<20} {:<24} {} {}",
            c.name,
            c.link,
            fmt_v3(c.point),
            c.axes
        );
    }
    if !model.warnings.is_empty() {
        let _ = writeln!(s, "\nwarnings:");
        for w in &model.warnings {
            let _ = writeln!(s, "  {w}");
        }
    }
    match bad {
        Some(what) => Err(NotFinite(what)),
        None => Ok(s),
    }
}
