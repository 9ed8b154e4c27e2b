//! Rigid clumps of (possibly overlapping) spheres: mass properties and free-rigid-body
//! rotation.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// Mass properties of a union of spheres.
#[derive(Debug, Clone, Copy)]
pub struct MassProps {
    /// mass (kg)
    pub mass: f64,
    /// centre of mass (m)
    pub com: Vector3<f64>,
    /// inertia tensor about the centre of mass, in the input frame (kg·m²)
    pub inertia: Matrix3<f64>,
}

/// Mass properties of the union of spheres (`centers`, `radii`) of density `rho`.
///
/// If no two spheres overlap the result is exact (sum of spheres, parallel-axis theorem).
/// Otherwise the union is sampled on a regular grid of `resolution` cells along its largest
/// extent (midpoint rule); the relative error in mass and inertia is ~1/resolution^1.5
/// (measured: < 0.3 % at resolution 80 for two spheres overlapping by half a radius; see the
/// tests), and the caller should compute each clump *template* once.
pub fn mass_properties(
    centers: &[Vector3<f64>],
    radii: &[f64],
    rho: f64,
    resolution: usize,
) -> MassProps {
    let n = centers.len();
    let overlapping =
        (0..n).any(|a| (a + 1..n).any(|b| (centers[a] - centers[b]).norm() < radii[a] + radii[b]));
    if !overlapping {
        let mut mass = 0.0;
        let mut com = Vector3::zeros();
        for (c, r) in centers.iter().zip(radii) {
            let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
            mass += m;
            com += c * m;
        }
        com /= mass;
        let mut inertia = Matrix3::zeros();
        for (c, r) in centers.iter().zip(radii) {
            let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
            let d = c - com;
            inertia += Matrix3::identity() * (0.4 * m * r * r + m * d.norm_squared())
                - d * d.transpose() * m;
        }
        return MassProps { mass, com, inertia };
    }
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for (c, r) in centers.iter().zip(radii) {
        lo = lo.inf(&(c - Vector3::repeat(*r)));
        hi = hi.sup(&(c + Vector3::repeat(*r)));
    }
    let ext = hi - lo;
    let h = ext.max() / resolution.max(4) as f64;
    let dims = ext.map(|e| ((e / h).ceil() as usize).max(1));
    let dv = h * h * h;
    let (mut m0, mut m1, mut m2) = (0.0, Vector3::zeros(), Matrix3::zeros());
    for iz in 0..dims.z {
        for iy in 0..dims.y {
            for ix in 0..dims.x {
                let p = lo + Vector3::new(ix as f64 + 0.5, iy as f64 + 0.5, iz as f64 + 0.5) * h;
                if centers
                    .iter()
                    .zip(radii)
                    .any(|(c, r)| (p - c).norm_squared() <= r * r)
                {
                    m0 += 1.0;
                    m1 += p;
                    m2 += p * p.transpose();
                }
            }
        }
    }
    let mass = rho * dv * m0;
    let com = m1 / m0;
    // second moment about com: Σ (p−c)(p−c)ᵀ = Σ p pᵀ − m0 c cᵀ
    let s = (m2 - com * com.transpose() * m0) * (rho * dv);
    let inertia = Matrix3::identity() * s.trace() - s;
    MassProps { mass, com, inertia }
}

/// A rigid clump. Members are ordinary particles (permanent ids `members`) whose positions
/// and velocities the engine sets from the clump every step; their forces are summed onto
/// the clump. Body frame = principal axes.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Clump {
    /// permanent ids of member spheres
    pub members: Vec<u32>,
    /// member centres in the body frame relative to the centre of mass (m)
    pub offsets: Vec<Vector3<f64>>,
    /// mass (kg)
    pub mass: f64,
    /// principal moments of inertia (kg·m²)
    pub inertia: Vector3<f64>,
    /// centre of mass (m)
    pub pos: Vector3<f64>,
    /// velocity of the centre of mass (m/s)
    pub vel: Vector3<f64>,
    /// orientation body → world
    pub q: UnitQuaternion<f64>,
    /// angular momentum about the centre of mass, world frame (kg·m²/s)
    pub ang_mom: Vector3<f64>,
    /// total force of the last evaluation (N), gravity included
    pub force: Vector3<f64>,
    /// total torque about the centre of mass (N·m)
    pub torque: Vector3<f64>,
    /// true: the clump is held fixed (moves with `vel`, does not rotate)
    pub fixed: bool,
}

