//! Layered linear elasticity (Burmister) for an axisymmetric surface load, by Hankel
//! transform and transfer matrices; written for the DEM checks (seed 003 compares DEM with
//! BISAR). Depth `z` positive downward, displacement `u_z` positive downward, stresses
//! tension positive.
//!
//! Hankel transforms (order 0 for u_z, σ_zz; order 1 for u_r, σ_rz):
//! `u_z = ∫ U(ξ,z) J0(ξr) ξ dξ`, `u_r = ∫ V J1 ξ dξ`, `σ_zz = ∫ S J0 ξ dξ`, `σ_rz = ∫ T J1 ξ dξ`.
//! Navier's equations and Hooke's law become, in each homogeneous layer (λ, μ),
//!
//! ```text
//! U' = (S − λξV)/(λ+2μ)         V' = ξU + T/μ
//! S' = −ξT                       T' = 4μ(λ+μ)/(λ+2μ) ξ² V + λ/(λ+2μ) ξ S
//! ```
//!
//! so `y = [U, V, S, T]` is carried through a layer of thickness h by `exp(A h)` (bonded
//! interfaces: y continuous). Top: `S = −p̂(ξ)`, `T = 0`; bottom: a rigid bonded base
//! (`U = V = 0`) or a half-space, whose state must lie in the decaying subspace of its `A`
//! (the spectral projector onto the growing eigenvalue +ξ, `P₊ = (A+ξ)²[1/(4ξ²) −
//! (A−ξ)/(4ξ³)]`, annihilates it). For large ξ the deep layers are invisible (their
//! influence is `O(e^{−2ξd})`): once ξ·d > 30 at a layer's top, that layer's upper
//! neighbour is taken as a half-space, which also keeps the exponentials finite.
//! Uniform pressure p on a circle of radius a: `p̂(ξ) = p a J1(ξa)/ξ`.

use nalgebra::{Matrix4, Vector4};

/// One elastic layer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layer {
    /// Young's modulus [Pa].
    pub e: f64,
    /// Poisson ratio.
    pub nu: f64,
    /// Thickness [m] (ignored for the last layer of a half-space system).
    pub h: f64,
}

/// What lies below the last layer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Base {
    /// The last layer is a half-space.
    HalfSpace,
    /// A rigid base bonded to the last layer (u = 0 at its bottom).
    Rigid,
}

/// A layered system under a uniform circular pressure.
#[derive(Debug, Clone)]
pub struct LayeredSystem {
    /// Layers from the surface down.
    pub layers: Vec<Layer>,
    /// The bottom condition.
    pub base: Base,
}

/// Axial response at one depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisResponse {
    /// Vertical displacement on the axis [m], positive downward.
    pub uz: f64,
    /// Vertical normal stress on the axis [Pa], tension positive.
    pub szz: f64,
}

fn system_matrix(l: &Layer, xi: f64) -> Matrix4<f64> {
    let mu = l.e / (2.0 * (1.0 + l.nu));
    let lam = l.e * l.nu / ((1.0 + l.nu) * (1.0 - 2.0 * l.nu));
    let m = lam + 2.0 * mu;
    Matrix4::new(
        0.0,
        -lam * xi / m,
        1.0 / m,
        0.0,
        xi,
        0.0,
        0.0,
        1.0 / mu,
        0.0,
        0.0,
        0.0,
        -xi,
        0.0,
        4.0 * mu * (lam + mu) / m * xi * xi,
        lam / m * xi,
        0.0,
    )
}

/// Bessel J0 (Abramowitz & Stegun 9.4.1 / 9.4.3, |error| < 5e-8 · max(1, ...)).
pub fn bessel_j0(x: f64) -> f64 {
    let ax = x.abs();
    if ax <= 3.0 {
        let y = (x / 3.0).powi(2);
        1.0 + y
            * (-2.2499997
                + y * (1.2656208
                    + y * (-0.3163866 + y * (0.0444479 + y * (-0.0039444 + y * 0.0002100)))))
    } else {
        let y = 3.0 / ax;
        let f0 = 0.79788456
            + y * (-0.00000077
                + y * (-0.00552740
                    + y * (-0.00009512 + y * (0.00137237 + y * (-0.00072805 + y * 0.00014476)))));
        let t0 = ax - std::f64::consts::FRAC_PI_4
            + y * (-0.04166397
                + y * (-0.00003954
                    + y * (0.00262573 + y * (-0.00054125 + y * (-0.00029333 + y * 0.00013558)))));
        f0 * t0.cos() / ax.sqrt()
    }
}

