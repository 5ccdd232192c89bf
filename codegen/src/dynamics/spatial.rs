//! Spatial algebra (Featherstone's notation) over any [`Scalar`].
//!
//! Motion vectors `(ω, v)` and force vectors `(n, f)` are expressed in a body
//! frame, about that frame's origin. A [`Placement`] `(R, p)` locates a child
//! frame in its parent: `x_parent = R x_child + p` (Pinocchio's SE3).

use crate::dynamics::scalar::Scalar;

/// A 3-vector.
pub type V3<S> = [S; 3];
/// A 3×3 matrix, row-major: `m[row][col]`.
pub type M3<S> = [[S; 3]; 3];

/// `a + b`.
#[inline]
pub fn add<S: Scalar>(a: V3<S>, b: V3<S>) -> V3<S> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
/// `a - b`.
#[inline]
pub fn sub<S: Scalar>(a: V3<S>, b: V3<S>) -> V3<S> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// `s a`.
#[inline]
pub fn scale<S: Scalar>(s: S, a: V3<S>) -> V3<S> {
    [s * a[0], s * a[1], s * a[2]]
}
/// `-a`.
#[inline]
pub fn neg<S: Scalar>(a: V3<S>) -> V3<S> {
    [-a[0], -a[1], -a[2]]
}
/// `a · b`.
#[inline]
pub fn dot<S: Scalar>(a: V3<S>, b: V3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// `a × b`.
#[inline]
pub fn cross<S: Scalar>(a: V3<S>, b: V3<S>) -> V3<S> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// `m a`.
#[inline]
pub fn mat_vec<S: Scalar>(m: &M3<S>, a: V3<S>) -> V3<S> {
    [dot(m[0], a), dot(m[1], a), dot(m[2], a)]
}
/// `mᵀ a`.
#[inline]
pub fn mat_t_vec<S: Scalar>(m: &M3<S>, a: V3<S>) -> V3<S> {
    [
        m[0][0] * a[0] + m[1][0] * a[1] + m[2][0] * a[2],
        m[0][1] * a[0] + m[1][1] * a[1] + m[2][1] * a[2],
        m[0][2] * a[0] + m[1][2] * a[1] + m[2][2] * a[2],
    ]
}
/// `a b`.
#[inline]
pub fn mat_mul<S: Scalar>(a: &M3<S>, b: &M3<S>) -> M3<S> {
    let mut m = [[S::zero(); 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            *e = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    m
}
/// `aᵀ b`.
#[inline]
pub fn mat_t_mul<S: Scalar>(a: &M3<S>, b: &M3<S>) -> M3<S> {
    let mut m = [[S::zero(); 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            *e = a[0][i] * b[0][j] + a[1][i] * b[1][j] + a[2][i] * b[2][j];
        }
    }
    m
}
/// A constant vector.
#[inline]
pub fn v3_const<S: Scalar>(a: [f64; 3]) -> V3<S> {
    [S::constant(a[0]), S::constant(a[1]), S::constant(a[2])]
}
/// A constant matrix.
#[inline]
pub fn m3_const<S: Scalar>(a: &[[f64; 3]; 3]) -> M3<S> {
    [v3_const(a[0]), v3_const(a[1]), v3_const(a[2])]
}
/// The zero vector.
#[inline]
pub fn v3_zero<S: Scalar>() -> V3<S> {
    [S::zero(); 3]
}

/// A spatial motion vector: angular `w`, linear `v` (at the frame origin).
#[derive(Clone, Copy, Debug)]
pub struct Motion<S> {
    /// Angular part.
    pub w: V3<S>,
    /// Linear part.
    pub v: V3<S>,
}

/// A spatial force vector: moment `n` (about the frame origin), force `f`.
#[derive(Clone, Copy, Debug)]
pub struct Force<S> {
    /// Moment about the frame origin.
    pub n: V3<S>,
    /// Linear force.
    pub f: V3<S>,
}

impl<S: Scalar> Motion<S> {
    /// The zero motion.
    pub fn zero() -> Self {
        Motion {
            w: v3_zero(),
            v: v3_zero(),
        }
    }
    /// `s self`.
    pub fn scale(self, s: S) -> Self {
        Motion {
            w: scale(s, self.w),
            v: scale(s, self.v),
        }
    }
    /// Motion cross product `self × m`.
    pub fn cross_motion(self, m: Motion<S>) -> Motion<S> {
        Motion {
            w: cross(self.w, m.w),
            v: add(cross(self.w, m.v), cross(self.v, m.w)),
        }
    }
    /// Force cross product `self ×* f`.
    pub fn cross_force(self, f: Force<S>) -> Force<S> {
        Force {
            n: add(cross(self.w, f.n), cross(self.v, f.f)),
            f: cross(self.w, f.f),
        }
    }
    /// The pairing `selfᵀ f` (power).
    pub fn dot_force(self, f: Force<S>) -> S {
        dot(self.w, f.n) + dot(self.v, f.f)
    }
}

impl<S: Scalar> Force<S> {
    /// The zero force.
    pub fn zero() -> Self {
        Force {
            n: v3_zero(),
            f: v3_zero(),
        }
    }
}

impl<S: Scalar> std::ops::Add for Motion<S> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Motion {
            w: add(self.w, o.w),
            v: add(self.v, o.v),
        }
    }
}

impl<S: Scalar> std::ops::Add for Force<S> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Force {
            n: add(self.n, o.n),
            f: add(self.f, o.f),
        }
    }
}

