//! Two-lane arithmetic for the contact kernel: every value holds the same quantity of two
//! contacts (`F2`), vectors are three such values (`V2`, structure of arrays). Written as
//! plain element-wise code on `[f64; 2]`, which the compiler maps onto packed SSE2
//! instructions (one `mulpd`/`sqrtpd`/`divpd` serves two contacts, no shuffles) — SIMD
//! without `unsafe` or target features.

use nalgebra::Vector3;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// Two f64 lanes.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct F2(pub [f64; 2]);

/// Two lane masks, each all ones (true) or all zeros (false), as a packed compare produces
/// them, so that [`F2::select`] is three bitwise operations (`andpd`/`andnpd`/`orpd`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct M2(pub [u64; 2]);

impl F2 {
    /// Both lanes `v`.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        F2([v, v])
    }
    /// Lanes `a`, `b`.
    #[inline(always)]
    pub fn new(a: f64, b: f64) -> Self {
        F2([a, b])
    }
    /// Square root per lane.
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        F2([self.0[0].sqrt(), self.0[1].sqrt()])
    }
    /// Absolute value per lane.
    #[inline(always)]
    pub fn abs(self) -> Self {
        F2([self.0[0].abs(), self.0[1].abs()])
    }
    /// `self > o` per lane.
    #[inline(always)]
    pub fn gt(self, o: Self) -> M2 {
        M2([mask(self.0[0] > o.0[0]), mask(self.0[1] > o.0[1])])
    }
    /// `self >= o` per lane.
    #[inline(always)]
    pub fn ge(self, o: Self) -> M2 {
        M2([mask(self.0[0] >= o.0[0]), mask(self.0[1] >= o.0[1])])
    }
    /// Lane-wise `if m { a } else { b }` (bitwise: the unselected value may be anything,
    /// NaN included).
    #[inline(always)]
    pub fn select(m: M2, a: Self, b: Self) -> Self {
        let s =
            |l: usize| f64::from_bits((a.0[l].to_bits() & m.0[l]) | (b.0[l].to_bits() & !m.0[l]));
        F2([s(0), s(1)])
    }
    /// Lane `l`.
    #[inline(always)]
    pub fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
}

/// All ones for true, zero for false.
#[inline(always)]
fn mask(b: bool) -> u64 {
    (b as u64).wrapping_neg()
}

impl M2 {
    /// Lane-wise and.
    #[inline(always)]
    pub fn and(self, o: Self) -> Self {
        M2([self.0[0] & o.0[0], self.0[1] & o.0[1]])
    }
    /// True if any lane is set.
    #[inline(always)]
    pub fn any(self) -> bool {
        (self.0[0] | self.0[1]) != 0
    }
    /// True if both lanes are set.
    #[inline(always)]
    pub fn all(self) -> bool {
        (self.0[0] & self.0[1]) != 0
    }
    /// Lane `l` as a bool.
    #[inline(always)]
    pub fn lane(self, l: usize) -> bool {
        self.0[l] != 0
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F2 {
            type Output = F2;
            #[inline(always)]
            fn $f(self, o: F2) -> F2 {
                F2([self.0[0] $op o.0[0], self.0[1] $op o.0[1]])
            }
        }
        impl $tr<f64> for F2 {
            type Output = F2;
            #[inline(always)]
            fn $f(self, o: f64) -> F2 {
                F2([self.0[0] $op o, self.0[1] $op o])
            }
        }
    };
}
binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl Neg for F2 {
    type Output = F2;
    #[inline(always)]
    fn neg(self) -> F2 {
        F2([-self.0[0], -self.0[1]])
    }
}
impl AddAssign for F2 {
    #[inline(always)]
    fn add_assign(&mut self, o: F2) {
        *self = *self + o;
    }
}

/// Three-vectors of two contacts (structure of arrays).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct V2 {
    /// x components
    pub x: F2,
    /// y components
    pub y: F2,
    /// z components
    pub z: F2,
}

impl V2 {
    /// From two vectors.
    #[inline(always)]
    pub fn from_pair(a: &Vector3<f64>, b: &Vector3<f64>) -> Self {
        V2 {
            x: F2([a.x, b.x]),
            y: F2([a.y, b.y]),
            z: F2([a.z, b.z]),
        }
    }
    /// Vector of lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Vector3<f64> {
        Vector3::new(self.x.0[l], self.y.0[l], self.z.0[l])
    }
    /// Dot product per lane.
    #[inline(always)]
    pub fn dot(&self, o: &V2) -> F2 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    /// Squared norm per lane.
    #[inline(always)]
    pub fn norm_squared(&self) -> F2 {
        self.dot(self)
    }
    /// Cross product per lane.
    #[inline(always)]
    pub fn cross(&self, o: &V2) -> V2 {
        V2 {
            x: self.y * o.z - self.z * o.y,
            y: self.z * o.x - self.x * o.z,
            z: self.x * o.y - self.y * o.x,
        }
    }
    /// Lane-wise scale.
    #[inline(always)]
    pub fn scale(&self, s: F2) -> V2 {
        V2 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    /// Lane-wise select.
    #[inline(always)]
    pub fn select(m: M2, a: &V2, b: &V2) -> V2 {
        V2 {
            x: F2::select(m, a.x, b.x),
            y: F2::select(m, a.y, b.y),
            z: F2::select(m, a.z, b.z),
        }
    }
}

impl Add for V2 {
    type Output = V2;
    #[inline(always)]
    fn add(self, o: V2) -> V2 {
        V2 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}
impl Sub for V2 {
    type Output = V2;
    #[inline(always)]
    fn sub(self, o: V2) -> V2 {
        V2 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}
impl Neg for V2 {
    type Output = V2;
    #[inline(always)]
    fn neg(self) -> V2 {
        V2 {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}
impl AddAssign for V2 {
    #[inline(always)]
    fn add_assign(&mut self, o: V2) {
        *self = *self + o;
    }
}
impl SubAssign for V2 {
    #[inline(always)]
    fn sub_assign(&mut self, o: V2) {
        *self = *self - o;
    }
}

/// [`super::PairGeom`] of two contacts.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairGeom2 {
    /// unit normals i → j
    pub normal: V2,
    /// overlaps (m)
    pub overlap: F2,
    /// effective radii (m)
    pub r_eff: F2,
    /// effective masses (kg)
    pub m_eff: F2,
    /// contact lengths R_i + R_j (m)
    pub length: F2,
    /// normal relative velocities (m/s)
    pub vn: F2,
    /// tangential relative velocities (m/s)
    pub vt: V2,
}

impl PairGeom2 {
    /// The scalar geometry of lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> super::PairGeom {
        super::PairGeom {
            normal: self.normal.lane(l),
            overlap: self.overlap.lane(l),
            r_eff: self.r_eff.lane(l),
            m_eff: self.m_eff.lane(l),
            length: self.length.lane(l),
            vn: self.vn.lane(l),
            vt: self.vt.lane(l),
        }
    }
}

/// [`super::PairForce`] of two contacts.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairForce2 {
    /// normal forces (N), compression positive
    pub fn_: F2,
    /// tangential forces on i (N)
    pub ft: V2,
}