/// Bessel J1 (Abramowitz & Stegun 9.4.4 / 9.4.6).
pub fn bessel_j1(x: f64) -> f64 {
    let ax = x.abs();
    let v = if ax <= 3.0 {
        let y = (x / 3.0).powi(2);
        ax * (0.5
            + y * (-0.56249985
                + y * (0.21093573
                    + y * (-0.03954289 + y * (0.00443319 + y * (-0.00031761 + y * 0.00001109))))))
    } else {
        let y = 3.0 / ax;
        let f1 = 0.79788456
            + y * (0.00000156
                + y * (0.01659667
                    + y * (0.00017105 + y * (-0.00249511 + y * (0.00113653 - y * 0.00020033)))));
        let t1 = ax - 3.0 * std::f64::consts::FRAC_PI_4
            + y * (0.12499612
                + y * (0.00005650
                    + y * (-0.00637879 + y * (0.00074348 + y * (0.00079824 - y * 0.00029166)))));
        f1 * t1.cos() / ax.sqrt()
    };
    if x < 0.0 { -v } else { v }
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

impl LayeredSystem {
    /// A homogeneous half-space.
    pub fn half_space(e: f64, nu: f64) -> Self {
        LayeredSystem {
            layers: vec![Layer { e, nu, h: 0.0 }],
            base: Base::HalfSpace,
        }
    }

    /// Checks the layers.
    pub fn validate(&self) -> Result<(), String> {
        if self.layers.is_empty() {
            return Err("a layered system needs at least one layer".into());
        }
        for (k, l) in self.layers.iter().enumerate() {
            let last = k + 1 == self.layers.len();
            if !(l.e.is_finite() && l.e > 0.0) {
                return Err(format!("layer {k}: modulus {} must be positive", l.e));
            }
            if !(l.nu.is_finite() && l.nu > -1.0 && l.nu < 0.5) {
                return Err(format!(
                    "layer {k}: Poisson ratio {} must be in (-1, 0.5)",
                    l.nu
                ));
            }
            let needs_h = !last || self.base == Base::Rigid;
            if needs_h && !(l.h.is_finite() && l.h > 0.0) {
                return Err(format!("layer {k}: thickness {} must be positive", l.h));
            }
        }
        Ok(())
    }

    /// Transform of the state [U, V, S, T] at depth `z` for a unit load transform
    /// S(0) = −1 (multiply by p̂(ξ)).
    fn state(&self, xi: f64, z: f64) -> Vector4<f64> {
        // Layers visible at this ξ: stop where ξ·(top depth) > 30 and treat the layer above
        // as a half-space (deeper layers contribute O(e^{-60})).
        let mut tops = Vec::with_capacity(self.layers.len());
        let mut d = 0.0;
        for l in &self.layers {
            tops.push(d);
            d += l.h;
        }
        let mut n = self.layers.len();
        let mut base = self.base;
        for (k, &top) in tops.iter().enumerate().skip(1) {
            if xi * top > 30.0 {
                n = k;
                base = Base::HalfSpace;
                break;
            }
        }
        if base == Base::Rigid && xi * d > 30.0 {
            // a rigid base that deep is invisible too
            base = Base::HalfSpace;
        }
        // Propagators of the visible layers (the last one only if it has a bottom).
        let mats: Vec<Matrix4<f64>> = (0..n).map(|k| system_matrix(&self.layers[k], xi)).collect();
        let mut m = Matrix4::identity();
        let mut through = Vec::with_capacity(n);
        let propagated = if base == Base::Rigid { n } else { n - 1 };
        for (k, a) in mats.iter().enumerate().take(propagated) {
            through.push(m);
            m = (a * self.layers[k].h).exp() * m;
        }
        through.push(m);
        // Bottom condition rows C (applied to M y0).
        let i4 = Matrix4::identity();
        let growing = |a: &Matrix4<f64>| {
            (a + i4 * xi)
                * (a + i4 * xi)
                * (i4 / (4.0 * xi * xi) - (a - i4 * xi) / (4.0 * xi.powi(3)))
        };
        let c: nalgebra::Matrix2x4<f64> = match base {
            Base::Rigid => nalgebra::Matrix2x4::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0),
            Base::HalfSpace => {
                let p = growing(&mats[n - 1]);
                // P₊ has rank 2: keep its two strongest directions (SVD).
                let svd = p.svd(true, false);
                let u = svd.u.unwrap_or_else(Matrix4::identity);
                let mut idx = [0usize, 1, 2, 3];
                idx.sort_by(|&x, &y| svd.singular_values[y].total_cmp(&svd.singular_values[x]));
                let r0 = u.column(idx[0]).transpose() * p;
                let r1 = u.column(idx[1]).transpose() * p;
                nalgebra::Matrix2x4::from_rows(&[r0, r1])
            }
        };
        let cm = c * m;
        // y0 = [U0, V0, −1, 0]
        let lhs = nalgebra::Matrix2::new(cm[(0, 0)], cm[(0, 1)], cm[(1, 0)], cm[(1, 1)]);
        let rhs = nalgebra::Vector2::new(cm[(0, 2)], cm[(1, 2)]);
        let uv = lhs
            .lu()
            .solve(&rhs)
            .unwrap_or_else(nalgebra::Vector2::zeros);
        let y0 = Vector4::new(uv[0], uv[1], -1.0, 0.0);
        // Propagate to z.
        let mut top = 0.0;
        for k in 0..n {
            let last = k + 1 == n;
            let h = self.layers[k].h;
            let a = mats[k];
            let y_top = through[k] * y0;
            if last && base == Base::HalfSpace {
                // decaying part only, in closed form: e^{−ξs}(1 + (A+ξ)s) P₋ y
                let s = z - top;
                let dec = (i4 - growing(&a)) * y_top;
                return ((i4 + (a + i4 * xi) * s) * dec) * (-xi * s).exp();
            }
            if last || z <= top + h {
                return (a * (z - top)).exp() * y_top;
            }
            top += h;
        }
        through[n - 1] * y0
    }

    /// Axial displacement and vertical stress at depth `z` under pressure `p` on a circle
    /// of radius `a` (Hankel integrals by 24-point Gauss panels of width π/(2a), up to
    /// ξ a = `xi_max_a`; 400 gives ~1e-4 at the surface).
    pub fn axis(&self, p: f64, a: f64, z: f64, xi_max_a: f64) -> AxisResponse {
        self.integrate(p, a, z, xi_max_a, |_| 1.0)
    }

    /// Vertical displacement and stress at radius `r` from the axis, depth `z` (the
    /// Hankel integrals of [`LayeredSystem::axis`] with the kernel `J0(ξr)`).
    pub fn at(&self, p: f64, a: f64, r: f64, z: f64, xi_max_a: f64) -> AxisResponse {
        self.integrate(p, a, z, xi_max_a, |xi| bessel_j0(xi * r))
    }

    /// Mean vertical displacement and stress over the loaded disk (radius `a`) at depth
    /// `z`: the kernel `2 J1(ξa)/(ξa)` (the disk average of `J0(ξr)`). At the surface the
    /// mean displacement is the work-conjugate deflection of the uniform load.
    pub fn disk_mean(&self, p: f64, a: f64, z: f64, xi_max_a: f64) -> AxisResponse {
        self.integrate(p, a, z, xi_max_a, |xi| {
            let x = xi * a;
            if x < 1e-8 {
                1.0
            } else {
                2.0 * bessel_j1(x) / x
            }
        })
    }

    /// Mean vertical displacement and stress over a disk of radius `a` whose centre lies at
    /// distance `d` from the axis of the load (radius `a`, pressure `p`): the disk average
    /// of `J0(ξ|r − d|)` is `J0(ξd) · 2 J1(ξa)/(ξa)` (Graf's addition theorem). With `d = 0`
    /// this is [`LayeredSystem::disk_mean`]; summing over loads gives superposed patches.
    pub fn disk_mean_at(&self, p: f64, a: f64, d: f64, z: f64, xi_max_a: f64) -> AxisResponse {
        self.integrate(p, a, z, xi_max_a, |xi| {
            let x = xi * a;
            let m = if x < 1e-8 {
                1.0
            } else {
                2.0 * bessel_j1(x) / x
            };
            m * bessel_j0(xi * d)
        })
    }

    fn integrate(
        &self,
        p: f64,
        a: f64,
        z: f64,
        xi_max_a: f64,
        kernel: impl Fn(f64) -> f64,
    ) -> AxisResponse {
        let gl = gauss_legendre(24);
        let panel = 0.5 * std::f64::consts::PI / a;
        // (see `cut` below)
        let panels = (xi_max_a / a / panel).ceil() as usize;
        let (mut uz, mut szz) = (0.0, 0.0);
        let cut = if self.layers.len() == 1 && self.base == Base::HalfSpace {
            40.0
        } else {
            10.0
        };
        for k in 0..panels {
            let (x0, x1) = (k as f64 * panel, (k + 1) as f64 * panel);
            // below the surface the integrand decays like e^{−ξz}; with finite layers the
            // forward propagation exp(Az) amplifies round-off by e^{ξz}, so stop at ξz = 10
            // (tail ~5e-5; at ξz ≤ 12 it put 2 % of p of noise on axis stresses near a
            // rigid base); a lone half-space uses the decaying closed form: ξz ≤ 40
            if z > 0.0 && x0 * z > cut {
                break;
            }
            for &(t, w) in &gl {
                let xi = 0.5 * (x0 + x1) + 0.5 * (x1 - x0) * t;
                let load = p * a * bessel_j1(xi * a) / xi;
                let y = self.state(xi, z);
                let jw = w * 0.5 * (x1 - x0) * xi * load * kernel(xi);
                uz += y[0] * jw;
                szz += y[2] * jw;
            }
        }
        AxisResponse { uz, szz }
    }
}

