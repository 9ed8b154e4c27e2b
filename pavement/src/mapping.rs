//! Mapping between the tire-frame contact grid and the pavement's surface particles.
//!
//! Forces (grid → particles, conservative): a node force F acting at the node point
//! r_n is shared among the surface particles near the node with weights w_i,
//! Σ w_i = 1. The weights are local maximum-entropy shape functions (positive, with
//! linear precision in the horizontal plane; prior: the kernel (1 − d²/h²)²), so they
//! also reproduce the node's horizontal position: Σ w_i (x_i, y_i) = (x_n, y_n). Particle i receives the
//! force w_i F at its centre c_i and the couple (0, 0, z_n − z_i) × w_i F — the lever of
//! a force acting on the surface above the centre — so that for every node
//!
//! ```text
//! Σ_i w_i F = F                                      (total force)
//! Σ_i [c_i × w_i F + (0, 0, z_n − z_i) × w_i F] = r_n × F   (total moment)
//! ```
//!
//! exactly, to round-off, and a vertical load spins no particle. (Seed 000's
//! Algorithm 3 spreads the moments in a way that is not r × F.) Where fewer than three
//! non-collinear particles are in reach, the weights fall back to the normalised
//! kernel, and the full couple (r_n − c_i) × w_i F keeps the moment exact. A node
//! always finds a particle: over a gap wider than the kernel the nearest surface
//! particle takes the whole force, so no force is dropped.
//!
//! Displacements (particles → grid, consistent): u(r_n) = Σ_i w_i (u_i + θ_i × (r_n − c_i))
//! with the same weights, i.e. the transpose of the force map: the work of the node
//! forces on the node displacements equals the work of the particle forces and
//! couples on the particle displacements and rotations.

use nalgebra::Vector3;

/// Lowest MLS weight accepted at a node outside the hull (see `SurfaceMap::mls`).
const MLS_FLOOR: f64 = 0.5;

/// Kernel weight of a particle at horizontal distance `d` from the node, for a
/// kernel radius `h`: (1 − (d/h)²)², compact, smooth, positive inside.
#[inline]
fn kernel(d: f64, h: f64) -> f64 {
    let q = d / h;
    if q >= 1.0 {
        0.0
    } else {
        let s = 1.0 - q * q;
        s * s
    }
}

/// Node → particle weights in CSR form, rebuilt whenever the grid or the surface moves.
#[derive(Debug, Clone, Default)]
pub struct SurfaceMap {
    /// `start[n]..start[n + 1]` indexes node n's entries.
    start: Vec<u32>,
    /// Node n's weights reproduce its horizontal position (max-ent); else full couples.
    linear: Vec<bool>,
    particle: Vec<u32>,
    weight: Vec<f64>,
    /// Node points r_n the map was built for.
    nodes: Vec<Vector3<f64>>,
    /// Bins of surface particles in the horizontal plane (reused scratch).
    bins: Vec<Vec<u32>>,
    /// Scratch of the max-ent Newton iteration (offsets, weights, trial weights),
    /// reused so that a build, run every macro step, allocates nothing per node.
    scratch: MaxEntScratch,
    /// Nodes without linear-precise weights apply the full couple (r_n − c_i) × w_i F
    /// (moment exact) if true; only the vertical lever's couple if false (the default:
    /// full couples on turning edge particles fed energy into moving-patch runs), then
    /// [`SurfaceMap::moment_defect`] is the moment not transmitted.
    pub full_couples: bool,
}

/// Where the surface particles are (horizontal binning for the node search).
#[derive(Debug, Clone, Copy)]
pub struct SurfaceBins {
    /// Lower corner of the binned area, x and y [m].
    pub origin: [f64; 2],
    /// Bin size [m] (≥ the kernel radius, so a search looks at 3 × 3 bins).
    pub size: f64,
    /// Number of bins along x and y.
    pub count: [usize; 2],
}