impl Clump {
    /// Angular velocity in the world frame (rad/s): `ω = R I⁻¹ Rᵀ L`.
    pub fn omega(&self) -> Vector3<f64> {
        if self.fixed {
            return Vector3::zeros();
        }
        let lb = self.q.inverse_transform_vector(&self.ang_mom);
        self.q.transform_vector(&lb.component_div(&self.inertia))
    }

    /// Set the angular velocity (world frame, rad/s).
    pub fn set_omega(&mut self, w: &Vector3<f64>) {
        let wb = self.q.inverse_transform_vector(w);
        self.ang_mom = self.q.transform_vector(&wb.component_mul(&self.inertia));
    }

    /// Kinetic energy (J).
    pub fn kinetic_energy(&self) -> f64 {
        let lb = self.q.inverse_transform_vector(&self.ang_mom);
        0.5 * self.mass * self.vel.norm_squared()
            + 0.5
                * (lb.x * lb.x / self.inertia.x
                    + lb.y * lb.y / self.inertia.y
                    + lb.z * lb.z / self.inertia.z)
    }

    /// Free rotation over `dt` by the symplectic splitting of the rigid-body kinetic energy
    /// into the three principal-axis rotations (Dullweber–Reich–Leimkuhler / NO_SQUISH):
    /// `R1(dt/2) R2(dt/2) R3(dt) R2(dt/2) R1(dt/2)`. Each sub-flow rotates the body about one
    /// principal axis by `φ = h π_k / I_k` (π = body angular momentum). The world angular
    /// momentum is conserved exactly; the energy error is bounded (no drift).
    pub fn rotate_free(&mut self, dt: f64) {
        if self.fixed {
            return;
        }
        let mut pi = self.q.inverse_transform_vector(&self.ang_mom);
        let mut q = self.q;
        let seq = [(0usize, 0.5), (1, 0.5), (2, 1.0), (1, 0.5), (0, 0.5)];
        for (k, f) in seq {
            let phi = f * dt * pi[k] / self.inertia[k];
            let axis = Vector3::ith_axis(k);
            let r = UnitQuaternion::from_axis_angle(&axis, phi);
            // body rotates by +φ about axis k: body-frame angular momentum rotates by −φ
            pi = r.inverse_transform_vector(&pi);
            q *= r;
        }
        q.renormalize_fast();
        self.q = q;
        self.ang_mom = q.transform_vector(&pi);
    }

    /// World position of member `m` (index into `members`).
    #[inline]
    pub fn member_pos(&self, m: usize) -> Vector3<f64> {
        self.pos + self.q.transform_vector(&self.offsets[m])
    }
}

/// Build a clump description from world-frame sphere centres; returns the clump (members
/// left empty; the engine fills them) with its body frame on the principal axes.
pub fn clump_from_spheres(
    centers: &[Vector3<f64>],
    radii: &[f64],
    rho: f64,
    resolution: usize,
) -> Clump {
    let mp = mass_properties(centers, radii, rho, resolution);
    let eig = nalgebra::SymmetricEigen::new(mp.inertia);
    let mut rot = eig.eigenvectors;
    if rot.determinant() < 0.0 {
        let c = -rot.column(2);
        rot.set_column(2, &c);
    }
    let q = UnitQuaternion::from_matrix(&rot);
    let offsets = centers
        .iter()
        .map(|c| q.inverse_transform_vector(&(c - mp.com)))
        .collect();
    Clump {
        members: Vec::new(),
        offsets,
        mass: mp.mass,
        inertia: eig.eigenvalues,
        pos: mp.com,
        vel: Vector3::zeros(),
        q,
        ang_mom: Vector3::zeros(),
        force: Vector3::zeros(),
        torque: Vector3::zeros(),
        fixed: false,
    }
}