/// Boussinesq: uniform pressure p on a circle of radius a over a homogeneous half-space
/// (E, ν): axial vertical displacement and stress at depth z (compression negative).
pub fn boussinesq_axis(p: f64, a: f64, e: f64, nu: f64, z: f64) -> AxisResponse {
    let s = (a * a + z * z).sqrt();
    let uz = p * (1.0 + nu) / e * (a * a / s + (1.0 - 2.0 * nu) * (s - z));
    let szz = -p * (1.0 - z.powi(3) / s.powi(3));
    AxisResponse { uz, szz }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bessel_functions_match_tabulated_values() {
        for (x, j0, j1) in [
            (0.0, 1.0, 0.0),
            (1.0, 0.7651976866, 0.4400505857),
            (2.5, -0.0483837765, 0.4970941025),
            (5.0, -0.1775967713, -0.3275791376),
            (10.0, -0.2459357645, 0.0434727462),
            (30.0, -0.0863679835, -0.1187510626),
        ] {
            assert!((bessel_j0(x) - j0).abs() < 1e-7, "J0({x})");
            assert!((bessel_j1(x) - j1).abs() < 1e-7, "J1({x})");
        }
    }

    #[test]
    fn homogeneous_half_space_reproduces_boussinesq() {
        let (p, a) = (0.7e6, 0.1065);
        for nu in [0.0, 0.25, 0.35, 0.45] {
            let e = 5e8;
            let sys = LayeredSystem::half_space(e, nu);
            for z in [0.0, 0.05, 0.1065, 0.2, 0.4] {
                let r = sys.axis(p, a, z, 400.0);
                let b = boussinesq_axis(p, a, e, nu, z);
                assert!(
                    (r.uz - b.uz).abs() < 2e-4 * b.uz.abs(),
                    "nu {nu} z {z}: uz {} vs {}",
                    r.uz,
                    b.uz
                );
                if z > 0.0 {
                    assert!(
                        (r.szz - b.szz).abs() < 2e-4 * p,
                        "nu {nu} z {z}: szz {} vs {}",
                        r.szz,
                        b.szz
                    );
                }
            }
        }
    }

    #[test]
    fn identical_layers_are_one_half_space_and_a_stiff_top_spreads_the_load() {
        let (p, a, e, nu) = (0.7e6, 0.1, 3e8, 0.35);
        let split = LayeredSystem {
            layers: vec![
                Layer { e, nu, h: 0.04 },
                Layer { e, nu, h: 0.06 },
                Layer { e, nu, h: 0.0 },
            ],
            base: Base::HalfSpace,
        };
        for z in [0.0, 0.03, 0.08, 0.2] {
            let r = split.axis(p, a, z, 400.0);
            let b = boussinesq_axis(p, a, e, nu, z);
            assert!(
                (r.uz - b.uz).abs() < 2e-4 * b.uz,
                "z {z}: {} vs {}",
                r.uz,
                b.uz
            );
        }
        // A stiff top layer (10x) carries the load in bending: less stress below it.
        let stiff = LayeredSystem {
            layers: vec![
                Layer {
                    e: 10.0 * e,
                    nu,
                    h: 0.1,
                },
                Layer { e, nu, h: 0.0 },
            ],
            base: Base::HalfSpace,
        };
        let below = stiff.axis(p, a, 0.1, 400.0).szz;
        let homog = boussinesq_axis(p, a, e, nu, 0.1).szz;
        assert!(below.abs() < 0.7 * homog.abs(), "{below} vs {homog}");
        // A rigid base under a thin layer stiffens the surface.
        let on_rock = LayeredSystem {
            layers: vec![Layer { e, nu, h: 0.1 }],
            base: Base::Rigid,
        };
        let w = on_rock.axis(p, a, 0.0, 400.0).uz;
        let w_hs = boussinesq_axis(p, a, e, nu, 0.0).uz;
        assert!(w > 0.0 && w < 0.8 * w_hs, "{w} vs {w_hs}");
    }

    #[test]
    fn off_axis_and_disk_mean_deflections_match_the_half_space_closed_forms() {
        // Surface of a half-space under uniform pressure on a circle: w(r) =
        // 4 p a (1−ν²)/(π E) · E(r/a) (complete elliptic integral of the 2nd kind, modulus
        // r/a); the mean over the disk is 16/(3π) p a (1−ν²)/E.
        let (p, a, e, nu) = (0.7e6, 0.05, 4e8, 0.3);
        let sys = LayeredSystem::half_space(e, nu);
        let c = p * a * (1.0 - nu * nu) / e;
        let on_axis = sys.at(p, a, 0.0, 0.0, 400.0).uz;
        assert!(
            (on_axis - 2.0 * c).abs() < 3e-4 * c,
            "{on_axis} vs {}",
            2.0 * c
        );
        // E(k = 0.5) = 1.4674622093
        let half = sys.at(p, a, 0.5 * a, 0.0, 400.0).uz;
        let want = 4.0 / std::f64::consts::PI * c * 1.467_462_209_3;
        assert!((half - want).abs() < 5e-4 * want, "{half} vs {want}");
        let mean = sys.disk_mean(p, a, 0.0, 400.0).uz;
        let want = 16.0 / (3.0 * std::f64::consts::PI) * c;
        assert!((mean - want).abs() < 3e-4 * want, "{mean} vs {want}");
        // off-centre disk: d = 0 is the disk mean; far away the load acts as a point
        // force P = p π a²: w = P (1 − ν²)/(π E d)
        let same = sys.disk_mean_at(p, a, 0.0, 0.0, 400.0).uz;
        assert!((same - mean).abs() < 1e-9 * mean, "{same} vs {mean}");
        let d = 8.0 * a;
        let far = sys.disk_mean_at(p, a, d, 0.0, 400.0).uz;
        let point =
            p * std::f64::consts::PI * a * a * (1.0 - nu * nu) / (std::f64::consts::PI * e * d);
        assert!((far - point).abs() < 0.01 * point, "{far} vs {point}");
        // below the surface the disk mean of σ_zz is smaller than the axis value
        let (m, ax) = (
            sys.disk_mean(p, a, a, 400.0).szz,
            sys.axis(p, a, a, 400.0).szz,
        );
        assert!(m.abs() < ax.abs() && m < 0.0, "{m} vs {ax}");
    }
}