/// Per-node buffers of [`SurfaceMap::linear_precision`].
#[derive(Debug, Clone, Default)]
struct MaxEntScratch {
    /// Scaled horizontal offsets d_i of the node's particles.
    d: Vec<[f64; 2]>,
    /// Current weights.
    w: Vec<f64>,
    /// Weights at the line-search candidate.
    w_try: Vec<f64>,
}

/// Normalised max-ent weights `w_i = k_i exp(λ·d_i) / Z` into `w`; returns log Z. The
/// exponent is shifted by its maximum so that no exp overflows.
fn max_ent_weights(lam: &[f64; 2], d: &[[f64; 2]], k: &[f64], w: &mut [f64]) -> f64 {
    let emax = d
        .iter()
        .map(|di| lam[0] * di[0] + lam[1] * di[1])
        .fold(f64::NEG_INFINITY, f64::max);
    let mut z = 0.0;
    for ((wi, di), ki) in w.iter_mut().zip(d).zip(k) {
        *wi = ki * ((lam[0] * di[0] + lam[1] * di[1]) - emax).exp();
        z += *wi;
    }
    for wi in w.iter_mut() {
        *wi /= z;
    }
    z.ln() + emax
}

impl SurfaceMap {
    /// Builds the map for node points `nodes` over the surface particles `surface`
    /// (indices into `centres`), with kernel radius `h` [m] (e.g. the mean surface
    /// particle radius × 1.5).
    pub fn build(
        &mut self,
        nodes: &[Vector3<f64>],
        centres: &[Vector3<f64>],
        surface: &[u32],
        h: f64,
    ) {
        assert!(h > 0.0, "kernel radius must be positive");
        self.start.clear();
        self.linear.clear();
        self.particle.clear();
        self.weight.clear();
        self.nodes.clear();
        self.nodes.extend_from_slice(nodes);
        if surface.is_empty() {
            self.start.resize(nodes.len() + 1, 0);
            self.linear.resize(nodes.len(), false);
            return;
        }
        let bins = self.bin(centres, surface, h);
        self.start.push(0);
        for (n, r) in nodes.iter().enumerate() {
            let first = self.particle.len();
            if n > 0 && nodes[n - 1] == *r {
                // The same point as the node before (the grid's nodes beyond the
                // specimen's edge are clamped onto it, so whole rows repeat one point,
                // all of them once the wheel has left the layer): the same weights.
                let (a, b) = (self.start[n - 1] as usize, self.start[n] as usize);
                self.particle.extend_from_within(a..b);
                self.weight.extend_from_within(a..b);
                self.linear.push(self.linear[n - 1]);
                self.start.push(self.particle.len() as u32);
                continue;
            }
            let (bx, by) = bins.locate(r.x, r.y);
            let mut total = 0.0;
            for ix in bx.saturating_sub(1)..(bx + 2).min(bins.count[0]) {
                for iy in by.saturating_sub(1)..(by + 2).min(bins.count[1]) {
                    for &p in &self.bins[ix * bins.count[1] + iy] {
                        let c = centres[p as usize];
                        let d = ((c.x - r.x).powi(2) + (c.y - r.y).powi(2)).sqrt();
                        let w = kernel(d, h);
                        if w > 0.0 {
                            self.particle.push(p);
                            self.weight.push(w);
                            total += w;
                        }
                    }
                }
            }
            if total > 0.0 {
                let linear =
                    self.linear_precision(first, r, centres) || self.mls(first, r, centres);
                if !linear {
                    for w in &mut self.weight[first..] {
                        *w /= total;
                    }
                }
                self.linear.push(linear);
            } else {
                // A gap (or a node off the specimen): the nearest surface particle
                // takes the whole force.
                let nearest = surface
                    .iter()
                    .copied()
                    .min_by(|&a, &b| {
                        let da = (centres[a as usize].xy() - r.xy()).norm_squared();
                        let db = (centres[b as usize].xy() - r.xy()).norm_squared();
                        da.total_cmp(&db)
                    })
                    .unwrap_or(surface[0]);
                self.particle.push(nearest);
                self.weight.push(1.0);
                self.linear.push(false);
            }
            self.start.push(self.particle.len() as u32);
        }
    }

