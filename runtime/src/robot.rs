//! The robot trait and the small value types shared by every backend.

use nalgebra::DMatrixViewMut;
use std::fmt;

/// Gravitational acceleration magnitude; gravity points along world -z.
pub const GRAVITY: f64 = 9.81;

/// How the URDF root link is attached to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RootKind {
    /// No root coordinates: the root link is the world.
    Fixed,
    /// `root_x` (prismatic x), `root_z` (prismatic z), `root_ry` (revolute y).
    Planar,
    /// `root_x, root_y, root_z` (prismatic), then `root_rz, root_ry, root_rx`
    /// (revolute, intrinsic Z-Y-X Euler angles).
    Floating,
}

impl RootKind {
    /// Every root kind, in documentation order.
    pub const ALL: [RootKind; 3] = [RootKind::Fixed, RootKind::Planar, RootKind::Floating];

    /// The sidecar / command-line spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            RootKind::Fixed => "fixed",
            RootKind::Planar => "planar",
            RootKind::Floating => "floating",
        }
    }

    /// Parses the sidecar / command-line spelling.
    pub fn parse(s: &str) -> Option<RootKind> {
        RootKind::ALL.into_iter().find(|k| k.as_str() == s)
    }

    /// Names and kinds of the root-chain coordinates, in order:
    /// `(name, is_prismatic, world axis index)`.
    pub fn chain(self) -> &'static [(&'static str, bool, usize)] {
        match self {
            RootKind::Fixed => &[],
            RootKind::Planar => &[
                ("root_x", true, 0),
                ("root_z", true, 2),
                ("root_ry", false, 1),
            ],
            RootKind::Floating => &[
                ("root_x", true, 0),
                ("root_y", true, 1),
                ("root_z", true, 2),
                ("root_rz", false, 2),
                ("root_ry", false, 1),
                ("root_rx", false, 0),
            ],
        }
    }
}

impl fmt::Display for RootKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The world axes a contact constrains, a subset of `x`, `y`, `z` in that order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Axes(u8);

/// Why a string is not a valid [`Axes`] spelling.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "axes {given:?} is not valid: write one or more of the letters x, y, z, in that order, each at most once (e.g. \"xyz\" or \"xz\")"
)]
pub struct AxesError {
    /// The rejected spelling.
    pub given: String,
}

impl Axes {
    /// All three world axes.
    pub const XYZ: Axes = Axes(0b111);
    /// World x and z (planar models).
    pub const XZ: Axes = Axes(0b101);

    /// Parses `"xyz"`, `"xz"`, `"z"`, ...: letters in order, each once.
    pub fn parse(s: &str) -> Result<Axes, AxesError> {
        let mut bits = 0u8;
        let mut last = None;
        for ch in s.chars() {
            let i = match ch {
                'x' => 0,
                'y' => 1,
                'z' => 2,
                _ => {
                    return Err(AxesError {
                        given: s.to_string(),
                    });
                }
            };
            if last.is_some_and(|l| l >= i) {
                return Err(AxesError {
                    given: s.to_string(),
                });
            }
            last = Some(i);
            bits |= 1 << i;
        }
        if bits == 0 {
            return Err(AxesError {
                given: s.to_string(),
            });
        }
        Ok(Axes(bits))
    }

    /// Number of constrained axes (rows this contact contributes).
    pub fn count(self) -> usize {
        self.0.count_ones() as usize
    }

    /// Whether world axis `i` (0 = x, 1 = y, 2 = z) is constrained.
    pub fn contains(self, i: usize) -> bool {
        i < 3 && self.0 & (1 << i) != 0
    }

    /// The constrained world-axis indices, in order.
    pub fn indices(self) -> impl Iterator<Item = usize> {
        (0..3).filter(move |&i| self.contains(i))
    }

    /// The canonical spelling, e.g. `"xz"`.
    pub fn as_str(self) -> &'static str {
        const NAMES: [&str; 8] = ["", "x", "y", "xy", "z", "xz", "yz", "xyz"];
        NAMES[self.0 as usize]
    }
}

impl fmt::Display for Axes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A point contact: a point fixed in a link frame, constrained along `axes`
/// of the world. Contributes `axes.count()` rows to the contact Jacobian.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// The contact's name (from the sidecar, or generated).
    pub name: String,
    /// The URDF link the point is fixed in (may be a link merged by a fixed joint).
    pub link: String,
    /// The point, in the link's frame.
    pub point: [f64; 3],
    /// The constrained world axes.
    pub axes: Axes,
}

/// Rows contributed by a list of contacts, in contact-then-axis order.
pub fn contact_rows(contacts: &[Contact]) -> usize {
    contacts.iter().map(|c| c.axes.count()).sum()
}

/// A rigid-body model with its active contact set, evaluated at run time.
///
/// Vectors are slices of length [`Robot::nv`] (or [`Robot::contact_rows`] for
/// contact quantities); matrices are column-major views. Implementations may
/// panic when a slice or view has the wrong size: that is a programming error,
/// not user input. Every method is allocation-free.
pub trait Robot {
    /// Number of coordinates (= velocity dimension).
    fn nv(&self) -> usize;

    /// Name of coordinate `i` (the URDF joint name, or `root_*`).
    fn coordinate_name(&self, i: usize) -> &str;

    /// The active contacts, whose rows make up the contact Jacobian.
    fn contacts(&self) -> &[Contact];

    /// The parent coordinate of coordinate `i` in the kinematic tree
    /// (`parent(i) < i`), `None` at the root. Sparse factorizations of `H`
    /// use it; the default describes a chain, which is always correct, just
    /// without the sparsity of branches.
    fn parent(&self, i: usize) -> Option<usize> {
        i.checked_sub(1)
    }

    /// The actuated coordinates (the columns of `Sᵀ`: control `u_k` is the
    /// generalized force on coordinate `actuated()[k]`), in order.
    fn actuated(&self) -> &[usize];

    /// Number of contact rows (sum of the contacts' axis counts).
    fn contact_rows(&self) -> usize {
        contact_rows(self.contacts())
    }

    /// Inverse dynamics: `tau = H(q) a + C(q, v)`.
    fn rnea(&mut self, q: &[f64], v: &[f64], a: &[f64], tau: &mut [f64]);

    /// Bias forces `C(q, v)` (Coriolis, centrifugal, gravity): RNEA at `a = 0`.
    fn bias(&mut self, q: &[f64], v: &[f64], c: &mut [f64]);

    /// The joint-space mass matrix `H(q)` (full, symmetric), `nv × nv`.
    fn mass_matrix(&mut self, q: &[f64], h: DMatrixViewMut<'_, f64>);

    /// The contact Jacobian `Jc(q)`: world-aligned linear velocity of each
    /// contact point, rows in contact-then-axis order, `rows × nv`.
    fn contact_jacobian(&mut self, q: &[f64], jc: DMatrixViewMut<'_, f64>);

    /// The contact drift `Jċ(q, v) v`: classical acceleration of each contact
    /// point at `a = 0` (no gravity), world axes, contact-then-axis order.
    fn contact_drift(&mut self, q: &[f64], v: &[f64], drift: &mut [f64]);

    /// World positions of the contact points in their rows' axes (the rows
    /// of [`Robot::contact_jacobian`], which is their derivative in `q`).
    fn contact_positions(&mut self, q: &[f64], p: &mut [f64]);

    /// mRNEAc: `muᵀ (RNEA(q, v, a) - Jcᵀ lambda) + piᵀ (Jc a + drift)`,
    /// in one O(n) pass.
    fn mrneac(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        mu: &[f64],
        pi: &[f64],
    ) -> f64;
}
