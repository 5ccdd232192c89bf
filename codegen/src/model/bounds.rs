//! The magnitudes a model's numbers may have (URDF and sidecar alike), and
//! the rule that checks one: a leaf module, shared by the URDF's validation
//! and the sidecar's parser.

/// Smallest nonzero link mass accepted, in kg (below any physical part; a
/// "massless" link is written 0).
pub const MASS_MIN: f64 = 1e-20;
/// Largest link mass accepted, in kg (a million tonnes: beyond any machine).
pub const MASS_MAX: f64 = 1e9;
/// Largest |entry| of a rotational inertia accepted, in kg·m².
pub const INERTIA_MAX: f64 = 1e12;
/// Largest |coordinate| of an origin (or contact point) accepted, in m.
pub const LENGTH_MAX: f64 = 1e4;
/// Largest |angle| of an origin's `rpy` accepted, in rad.
pub const ANGLE_MAX: f64 = 1e4;

/// Checks that a finite number is representable in the dynamics: not
/// subnormal, and within `[-max, max]` (and, for `min > 0`, zero or at least
/// `min` in magnitude). `Some(rule)` describes the violated rule and the fix.
pub(crate) fn range_rule(x: f64, min: f64, max: f64, unit: &str) -> Option<String> {
    let a = x.abs();
    if a != 0.0 && a < f64::MIN_POSITIVE {
        Some("a subnormal number (below 2.2e-308) is numerically zero; write 0".into())
    } else if a != 0.0 && a < min {
        Some(format!(
            "nonzero magnitudes below {min:e} {unit} are numerically zero; write 0 or a physical value"
        ))
    } else if a > max {
        Some(format!(
            "magnitudes above {max:e} {unit} make the dynamics overflow; use SI units and physical values"
        ))
    } else {
        None
    }
}