    /// Turns the kernel weights k_i of one node into positive shape functions with
    /// linear precision (local maximum-entropy weights, Arroyo & Ortiz 2006):
    /// `w_i = k_i exp(λ·d_i) / Z`, `d_i` the horizontal offset of particle i from the
    /// node, with λ ∈ R² minimising the convex `log Z(λ)`, whose gradient is
    /// `Σ w_i d_i`. At the minimum the weights reproduce the node's position exactly;
    /// all are positive, so no particle is pulled against the load (MLS shape functions
    /// can be negative near the edge of the particle cloud, and under a moving 0.7 MPa
    /// patch those pulls tore surface particles out of the layer). Returns false
    /// (weights untouched) if the node is outside the convex hull of its particles
    /// (no positive linear-precise weights exist) or Newton does not converge.
    fn linear_precision(
        &mut self,
        first: usize,
        r: &Vector3<f64>,
        centres: &[Vector3<f64>],
    ) -> bool {
        let m = self.particle.len() - first;
        if m < 3 {
            return false;
        }
        let mut scale = 0.0f64;
        for &p in &self.particle[first..] {
            let c = centres[p as usize];
            scale = scale.max((c.x - r.x).abs()).max((c.y - r.y).abs());
        }
        if scale <= 0.0 {
            return false;
        }
        let MaxEntScratch { d, w, w_try } = &mut self.scratch;
        d.clear();
        d.extend(self.particle[first..].iter().map(|&p| {
            let c = centres[p as usize];
            [(c.x - r.x) / scale, (c.y - r.y) / scale]
        }));
        w.clear();
        w.resize(m, 0.0);
        w_try.clear();
        w_try.resize(m, 0.0);
        let k = &self.weight[first..];
        let mut lam = [0.0f64; 2];
        let mut logz = max_ent_weights(&lam, d, k, w);
        let mut converged = false;
        for _ in 0..60 {
            let (mut g, mut hm) = ([0.0f64; 2], [[0.0f64; 2]; 2]);
            for (wi, di) in w.iter().zip(d.iter()) {
                g[0] += wi * di[0];
                g[1] += wi * di[1];
            }
            if g[0].abs().max(g[1].abs()) < 1e-14 {
                converged = true;
                break;
            }
            for (wi, di) in w.iter().zip(d.iter()) {
                let (x, y) = (di[0] - g[0], di[1] - g[1]);
                hm[0][0] += wi * x * x;
                hm[0][1] += wi * x * y;
                hm[1][1] += wi * y * y;
            }
            let det = hm[0][0] * hm[1][1] - hm[0][1] * hm[0][1];
            if det.is_nan() || det <= 1e-14 * (hm[0][0] + hm[1][1]).powi(2) {
                return false;
            }
            let step = [
                -(hm[1][1] * g[0] - hm[0][1] * g[1]) / det,
                -(hm[0][0] * g[1] - hm[0][1] * g[0]) / det,
            ];
            // backtracking line search on the convex log Z
            let mut t = 1.0;
            loop {
                let cand = [lam[0] + t * step[0], lam[1] + t * step[1]];
                let lz = max_ent_weights(&cand, d, k, w_try);
                if lz <= logz + 1e-4 * t * (g[0] * step[0] + g[1] * step[1]) || t < 1e-6 {
                    lam = cand;
                    logz = lz;
                    std::mem::swap(w, w_try);
                    break;
                }
                t *= 0.5;
            }
            if lam[0].abs().max(lam[1].abs()) > 1e3 {
                // the minimum is at infinity: the node is outside the hull
                return false;
            }
        }
        if !converged {
            return false;
        }
        self.weight[first..].copy_from_slice(w);
        true
    }

