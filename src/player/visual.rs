//! The URDF's primitive `<visual>` geometry (box, cylinder, sphere) for the
//! player, read with roxmltree. Tolerant and bounded: a visual that is a
//! mesh, malformed, non-finite or out of range is skipped (the player falls
//! back to capsules), an unparsable file gives no visuals, never an error.

use rbdgen_codegen::spatial::{Placement, rpy};

/// At most this many visuals are kept.
pub const MAX_VISUALS: usize = 10_000;
/// A URDF longer than this (bytes) is not scanned for visuals.
const MAX_URDF_BYTES: usize = 64 << 20;
/// Largest accepted |coordinate| of a visual origin (m), as the loader.
const MAX_OFFSET: f64 = 1e4;
/// Largest accepted size of a primitive (m).
const MAX_SIZE: f64 = 100.0;

/// A primitive shape, in its visual frame (URDF conventions: a cylinder's
/// axis is the frame's z, centred on the origin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Geometry {
    /// A box of the given full side lengths.
    Box([f64; 3]),
    /// A cylinder.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length along z (m).
        length: f64,
    },
    /// A sphere of this radius (m).
    Sphere(f64),
}

/// One primitive visual of a link.
#[derive(Clone, Debug)]
pub struct Visual {
    /// The URDF link it belongs to.
    pub link: String,
    /// The visual frame in the link frame.
    pub origin: Placement<f64>,
    /// The shape.
    pub geometry: Geometry,
}

/// Every primitive visual of `urdf` (at most [`MAX_VISUALS`]), in file order.
pub fn visuals(urdf: &str) -> Vec<Visual> {
    if urdf.len() > MAX_URDF_BYTES {
        return Vec::new();
    }
    let Ok(doc) = roxmltree::Document::parse(urdf) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let links = doc
        .root_element()
        .children()
        .filter(|n| n.has_tag_name("link"));
    for link in links {
        let Some(name) = link.attribute("name") else {
            continue;
        };
        for v in link.children().filter(|n| n.has_tag_name("visual")) {
            if out.len() >= MAX_VISUALS {
                return out;
            }
            if let Some((origin, geometry)) = visual(v) {
                out.push(Visual {
                    link: name.to_string(),
                    origin,
                    geometry,
                });
            }
        }
    }
    out
}

/// One `<visual>`: its origin and primitive geometry, or `None`.
fn visual(v: roxmltree::Node) -> Option<(Placement<f64>, Geometry)> {
    let origin = match v.children().find(|n| n.has_tag_name("origin")) {
        Some(o) => {
            let xyz = triple(o.attribute("xyz"))?;
            let r = triple(o.attribute("rpy"))?;
            if xyz.iter().chain(&r).any(|x| x.abs() > MAX_OFFSET) {
                return None;
            }
            Placement { r: rpy(r), p: xyz }
        }
        None => Placement::identity(),
    };
    let g = v.children().find(|n| n.has_tag_name("geometry"))?;
    let shape = g.children().find(|n| n.is_element())?;
    let size = |x: f64| (x > 0.0 && x <= MAX_SIZE).then_some(x);
    let number = |name: &str| -> Option<f64> { size(shape.attribute(name)?.trim().parse().ok()?) };
    let geometry = match shape.tag_name().name() {
        "box" => {
            let s = triple(shape.attribute("size"))?;
            Geometry::Box([size(s[0])?, size(s[1])?, size(s[2])?])
        }
        "cylinder" => Geometry::Cylinder {
            radius: number("radius")?,
            length: number("length")?,
        },
        "sphere" => Geometry::Sphere(number("radius")?),
        _ => return None,
    };
    Some((origin, geometry))
}

/// Three finite numbers separated by white space; an absent attribute is
/// zeros.
fn triple(s: Option<&str>) -> Option<[f64; 3]> {
    let Some(s) = s else {
        return Some([0.0; 3]);
    };
    let mut it = s.split_whitespace().map(|w| w.parse::<f64>().ok());
    let mut out = [0.0; 3];
    for o in &mut out {
        *o = it.next()??;
        if !o.is_finite() {
            return None;
        }
    }
    it.next().is_none().then_some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_are_read_and_bad_ones_skipped() {
        let urdf = r#"<robot name="r">
          <link name="a">
            <visual><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.1 0.2 0.3"/></geometry></visual>
            <visual><geometry><cylinder radius="0.02" length="0.3"/></geometry></visual>
            <visual><geometry><mesh filename="x.dae"/></geometry></visual>
            <visual><geometry><box size="0.1 nan 0.3"/></geometry></visual>
            <visual><geometry><sphere radius="-1"/></geometry></visual>
            <visual><origin xyz="1 2"/><geometry><sphere radius="1"/></geometry></visual>
          </link>
          <link name="b"><visual><geometry><sphere radius="0.05"/></geometry></visual></link>
        </robot>"#;
        let v = visuals(urdf);
        assert_eq!(v.len(), 3, "{v:?}");
        assert_eq!(v[0].geometry, Geometry::Box([0.1, 0.2, 0.3]));
        assert_eq!(v[0].origin.p, [0.0, 0.0, 0.1]);
        assert_eq!(
            v[1].geometry,
            Geometry::Cylinder {
                radius: 0.02,
                length: 0.3
            }
        );
        assert_eq!(
            (v[2].link.as_str(), v[2].geometry),
            ("b", Geometry::Sphere(0.05))
        );
        assert!(visuals("<robot").is_empty());
    }
}