impl<S: Scalar> std::ops::Sub for Force<S> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Force {
            n: sub(self.n, o.n),
            f: sub(self.f, o.f),
        }
    }
}

/// A rigid placement of a child frame in its parent: `x_parent = R x_child + p`.
#[derive(Clone, Copy, Debug)]
pub struct Placement<S> {
    /// Rotation (columns = child axes in parent coordinates).
    pub r: M3<S>,
    /// Child origin in parent coordinates.
    pub p: V3<S>,
}

impl<S: Scalar> Placement<S> {
    /// The identity placement.
    pub fn identity() -> Self {
        Placement {
            r: m3_const(&IDENTITY3),
            p: v3_zero(),
        }
    }
    /// A constant placement.
    pub fn constant(c: &Placement<f64>) -> Self {
        Placement {
            r: m3_const(&c.r),
            p: v3_const(c.p),
        }
    }
    /// Composition `self ∘ child`: the child's placement in `self`'s parent.
    pub fn compose(&self, child: &Placement<S>) -> Placement<S> {
        Placement {
            r: mat_mul(&self.r, &child.r),
            p: add(mat_vec(&self.r, child.p), self.p),
        }
    }
    /// A point of the child frame in parent coordinates.
    pub fn act_point(&self, x: V3<S>) -> V3<S> {
        add(mat_vec(&self.r, x), self.p)
    }
    /// Motion in parent coordinates → child coordinates.
    pub fn motion_to_child(&self, m: Motion<S>) -> Motion<S> {
        Motion {
            w: mat_t_vec(&self.r, m.w),
            v: mat_t_vec(&self.r, sub(m.v, cross(self.p, m.w))),
        }
    }
    /// Force in child coordinates → parent coordinates.
    pub fn force_to_parent(&self, f: Force<S>) -> Force<S> {
        let fr = mat_vec(&self.r, f.f);
        Force {
            n: add(mat_vec(&self.r, f.n), cross(self.p, fr)),
            f: fr,
        }
    }
}

/// The 3×3 identity.
pub const IDENTITY3: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// Spatial inertia of a body about its frame origin: mass `m`, first moment
/// `h = m c` (c = centre of mass) and rotational inertia `i` about the origin.
#[derive(Clone, Copy, Debug)]
pub struct Inertia<S> {
    /// Mass.
    pub m: S,
    /// First moment of mass, `m c`.
    pub h: V3<S>,
    /// Rotational inertia about the frame origin (symmetric).
    pub i: M3<S>,
}