    /// Outside the convex hull of its particles (the specimen's edges) a node gets
    /// moving-least-squares weights with a linear basis [1, x − x_n, y − y_n]: the
    /// linear extrapolation, exact in force and moment without couples; its weights
    /// are negative on the far side (a mild upward pull there). Accepted only if no
    /// weight is below −0.5 (the node at most about half a particle beyond the edge
    /// row); otherwise false and the caller falls back to positive weights with full
    /// couples — which, applied to edge particles, fed energy into the moving-patch
    /// runs (a constant couple on a particle that turns keeps doing work).
    fn mls(&mut self, first: usize, r: &Vector3<f64>, centres: &[Vector3<f64>]) -> bool {
        let mut a = nalgebra::Matrix3::<f64>::zeros();
        let mut scale = 0.0f64;
        for (&p, &w) in self.particle[first..].iter().zip(&self.weight[first..]) {
            let c = centres[p as usize];
            let b = nalgebra::Vector3::new(1.0, c.x - r.x, c.y - r.y);
            a += b * b.transpose() * w;
            scale = scale.max((c.x - r.x).abs()).max((c.y - r.y).abs());
        }
        let s = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(
            1.0,
            1.0 / scale.max(1e-300),
            1.0 / scale.max(1e-300),
        ));
        let scaled = s * a * s;
        let eig = scaled.symmetric_eigenvalues();
        let (lo, hi) = (eig.min(), eig.max());
        if lo.is_nan() || lo <= 1e-3 * hi {
            return false;
        }
        let Some(inv) = scaled.try_inverse() else {
            return false;
        };
        let row = (s * inv * s).row(0).into_owned();
        let shape = |p: u32, w: f64| {
            let c = centres[p as usize];
            w * (row[0] + row[1] * (c.x - r.x) + row[2] * (c.y - r.y))
        };
        if self.particle[first..]
            .iter()
            .zip(&self.weight[first..])
            .any(|(&p, &w)| shape(p, w).is_nan() || shape(p, w) < -MLS_FLOOR)
        {
            return false;
        }
        for i in first..self.particle.len() {
            self.weight[i] = shape(self.particle[i], self.weight[i]);
        }
        true
    }

    fn bin(&mut self, centres: &[Vector3<f64>], surface: &[u32], h: f64) -> SurfaceBins {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for &p in surface {
            let c = centres[p as usize];
            lo = [lo[0].min(c.x), lo[1].min(c.y)];
            hi = [hi[0].max(c.x), hi[1].max(c.y)];
        }
        let count = [
            (((hi[0] - lo[0]) / h).floor() as usize + 1).min(4096),
            (((hi[1] - lo[1]) / h).floor() as usize + 1).min(4096),
        ];
        let size = h
            .max((hi[0] - lo[0]) / count[0] as f64)
            .max((hi[1] - lo[1]) / count[1] as f64);
        let bins = SurfaceBins {
            origin: lo,
            size,
            count,
        };
        self.bins.resize_with(count[0] * count[1], Vec::new);
        self.bins.truncate(count[0] * count[1]);
        for b in &mut self.bins {
            b.clear();
        }
        for &p in surface {
            let c = centres[p as usize];
            let (ix, iy) = bins.locate(c.x, c.y);
            self.bins[ix * count[1] + iy].push(p);
        }
        bins
    }

    /// Share of the nodes with linear-precision (max-ent) weights; the rest use positive
    /// kernel weights with full couples.
    pub fn linear_share(&self) -> f64 {
        if self.linear.is_empty() {
            return 0.0;
        }
        self.linear.iter().filter(|&&l| l).count() as f64 / self.linear.len() as f64
    }

    /// Total moment of `node_forces` that [`SurfaceMap::apply_forces`] does not pass on
    /// (zero with `full_couples` or when every loaded node has linear-precise weights):
    /// Σ over the other nodes of the horizontal lever (r_n − c_i) × w_i F [N·m].
    pub fn moment_defect(
        &self,
        node_forces: &[Vector3<f64>],
        centres: &[Vector3<f64>],
    ) -> Vector3<f64> {
        if self.full_couples {
            return Vector3::zeros();
        }
        let mut m = Vector3::zeros();
        for (n, f) in node_forces.iter().enumerate() {
            if self.linear[n] || *f == Vector3::zeros() {
                continue;
            }
            let r = self.nodes[n];
            for (p, w) in self.entries(n) {
                let c = centres[p as usize];
                m += Vector3::new(r.x - c.x, r.y - c.y, 0.0).cross(&(f * w));
            }
        }
        m
    }

    /// Nodes (of those with a force) without linear-precise weights: their force is
    /// shared by positive kernel weights (see `full_couples`).
    pub fn couple_nodes(&self, node_forces: &[Vector3<f64>]) -> usize {
        (0..self.linear.len())
            .filter(|&n| !self.linear[n] && node_forces[n] != Vector3::zeros())
            .count()
    }

    /// Number of nodes.
    pub fn nodes(&self) -> usize {
        self.nodes.len()
    }

    /// (particle, weight) entries of node n.
    pub fn entries(&self, n: usize) -> impl Iterator<Item = (u32, f64)> + '_ {
        let (a, b) = (self.start[n] as usize, self.start[n + 1] as usize);
        self.particle[a..b]
            .iter()
            .copied()
            .zip(self.weight[a..b].iter().copied())
    }

    /// Adds the node forces to the particles' external forces and couples.
    pub fn apply_forces(
        &self,
        node_forces: &[Vector3<f64>],
        centres: &[Vector3<f64>],
        force: &mut [Vector3<f64>],
        torque: &mut [Vector3<f64>],
    ) {
        for (n, f) in node_forces.iter().enumerate() {
            if *f == Vector3::zeros() {
                continue;
            }
            let r = self.nodes[n];
            let linear = self.linear[n];
            for (p, w) in self.entries(n) {
                let p = p as usize;
                let fp = f * w;
                force[p] += fp;
                let lever = if linear || !self.full_couples {
                    Vector3::new(0.0, 0.0, r.z - centres[p].z)
                } else {
                    r - centres[p]
                };
                torque[p] += lever.cross(&fp);
            }
        }
    }

    /// Consistent interpolation of particle displacements and rotations to the nodes
    /// (the transpose of [`SurfaceMap::apply_forces`], same levers).
    pub fn interpolate(
        &self,
        centres: &[Vector3<f64>],
        displacement: &[Vector3<f64>],
        rotation: &[Vector3<f64>],
        out: &mut [Vector3<f64>],
    ) {
        for (n, o) in out.iter_mut().enumerate() {
            let r = self.nodes[n];
            *o = Vector3::zeros();
            let linear = self.linear[n];
            for (p, w) in self.entries(n) {
                let p = p as usize;
                let lever = if linear || !self.full_couples {
                    Vector3::new(0.0, 0.0, r.z - centres[p].z)
                } else {
                    r - centres[p]
                };
                *o += (displacement[p] + rotation[p].cross(&lever)) * w;
            }
        }
    }
}

impl SurfaceBins {
    fn locate(&self, x: f64, y: f64) -> (usize, usize) {
        let ix = ((x - self.origin[0]) / self.size)
            .floor()
            .clamp(0.0, (self.count[0] - 1) as f64) as usize;
        let iy = ((y - self.origin[1]) / self.size)
            .floor()
            .clamp(0.0, (self.count[1] - 1) as f64) as usize;
        (ix, iy)
    }
}

/// Surface particles: those whose top z + R lies within `depth` of the highest top in
/// their horizontal neighbourhood (bins of size `bin`) — the particles a tire can touch.
pub fn surface_particles(
    centres: &[Vector3<f64>],
    radii: &[f64],
    bin: f64,
    depth: f64,
) -> Vec<u32> {
    if centres.is_empty() {
        return Vec::new();
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for c in centres {
        lo = [lo[0].min(c.x), lo[1].min(c.y)];
        hi = [hi[0].max(c.x), hi[1].max(c.y)];
    }
    let nx = ((hi[0] - lo[0]) / bin).floor() as usize + 1;
    let ny = ((hi[1] - lo[1]) / bin).floor() as usize + 1;
    let index = |c: &Vector3<f64>| {
        let ix = (((c.x - lo[0]) / bin).floor() as usize).min(nx - 1);
        let iy = (((c.y - lo[1]) / bin).floor() as usize).min(ny - 1);
        ix * ny + iy
    };
    let mut top = vec![f64::NEG_INFINITY; nx * ny];
    for (c, r) in centres.iter().zip(radii) {
        let k = index(c);
        top[k] = top[k].max(c.z + r);
    }
    // The neighbourhood maximum (3 × 3 bins) so that a small particle beside a big
    // one is not counted as exposed.
    let mut neigh = top.clone();
    for ix in 0..nx {
        for iy in 0..ny {
            let mut m = f64::NEG_INFINITY;
            for jx in ix.saturating_sub(1)..(ix + 2).min(nx) {
                for jy in iy.saturating_sub(1)..(iy + 2).min(ny) {
                    m = m.max(top[jx * ny + jy]);
                }
            }
            neigh[ix * ny + iy] = m;
        }
    }
    centres
        .iter()
        .zip(radii)
        .enumerate()
        .filter(|(_, (c, r))| c.z + *r >= neigh[index(c)] - depth)
        .map(|(i, _)| i as u32)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tiny deterministic generator for the random fields of these tests.
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn random_surface(rng: &mut Lcg, n: usize) -> (Vec<Vector3<f64>>, Vec<f64>) {
        let mut c = Vec::new();
        let mut r = Vec::new();
        for _ in 0..n {
            let radius = 0.001 + 0.004 * rng.next();
            c.push(Vector3::new(
                0.3 * rng.next(),
                0.3 * rng.next(),
                -radius - 0.002 * rng.next(),
            ));
            r.push(radius);
        }
        (c, r)
    }

    fn grid(x_w: f64, nx: usize, ny: usize, d: f64) -> Vec<Vector3<f64>> {
        let mut v = Vec::new();
        for iy in 0..ny {
            for ix in 0..nx {
                let x = x_w + (ix as f64 - (nx as f64 - 1.0) / 2.0) * d;
                let y = 0.15 + (iy as f64 - (ny as f64 - 1.0) / 2.0) * d;
                v.push(Vector3::new(x, y, 0.0));
            }
        }
        v
    }

    #[test]
    fn random_fields_conserve_total_force_and_moment_to_round_off() {
        let mut rng = Lcg(7);
        for trial in 0..20 {
            let (centres, radii) = random_surface(&mut rng, 5000);
            let surface = surface_particles(&centres, &radii, 0.01, 0.004);
            let nodes = grid(0.05 + 0.2 * rng.next(), 41, 21, 0.005);
            let forces: Vec<Vector3<f64>> = nodes
                .iter()
                .map(|_| Vector3::new(rng.next() - 0.5, rng.next() - 0.5, -3.0 * rng.next()) * 10.0)
                .collect();
            let mut map = SurfaceMap {
                full_couples: true,
                ..SurfaceMap::default()
            };
            map.build(&nodes, &centres, &surface, 0.012);
            let mut f = vec![Vector3::zeros(); centres.len()];
            let mut t = vec![Vector3::zeros(); centres.len()];
            map.apply_forces(&forces, &centres, &mut f, &mut t);
            // Without full couples the moment misses exactly the reported defect.
            let mut lean = map.clone();
            lean.full_couples = false;
            let mut t_lean = vec![Vector3::zeros(); centres.len()];
            let mut f_lean = vec![Vector3::zeros(); centres.len()];
            lean.apply_forces(&forces, &centres, &mut f_lean, &mut t_lean);
            assert_eq!(f, f_lean);
            let m_lean: Vector3<f64> = centres
                .iter()
                .zip(&f_lean)
                .map(|(c, f)| c.cross(f))
                .sum::<Vector3<f64>>()
                + t_lean.iter().sum::<Vector3<f64>>();
            let f_grid: Vector3<f64> = forces.iter().sum();
            let m_grid: Vector3<f64> = nodes.iter().zip(&forces).map(|(r, f)| r.cross(f)).sum();
            let f_part: Vector3<f64> = f.iter().sum();
            let m_part: Vector3<f64> = centres
                .iter()
                .zip(&f)
                .map(|(c, f)| c.cross(f))
                .sum::<Vector3<f64>>()
                + t.iter().sum::<Vector3<f64>>();
            let scale = forces.iter().map(|f| f.norm()).sum::<f64>();
            assert!(
                (f_grid - f_part).norm() <= 1e-13 * scale,
                "trial {trial}: force"
            );
            assert!(
                (m_grid - m_part).norm() <= 1e-13 * scale,
                "trial {trial}: moment"
            );
            let defect = lean.moment_defect(&forces, &centres);
            assert!(
                (m_grid - m_lean - defect).norm() <= 1e-13 * scale,
                "trial {trial}: moment defect {defect:?} vs {:?}",
                m_grid - m_lean
            );
            // Every node gave its force to surface particles only, and (MLS) the
            // weights reproduce the node's horizontal position.
            let mut linear = 0;
            for (n, node) in nodes.iter().enumerate() {
                let s: f64 = map.entries(n).map(|(_, w)| w).sum();
                assert!((s - 1.0).abs() < 1e-12);
                assert!(map.entries(n).all(|(p, _)| surface.contains(&p)));
                if map.linear[n] {
                    linear += 1;
                    let xy: Vector3<f64> =
                        map.entries(n).map(|(p, w)| centres[p as usize] * w).sum();
                    assert!((xy.x - node.x).abs() < 1e-12 && (xy.y - node.y).abs() < 1e-12);
                }
            }
            assert!(
                linear * 2 > map.nodes(),
                "{linear} of {} nodes have linear-precision weights",
                map.nodes()
            );
        }
    }

    #[test]
    fn repeated_node_points_get_the_weights_of_a_fresh_build() {
        // Clamped rows repeat one point; the build copies the previous node's entries.
        // They must be exactly what the point gets when it stands alone.
        let mut rng = Lcg(11);
        let (centres, radii) = random_surface(&mut rng, 5000);
        let surface = surface_particles(&centres, &radii, 0.01, 0.004);
        let mut nodes = grid(0.3, 41, 21, 0.005);
        for r in nodes.iter_mut() {
            r.x = r.x.clamp(0.0, 0.3);
        }
        let mut map = SurfaceMap::default();
        map.build(&nodes, &centres, &surface, 0.012);
        let repeats = (1..nodes.len())
            .filter(|&n| nodes[n] == nodes[n - 1])
            .count();
        assert!(repeats > 100, "{repeats} repeated points");
        for (n, r) in nodes.iter().enumerate() {
            let mut alone = SurfaceMap::default();
            alone.build(std::slice::from_ref(r), &centres, &surface, 0.012);
            assert_eq!(
                map.entries(n).collect::<Vec<_>>(),
                alone.entries(0).collect::<Vec<_>>(),
                "node {n}"
            );
            assert_eq!(map.linear[n], alone.linear[0], "node {n}");
        }
    }

    #[test]
    fn vertical_loads_spin_no_particle_where_weights_are_linear() {
        let mut rng = Lcg(3);
        let (centres, radii) = random_surface(&mut rng, 5000);
        let surface = surface_particles(&centres, &radii, 0.01, 0.004);
        let nodes = grid(0.15, 21, 21, 0.005);
        let mut map = SurfaceMap::default();
        map.build(&nodes, &centres, &surface, 0.012);
        let forces = vec![Vector3::new(0.0, 0.0, -5.0); nodes.len()];
        let mut f = vec![Vector3::zeros(); centres.len()];
        let mut t = vec![Vector3::zeros(); centres.len()];
        map.apply_forces(&forces, &centres, &mut f, &mut t);
        // By default no node applies a horizontal lever: vertical loads spin nothing.
        assert!(t.iter().all(|t| *t == Vector3::zeros()));
        // With full couples, nodes with linear weights give no couple; the others (few) do.
        map.full_couples = true;
        t.iter_mut().for_each(|t| *t = Vector3::zeros());
        map.apply_forces(&forces, &centres, &mut f, &mut t);
        let linear = (0..map.nodes()).filter(|&n| map.linear[n]).count();
        assert!(
            linear * 10 > map.nodes() * 9,
            "{linear} of {} nodes linear",
            map.nodes()
        );
        // Against the kernel-only transfer (every node with full couples).
        let spun: f64 = t.iter().map(|t| t.norm()).sum();
        let mut kernel_only = map.clone();
        kernel_only.linear.iter_mut().for_each(|l| *l = false);
        let mut t_kernel = vec![Vector3::zeros(); centres.len()];
        kernel_only.apply_forces(&forces, &centres, &mut f, &mut t_kernel);
        let spun_kernel: f64 = t_kernel.iter().map(|t| t.norm()).sum();
        assert!(
            spun < 0.1 * spun_kernel,
            "couples {spun} vs {spun_kernel} without linear precision"
        );
    }

    #[test]
    fn a_node_over_a_gap_still_delivers_its_force() {
        let centres = vec![
            Vector3::new(0.0, 0.0, -0.002),
            Vector3::new(0.1, 0.0, -0.002),
        ];
        let surface = vec![0, 1];
        let nodes = vec![Vector3::new(0.05, 0.0, 0.0), Vector3::new(0.08, 0.0, 0.0)];
        let mut map = SurfaceMap::default();
        map.build(&nodes, &centres, &surface, 0.004);
        let forces = vec![
            Vector3::new(0.0, 0.0, -100.0),
            Vector3::new(1.0, 0.0, -50.0),
        ];
        let mut f = vec![Vector3::zeros(); 2];
        let mut t = vec![Vector3::zeros(); 2];
        map.apply_forces(&forces, &centres, &mut f, &mut t);
        assert_eq!(f[0] + f[1], forces[0] + forces[1]);
        assert_eq!(
            f[1], forces[1],
            "the node at x = 0.08 goes to the particle at 0.1"
        );
    }

    #[test]
    fn interpolation_is_the_transpose_of_the_force_map() {
        let mut rng = Lcg(11);
        let (centres, radii) = random_surface(&mut rng, 500);
        let surface = surface_particles(&centres, &radii, 0.01, 0.004);
        let nodes = grid(0.15, 31, 31, 0.006);
        let mut map = SurfaceMap::default();
        map.build(&nodes, &centres, &surface, 0.006);
        let forces: Vec<Vector3<f64>> = nodes
            .iter()
            .map(|_| Vector3::new(rng.next(), rng.next(), -rng.next()))
            .collect();
        let u: Vec<Vector3<f64>> = centres
            .iter()
            .map(|_| Vector3::new(rng.next(), rng.next(), rng.next()) * 1e-4)
            .collect();
        let th: Vec<Vector3<f64>> = centres
            .iter()
            .map(|_| Vector3::new(rng.next(), rng.next(), rng.next()) * 1e-3)
            .collect();
        let mut f = vec![Vector3::zeros(); centres.len()];
        let mut t = vec![Vector3::zeros(); centres.len()];
        map.apply_forces(&forces, &centres, &mut f, &mut t);
        let mut un = vec![Vector3::zeros(); nodes.len()];
        map.interpolate(&centres, &u, &th, &mut un);
        let work_nodes: f64 = forces.iter().zip(&un).map(|(f, u)| f.dot(u)).sum();
        let work_particles: f64 = f.iter().zip(&u).map(|(f, u)| f.dot(u)).sum::<f64>()
            + t.iter().zip(&th).map(|(t, r)| t.dot(r)).sum::<f64>();
        assert!((work_nodes - work_particles).abs() <= 1e-12 * work_nodes.abs());
        // A rigid translation is reproduced exactly at every node.
        let shift = Vector3::new(1e-4, -2e-4, -3e-4);
        let ut = vec![shift; centres.len()];
        let zero = vec![Vector3::zeros(); centres.len()];
        map.interpolate(&centres, &ut, &zero, &mut un);
        assert!(un.iter().all(|v| (v - shift).norm() < 1e-12 * shift.norm()));
    }
}