impl<S: Scalar> Inertia<S> {
    /// The zero inertia.
    pub fn zero() -> Self {
        Inertia {
            m: S::zero(),
            h: v3_zero(),
            i: [v3_zero(); 3],
        }
    }
    /// A constant inertia.
    pub fn constant(c: &Inertia<f64>) -> Self {
        Inertia {
            m: S::constant(c.m),
            h: v3_const(c.h),
            i: m3_const(&c.i),
        }
    }
    /// Momentum `I a` of motion `a`.
    pub fn apply(&self, a: Motion<S>) -> Force<S> {
        Force {
            n: add(mat_vec(&self.i, a.w), cross(self.h, a.v)),
            f: sub(scale(self.m, a.v), cross(self.h, a.w)),
        }
    }
    /// `self + o` (both in the same frame).
    pub fn add(&self, o: &Inertia<S>) -> Inertia<S> {
        let mut i = self.i;
        for (r, orow) in i.iter_mut().zip(&o.i) {
            for (e, oe) in r.iter_mut().zip(orow) {
                *e += *oe;
            }
        }
        Inertia {
            m: self.m + o.m,
            h: add(self.h, o.h),
            i,
        }
    }
    /// This inertia (given in a child frame placed at `x` in the parent)
    /// expressed in the parent frame.
    pub fn to_parent(&self, x: &Placement<S>) -> Inertia<S> {
        let h = mat_vec(&x.r, self.h); // R h, before translation
        let ir = mat_mul(&mat_mul(&x.r, &self.i), &transpose(&x.r));
        // I_p = R I Rᵀ - ([h]×[p]× + [p]×[h]×) - m [p]×², with h = R h_child
        // and [u]×[w]× = w uᵀ - (u·w) 1:
        // I_p = R I Rᵀ - (p hᵀ + h pᵀ) + 2 (h·p) 1 - m p pᵀ + m (p·p) 1.
        let p = x.p;
        let diag = (dot(h, p) + dot(h, p)) + self.m * dot(p, p);
        let mut i = ir;
        for (a, row) in i.iter_mut().enumerate() {
            for (b, e) in row.iter_mut().enumerate() {
                *e = *e - (h[a] * p[b] + p[a] * h[b]) - self.m * p[a] * p[b];
                if a == b {
                    *e += diag;
                }
            }
        }
        Inertia {
            m: self.m,
            h: add(h, scale(self.m, p)),
            i,
        }
    }
}

/// `mᵀ`.
pub fn transpose<S: Scalar>(m: &M3<S>) -> M3<S> {
    [
        [m[0][0], m[1][0], m[2][0]],
        [m[0][1], m[1][1], m[2][1]],
        [m[0][2], m[1][2], m[2][2]],
    ]
}

/// Rotation by `angle` about the unit `axis` (Rodrigues).
pub fn axis_angle<S: Scalar>(axis: [f64; 3], angle: S) -> M3<S> {
    let (s, c) = (angle.sin(), angle.cos());
    let one_c = S::constant(1.0) - c;
    let [x, y, z] = v3_const::<S>(axis);
    // the diagonal `c + a²(1 - c)` as `a² + (1 - a²) c`: the same for a
    // unit axis, and it folds to `1` / `c` on a coordinate axis, where
    // `c + (1 - c)` does not fold
    let d = |a: f64| S::constant(a * a) + S::constant(1.0 - a * a) * c;
    [
        [d(axis[0]), x * y * one_c - z * s, x * z * one_c + y * s],
        [y * x * one_c + z * s, d(axis[1]), y * z * one_c - x * s],
        [z * x * one_c - y * s, z * y * one_c + x * s, d(axis[2])],
    ]
}

/// Rotation from URDF roll-pitch-yaw: `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rpy(r: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = r[0].sin_cos();
    let (sp, cp) = r[1].sin_cos();
    let (sy, cy) = r[2].sin_cos();
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}
