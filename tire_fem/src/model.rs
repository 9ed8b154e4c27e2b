//! Mesh and assembled linear operators of the belt: stiffness K, mass M, damping C
//! (all in one envelope pattern built once), plus the tread sample points.
//!
//! # Kinematics
//! The belt is a cylinder of radius R_b = R0 − h_t and width b, discretised by
//! N_c × N_w nodes (station `i` at material angle φᵢ = 2πi/N_c, row `j` at lateral
//! position yⱼ). Each node carries three Cartesian displacement components
//! u = (u_x, u_y, u_z) in the **rim frame**, which rotates with the rim angle θ.
//! Reference position Xᵢⱼ = R_b e_r(φᵢ) + yⱼ e_y with
//! e_r(φ) = (−sin φ, 0, −cos φ), e_t(φ) = (−cos φ, 0, sin φ): φ = 0 points down, φ
//! grows in the direction of forward rotation. The spatial position of a node is
//! x = x_hub + Q(θ)(X + u), Q the rotation about +y.
//!
//! # Strain measures (small strain, exactly invariant under rigid translation)
//! With chord length L = 2R_b sin(Δφ/2), chord direction t, arc Δs = R_bΔφ:
//! - circumferential membrane, per segment: ε = Δu·t / L, energy ½ E_θh bⱼ L ε²;
//! - circumferential bending, per node (Love ring curvature change
//!   κ = (v′ − w″)/R²): κᵢ = −nᵢ·(u_{i+1} − 2uᵢ + u_{i−1})/Δs² − (ε_{i−½} + ε_{i+½})/(2R_b),
//!   energy ½ D_θ bⱼ Δs κ²;
//! - lateral membrane ε_y = Δu_y/Δy, lateral bending κ_y = n·Δ²_y u/Δy²,
//!   in-plane shear γ (cell centre), twist κ_θy = n·(Δ_sΔ_y u)/(LΔy);
//! - inflation: hoop tension T = p bⱼ R_b cos(Δφ/2) (balances the pressure on the
//!   reference polygon exactly) with geometric stiffness (T/L)(I − t tᵀ) on Δu, plus
//!   the follower-pressure load stiffness of each segment, K_ab = −½ p bⱼ J,
//!   K_ba = +½ p bⱼ J with J(x, z) = (−z, x). In the continuum limit the pair gives the
//!   classical ring term ½ p b ∫ (w′² − w²) dφ (the (n² − 1) pressure stiffening).
//! - foundations (sidewall + air) per metre of circumference, split over the width:
//!   k_r e_r e_rᵀ + k_t e_t e_tᵀ + k_y e_y e_yᵀ with k_r = k_r0 + λ_r p,
//!   k_t = k_t0 + λ_t p; viscous dampers c_r, c_t, c_y alike.
//!
//! Mass is lumped, mᵢⱼ = ρh Δs bⱼ. The last DOF is the rim rotation θ; it couples to
//! the belt through the mass matrix, M_{u,θ} = m (e_y × X) and
//! M_θθ = I_rim + Σ m |e_y × X|², so free rolling (torque balance) is implicit.

use crate::envelope::Envelope;
use crate::params::Params;

/// Something that accepts symmetric matrix entries (the envelope or a pattern builder).
pub(crate) trait Sink {
    /// Adds `v` at (i, j) (which also stands for (j, i)).
    fn put(&mut self, i: usize, j: usize, v: f64);
}

impl Sink for Envelope {
    #[inline]
    fn put(&mut self, i: usize, j: usize, v: f64) {
        self.add(i, j, v);
    }
}

/// Records `first[row]`.
struct PatternBuilder {
    first: Vec<usize>,
}

impl Sink for PatternBuilder {
    fn put(&mut self, i: usize, j: usize, _v: f64) {
        let (r, c) = if i >= j { (i, j) } else { (j, i) };
        if c < self.first[r] {
            self.first[r] = c;
        }
    }
}

/// K += s·g gᵀ for a gradient with distinct DOFs.
fn rank1<S: Sink>(k: &mut S, s: f64, g: &[(usize, f64)]) {
    for p in 0..g.len() {
        let (dp, gp) = g[p];
        k.put(dp, dp, s * gp * gp);
        for &(dq, gq) in &g[p + 1..] {
            k.put(dp, dq, s * gp * gq);
        }
    }
}

/// Adds a 3×3 block B at node pair (a, b), a ≠ b (the (b, a) block is Bᵀ implicitly).
fn block_off<S: Sink>(k: &mut S, a: usize, b: usize, m: &[[f64; 3]; 3]) {
    for (r, row) in m.iter().enumerate() {
        for (c, &v) in row.iter().enumerate() {
            if v != 0.0 {
                k.put(3 * a + r, 3 * b + c, v);
            }
        }
    }
}

/// Adds a symmetric 3×3 block D on node a's diagonal.
fn block_diag<S: Sink>(k: &mut S, a: usize, m: &[[f64; 3]; 3]) {
    for r in 0..3 {
        for c in 0..=r {
            if m[r][c] != 0.0 {
                k.put(3 * a + r, 3 * a + c, m[r][c]);
            }
        }
    }
}

fn outer(a: [f64; 3], b: [f64; 3], s: f64) -> [[f64; 3]; 3] {
    let mut m = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            m[r][c] = s * a[r] * b[c];
        }
    }
    m
}

/// e_r(φ) in the rim frame.
#[inline]
pub fn e_r(phi: f64) -> [f64; 3] {
    [-phi.sin(), 0.0, -phi.cos()]
}

/// e_t(φ) in the rim frame (direction of increasing φ, forward rotation).
#[inline]
pub fn e_t(phi: f64) -> [f64; 3] {
    [-phi.cos(), 0.0, phi.sin()]
}

/// One brush element of the tread (a sample point on a rib).
#[derive(Debug, Clone)]
pub struct TreadPoint {
    /// Belt nodes carrying the point (4 stations × 2 rows, Catmull–Rom along the
    /// circumference × linear across the width).
    pub nodes: [u32; 8],
    /// Interpolation weights of `nodes` (sum to 1).
    pub weights: [f64; 8],
    /// Material angle of the point φ_k [rad].
    pub phi: f64,
    /// Lateral position of the column y [m].
    pub y: f64,
    /// Reference position of the undeformed tip in the rim frame [m].
    pub tip_ref: [f64; 3],
    /// Tread axis (tilted crown normal) in the rim frame.
    pub normal: [f64; 3],
    /// Contact area represented by the point [m²].
    pub area: f64,
    /// Element index (station of the segment start).
    pub station: u32,
    /// Weights of ∂/∂s along the belt for `nodes` [1/m] (Catmull–Rom derivative):
    /// the belt-surface rotation is ψ = Σ dweights_q (e_r(φ)·u_q).
    pub dweights: [f64; 8],
    /// Tread thickness along the tread axis h [m].
    pub depth: f64,
    /// In-plane tangent e_t(φ) in the rim frame.
    pub tangent: [f64; 3],
}

/// The fields of a [`TreadPoint`] the contact search reads for every point of the
/// window, packed together (88 instead of 268 bytes: the search streams through
/// ≈ 700 of them per pass, and the interpolation weights are not needed there).
#[derive(Debug, Clone, Copy)]
pub struct TreadHot {
    /// [`TreadPoint::tip_ref`].
    pub tip_ref: [f64; 3],
    /// [`TreadPoint::normal`].
    pub normal: [f64; 3],
    /// [`TreadPoint::tangent`].
    pub tangent: [f64; 3],
    /// [`TreadPoint::area`].
    pub area: f64,
    /// [`TreadPoint::depth`].
    pub depth: f64,
}

/// Mesh, operators and tread geometry.
#[derive(Debug, Clone)]
pub struct Model {
    /// Stations around the circumference.
    pub nc: usize,
    /// Rows across the width.
    pub nw: usize,
    /// Total DOFs (3 per node + rim rotation).
    pub ndof: usize,
    /// Index of the rim-rotation DOF.
    pub rim_dof: usize,
    /// Angular pitch Δφ [rad].
    pub dphi: f64,
    /// Belt radius [m].
    pub rb: f64,
    /// Lateral node positions [m].
    pub y: Vec<f64>,
    /// Tributary width per row [m].
    pub bw: Vec<f64>,
    /// Reference positions of nodes (rim frame).
    pub xref: Vec<[f64; 3]>,
    /// Lumped node masses [kg].
    pub mass: Vec<f64>,
    /// Foundation stiffness per node: (k_r, k_t, k_y) [N/m].
    pub kfound: Vec<[f64; 3]>,
    /// Foundation damping per node: (c_r, c_t, c_y) [N·s/m].
    pub cfound: Vec<[f64; 3]>,
    /// Stiffness (rim row zero).
    pub k: Envelope,
    /// Mass (lumped + rim coupling).
    pub m: Envelope,
    /// Damping.
    pub c: Envelope,
    /// Tread points, index k = (station·tread_sub + sub)·n_cols + col.
    pub tread: Vec<TreadPoint>,
    /// The contact-search fields of `tread`, same order.
    pub tread_hot: Vec<TreadHot>,
    /// Tread columns across the width.
    pub n_cols: usize,
    /// Tread points per element along the circumference.
    pub n_sub: usize,
    /// Per tread column: the lower belt row j₀ of its two rows and the lateral
    /// weight τ (row j₀ gets 1 − τ, row j₀ + 1 gets τ).
    pub col_rows: Vec<(usize, f64)>,
    /// Per tread sample along an element: the Catmull–Rom weights of the stations
    /// (i−1, i, i+1, i+2) and those of ∂/∂s (derivative weights divided by Δs) [1/m].
    /// A tread point's `weights` / `dweights` are these times the lateral weights.
    pub sub_weights: Vec<([f64; 4], [f64; 4])>,
    /// Total belt mass [kg].
    pub belt_mass: f64,
    /// Damping 3×3 block per node, stored as (xx, xz, zz, yy) in the rim frame.
    pub cblock: Vec<[f64; 4]>,
    /// Foundation stiffness 3×3 block per node (row-major, rim frame).
    pub kblock: Vec<[[f64; 3]; 3]>,
    /// Mass-matrix column of the rim DOF (belt part) m (e_y × X).
    pub m_rim: Vec<f64>,
    /// M_θθ = I_rim + Σ m |e_y × X|² [kg·m²].
    pub m_thth: f64,
}

impl Model {
    /// Node index of station i (wrapped) and row j.
    #[inline]
    pub fn node(&self, i: isize, j: usize) -> usize {
        let nc = self.nc as isize;
        (i.rem_euclid(nc) as usize) * self.nw + j
    }

    /// Builds the mesh and assembles K, M, C for validated parameters.
    pub fn new(p: &Params) -> Self {
        let nc = p.n_circ;
        let nw = p.n_lat;
        let n_nodes = nc * nw;
        let ndof = 3 * n_nodes + 1;
        let dphi = std::f64::consts::TAU / nc as f64;
        let rb = p.belt_radius();
        let tw = p.tread_width;
        let dy = tw / (nw as f64 - 1.0);
        let y: Vec<f64> = (0..nw).map(|j| -0.5 * tw + j as f64 * dy).collect();
        let bw: Vec<f64> = (0..nw)
            .map(|j| if j == 0 || j == nw - 1 { 0.5 * dy } else { dy })
            .collect();
        let mut xref = Vec::with_capacity(n_nodes);
        for i in 0..nc {
            let er = e_r(i as f64 * dphi);
            for &yj in &y {
                xref.push([rb * er[0], yj, rb * er[2]]);
            }
        }
        let ds = rb * dphi;
        let mut mass = vec![0.0; n_nodes];
        let mut kfound = vec![[0.0; 3]; n_nodes];
        let mut cfound = vec![[0.0; 3]; n_nodes];
        let mut belt_mass = 0.0;
        for i in 0..nc {
            for j in 0..nw {
                let a = i * nw + j;
                let frac = bw[j] / tw;
                mass[a] = p.belt_areal_mass * ds * bw[j];
                belt_mass += mass[a];
                kfound[a] = [
                    p.kr() * ds * frac,
                    p.kt() * ds * frac,
                    p.found_lateral * ds * frac,
                ];
                cfound[a] = [
                    p.damp_radial * ds * frac,
                    p.damp_tangential * ds * frac,
                    p.damp_lateral * ds * frac,
                ];
            }
        }
        let mut model = Self {
            nc,
            nw,
            ndof,
            rim_dof: ndof - 1,
            dphi,
            rb,
            y,
            bw,
            xref,
            mass,
            kfound,
            cfound,
            k: Envelope::new(vec![0; 1]),
            m: Envelope::new(vec![0; 1]),
            c: Envelope::new(vec![0; 1]),
            tread: Vec::new(),
            tread_hot: Vec::new(),
            col_rows: Vec::new(),
            sub_weights: Vec::new(),
            n_cols: 0,
            n_sub: p.tread_sub,
            belt_mass,
            cblock: Vec::new(),
            kblock: Vec::new(),
            m_rim: Vec::new(),
            m_thth: 0.0,
        };
        // pattern (once)
        let mut pb = PatternBuilder {
            first: (0..ndof).collect(),
        };
        model.assemble_stiffness(p, &mut pb);
        model.assemble_mass(p, &mut pb);
        model.tread_pattern(&mut pb);
        let first = pb.first;
        let mut k = Envelope::new(first.clone());
        let mut m = Envelope::new(first.clone());
        let mut c = Envelope::new(first);
        model.assemble_stiffness(p, &mut k);
        model.assemble_mass(p, &mut m);
        model.assemble_damping(&mut c);
        model.m_rim = (0..ndof)
            .map(|i| {
                if i + 1 == ndof {
                    0.0
                } else {
                    m.get(i, ndof - 1)
                }
            })
            .collect();
        model.m_thth = m.get(ndof - 1, ndof - 1);
        model.cblock = (0..n_nodes)
            .map(|a| {
                let b = 3 * a;
                [
                    c.get(b, b),
                    c.get(b, b + 2),
                    c.get(b + 2, b + 2),
                    c.get(b + 1, b + 1),
                ]
            })
            .collect();
        model.kblock = (0..n_nodes)
            .map(|a| {
                let i = a / nw;
                let j = a % nw;
                let na = e_r(i as f64 * dphi);
                let et = e_t(i as f64 * dphi);
                let kf = model.kfound[a];
                let chi = -p.found_lateral_coupling * model.y[j] / (0.5 * tw);
                let mut f = [[0.0; 3]; 3];
                for r in 0..3 {
                    for q in 0..3 {
                        f[r][q] = kf[0] * na[r] * na[q]
                            + kf[1] * et[r] * et[q]
                            + kf[2] * chi * chi * na[r] * na[q];
                    }
                }
                f[1][1] += kf[2];
                for r in [0usize, 2] {
                    f[1][r] -= kf[2] * chi * na[r];
                    f[r][1] -= kf[2] * chi * na[r];
                }
                f
            })
            .collect();
        model.k = k;
        model.m = m;
        model.c = c;
        model.build_tread(p);
        model
    }

    /// y = M x using the lumped structure (O(N), no envelope sweep).
    pub fn mass_mul(&self, x: &[f64], y: &mut [f64]) {
        let rim = self.rim_dof;
        let xr = x[rim];
        let mut yr = self.m_thth * xr;
        for (((yc, xc), mr), &m) in y[..rim]
            .chunks_exact_mut(3)
            .zip(x[..rim].chunks_exact(3))
            .zip(self.m_rim[..rim].chunks_exact(3))
            .zip(&self.mass)
        {
            for c in 0..3 {
                yc[c] = m * xc[c] + mr[c] * xr;
                yr += mr[c] * xc[c];
            }
        }
        y[rim] = yr;
    }

    /// y = C x using the per-node damping blocks (O(N)).
    pub fn damping_mul(&self, x: &[f64], y: &mut [f64]) {
        let rim = self.rim_dof;
        for ((yc, xc), b) in y[..rim]
            .chunks_exact_mut(3)
            .zip(x[..rim].chunks_exact(3))
            .zip(&self.cblock)
        {
            yc[0] = b[0] * xc[0] + b[1] * xc[2];
            yc[1] = b[3] * xc[1];
            yc[2] = b[1] * xc[0] + b[2] * xc[2];
        }
        y[rim] = 0.0;
    }

    fn assemble_stiffness<S: Sink>(&self, p: &Params, s: &mut S) {
        let nc = self.nc as isize;
        let nw = self.nw;
        let rb = self.rb;
        let dphi = self.dphi;
        let ds = rb * dphi;
        let l = 2.0 * rb * (0.5 * dphi).sin();
        let dy = p.tread_width / (nw as f64 - 1.0);
        let ey = [0.0, 1.0, 0.0];
        for i in 0..nc {
            let phi = i as f64 * dphi;
            let phim = (i as f64 + 0.5) * dphi;
            let n_a = e_r(phi);
            // chord directions of segments (i, i+1) and (i-1, i)
            let t_ab = e_t(phim);
            let t_ca = e_t(phim - dphi);
            for j in 0..nw {
                let bj = self.bw[j];
                let a = self.node(i, j);
                let b = self.node(i + 1, j);
                let c = self.node(i - 1, j);
                // 1. circumferential membrane
                let kmem = p.belt_membrane_circ * bj / l;
                let g = [
                    (3 * b, t_ab[0]),
                    (3 * b + 2, t_ab[2]),
                    (3 * a, -t_ab[0]),
                    (3 * a + 2, -t_ab[2]),
                ];
                rank1(s, kmem, &g);
                // 7. geometric stiffness of the hoop tension
                let tension = p.pressure * bj * rb * (0.5 * dphi).cos();
                let mut gmat = [[0.0; 3]; 3];
                for r in 0..3 {
                    for q in 0..3 {
                        let id = if r == q { 1.0 } else { 0.0 };
                        gmat[r][q] = tension / l * (id - t_ab[r] * t_ab[q]);
                    }
                }
                block_diag(s, a, &gmat);
                block_diag(s, b, &gmat);
                let neg: [[f64; 3]; 3] =
                    std::array::from_fn(|r| std::array::from_fn(|q| -gmat[r][q]));
                block_off(s, a, b, &neg);
                // 8. follower pressure load stiffness: K_ab = -½ p b J
                let hp = 0.5 * p.pressure * bj;
                let jm = [[0.0, 0.0, hp], [0.0, 0.0, 0.0], [-hp, 0.0, 0.0]];
                block_off(s, a, b, &jm);
                // 2. circumferential bending (Love curvature change)
                let kb = p.belt_bending_circ * bj * ds;
                let inv_ds2 = 1.0 / (ds * ds);
                let m_c = 1.0 / (2.0 * rb * l);
                let mut g = Vec::with_capacity(6);
                for comp in [0usize, 2] {
                    let gb = -n_a[comp] * inv_ds2 - m_c * t_ab[comp];
                    let ga = 2.0 * n_a[comp] * inv_ds2 + m_c * t_ab[comp] - m_c * t_ca[comp];
                    let gc = -n_a[comp] * inv_ds2 + m_c * t_ca[comp];
                    g.push((3 * b + comp, gb));
                    g.push((3 * a + comp, ga));
                    g.push((3 * c + comp, gc));
                }
                rank1(s, kb, &g);
                // 9. foundation
                let kf = self.kfound[a];
                let et = e_t(phi);
                let mut f = outer(n_a, n_a, kf[0]);
                let ft = outer(et, et, kf[1]);
                for r in 0..3 {
                    for q in 0..3 {
                        f[r][q] += ft[r][q];
                    }
                }
                f[1][1] += kf[2];
                // lateral–radial coupling: ½ k_y (u_y − χ n·u)², χ = ν_s y/(b/2)
                let chi = -p.found_lateral_coupling * self.y[j] / (0.5 * p.tread_width);
                for r in [0usize, 2] {
                    f[1][r] -= kf[2] * chi * n_a[r];
                    f[r][1] -= kf[2] * chi * n_a[r];
                    for q in [0usize, 2] {
                        f[r][q] += kf[2] * chi * chi * n_a[r] * n_a[q];
                    }
                }
                block_diag(s, a, &f);
                if j + 1 < nw {
                    let d = self.node(i, j + 1);
                    let e = self.node(i + 1, j + 1);
                    // 3. lateral membrane
                    let klm = p.belt_membrane_lat * ds * dy;
                    rank1(s, klm, &[(3 * d + 1, 1.0 / dy), (3 * a + 1, -1.0 / dy)]);
                    // 5. in-plane shear at the cell centre
                    let ksh = p.belt_shear * l * dy;
                    let h1 = 0.5 / dy;
                    let h2 = 0.5 / l;
                    let g = [
                        (3 * d, h1 * t_ab[0]),
                        (3 * d + 2, h1 * t_ab[2]),
                        (3 * a, -h1 * t_ab[0]),
                        (3 * a + 2, -h1 * t_ab[2]),
                        (3 * e, h1 * t_ab[0]),
                        (3 * e + 2, h1 * t_ab[2]),
                        (3 * b, -h1 * t_ab[0]),
                        (3 * b + 2, -h1 * t_ab[2]),
                    ];
                    let mut gg: Vec<(usize, f64)> = g.to_vec();
                    // e_y part: [(u_b - u_a) + (u_e - u_d)]·e_y / (2L)
                    gg.push((3 * b + 1, h2 * ey[1]));
                    gg.push((3 * a + 1, -h2 * ey[1]));
                    gg.push((3 * e + 1, h2 * ey[1]));
                    gg.push((3 * d + 1, -h2 * ey[1]));
                    rank1(s, ksh, &gg);
                    // 6. twist
                    if p.belt_twist > 0.0 {
                        let kt = p.belt_twist * l * dy;
                        let nc_ = e_r(phim);
                        let sc = 1.0 / (l * dy);
                        let mut g = Vec::with_capacity(8);
                        for comp in [0usize, 2] {
                            g.push((3 * e + comp, sc * nc_[comp]));
                            g.push((3 * b + comp, -sc * nc_[comp]));
                            g.push((3 * d + comp, -sc * nc_[comp]));
                            g.push((3 * a + comp, sc * nc_[comp]));
                        }
                        rank1(s, kt, &g);
                    }
                }
                if j > 0 && j + 1 < nw {
                    // 4. lateral bending
                    let up = self.node(i, j + 1);
                    let dn = self.node(i, j - 1);
                    let kb = p.belt_bending_lat * ds * dy;
                    let sc = 1.0 / (dy * dy);
                    let mut g = Vec::with_capacity(6);
                    for comp in [0usize, 2] {
                        g.push((3 * up + comp, sc * n_a[comp]));
                        g.push((3 * a + comp, -2.0 * sc * n_a[comp]));
                        g.push((3 * dn + comp, sc * n_a[comp]));
                    }
                    rank1(s, kb, &g);
                }
            }
        }
    }

    fn assemble_mass<S: Sink>(&self, p: &Params, s: &mut S) {
        let rim = self.rim_dof;
        let mut mtt = p.rim_inertia;
        for (a, x) in self.xref.iter().enumerate() {
            let m = self.mass[a];
            for comp in 0..3 {
                s.put(3 * a + comp, 3 * a + comp, m);
            }
            // e_y × X = (X_z, 0, -X_x)
            s.put(3 * a, rim, m * x[2]);
            s.put(3 * a + 2, rim, -m * x[0]);
            mtt += m * (x[0] * x[0] + x[2] * x[2]);
        }
        s.put(rim, rim, mtt);
    }

    fn assemble_damping<S: Sink>(&self, s: &mut S) {
        for i in 0..self.nc {
            let phi = i as f64 * self.dphi;
            let er = e_r(phi);
            let et = e_t(phi);
            for j in 0..self.nw {
                let a = i * self.nw + j;
                let cf = self.cfound[a];
                let mut f = outer(er, er, cf[0]);
                let ft = outer(et, et, cf[1]);
                for r in 0..3 {
                    for q in 0..3 {
                        f[r][q] += ft[r][q];
                    }
                }
                f[1][1] += cf[2];
                block_diag(s, a, &f);
            }
        }
    }

    /// Contact tangent couplings: stations i, i+1 × rows j, j+1 (the Catmull–Rom tails
    /// at i−1 and i+2 are left out of the static tangent, see `tire.rs`).
    fn tread_pattern<S: Sink>(&self, s: &mut S) {
        let nc = self.nc as isize;
        for i in 0..nc {
            for j in 0..self.nw.saturating_sub(1) {
                let ns = [
                    self.node(i, j),
                    self.node(i + 1, j),
                    self.node(i, j + 1),
                    self.node(i + 1, j + 1),
                ];
                for &a in &ns {
                    for &b in &ns {
                        for r in 0..3 {
                            for q in 0..3 {
                                s.put(3 * a + r, 3 * b + q, 0.0);
                            }
                        }
                    }
                }
            }
        }
    }

    fn build_tread(&mut self, p: &Params) {
        let ribs = p.ribs;
        let cpr = p.tread_cols_per_rib;
        let tw = p.tread_width;
        let w_rib = (tw - (ribs as f64 - 1.0) * p.groove_width) / ribs as f64;
        let w_col = w_rib / cpr as f64;
        let mut cols = Vec::with_capacity(ribs * cpr);
        for r in 0..ribs {
            let left = -0.5 * tw + r as f64 * (w_rib + p.groove_width);
            for c in 0..cpr {
                cols.push(left + (c as f64 + 0.5) * w_col);
            }
        }
        self.n_cols = cols.len();
        let nsub = p.tread_sub;
        let dy = tw / (self.nw as f64 - 1.0);
        let area = w_col * p.radius * self.dphi / nsub as f64;
        let mut tread = Vec::with_capacity(self.nc * nsub * cols.len());
        for i in 0..self.nc as isize {
            for sub in 0..nsub {
                let t = (sub as f64 + 0.5) / nsub as f64;
                let cr = catmull_rom(t);
                let phi = (i as f64 + t) * self.dphi;
                for &yc in &cols {
                    let j0 = (((yc + 0.5 * tw) / dy).floor() as usize).min(self.nw - 2);
                    let tau = (yc - self.y[j0]) / dy;
                    let mut nodes = [0u32; 8];
                    let mut weights = [0.0; 8];
                    let mut dweights = [0.0; 8];
                    let dcr = catmull_rom_derivative(t);
                    let ds = self.rb * self.dphi;
                    for (q, &dq) in dcr.iter().enumerate() {
                        dweights[2 * q] = dq / ds * (1.0 - tau);
                        dweights[2 * q + 1] = dq / ds * tau;
                    }
                    for (q, &wq) in cr.iter().enumerate() {
                        let st = i - 1 + q as isize;
                        nodes[2 * q] = self.node(st, j0) as u32;
                        nodes[2 * q + 1] = self.node(st, j0 + 1) as u32;
                        weights[2 * q] = wq * (1.0 - tau);
                        weights[2 * q + 1] = wq * tau;
                    }
                    let mut base = [0.0; 3];
                    for q in 0..8 {
                        let x = self.xref[nodes[q] as usize];
                        for comp in 0..3 {
                            base[comp] += weights[q] * x[comp];
                        }
                    }
                    let beta = (yc / p.crown_radius).atan();
                    let er = e_r(phi);
                    let normal = [beta.cos() * er[0], beta.sin(), beta.cos() * er[2]];
                    // undeformed tip on the crowned tread surface r = R0 − y²/(2R_c)
                    let rbase = (base[0] * base[0] + base[2] * base[2]).sqrt();
                    let r_tip = p.radius - yc * yc / (2.0 * p.crown_radius);
                    let h = (r_tip - rbase) / beta.cos();
                    let tip_ref = [
                        base[0] + h * normal[0],
                        base[1] + h * normal[1],
                        base[2] + h * normal[2],
                    ];
                    tread.push(TreadPoint {
                        nodes,
                        weights,
                        phi,
                        y: yc,
                        tip_ref,
                        normal,
                        area,
                        station: i as u32,
                        dweights,
                        depth: h,
                        tangent: e_t(phi),
                    });
                }
            }
        }
        self.tread_hot = tread
            .iter()
            .map(|t| TreadHot {
                tip_ref: t.tip_ref,
                normal: t.normal,
                tangent: t.tangent,
                area: t.area,
                depth: t.depth,
            })
            .collect();
        self.tread = tread;
        let ds = self.rb * self.dphi;
        self.col_rows = cols
            .iter()
            .map(|&yc| {
                let j0 = (((yc + 0.5 * tw) / dy).floor() as usize).min(self.nw - 2);
                (j0, (yc - self.y[j0]) / dy)
            })
            .collect();
        self.sub_weights = (0..nsub)
            .map(|sub| {
                let t = (sub as f64 + 0.5) / nsub as f64;
                let dcr = catmull_rom_derivative(t);
                (catmull_rom(t), std::array::from_fn(|q| dcr[q] / ds))
            })
            .collect();
    }
}

impl Model {
    /// Laterally uniform in-plane Fourier mode n projected on the mesh:
    /// w = cos nφ (radial), v = sin nφ (tangential) on every row. Returns the 2×2
    /// stiffness and mass Galerkin matrices (rim held fixed). By the rotational and
    /// reflection symmetry of the ring these two vectors span an invariant subspace,
    /// so the 2×2 eigenvalues are exact eigenvalues of the full mesh.
    pub fn fourier_matrices(&self, n: usize) -> ([[f64; 2]; 2], [[f64; 2]; 2]) {
        let mut basis = [vec![0.0; self.ndof], vec![0.0; self.ndof]];
        for i in 0..self.nc {
            let phi = i as f64 * self.dphi;
            let er = e_r(phi);
            let et = e_t(phi);
            let (s, c) = (n as f64 * phi).sin_cos();
            for j in 0..self.nw {
                let a = i * self.nw + j;
                for comp in [0usize, 2] {
                    basis[0][3 * a + comp] = c * er[comp];
                    basis[1][3 * a + comp] = if n == 0 { et[comp] } else { s * et[comp] };
                }
            }
        }
        let mut y = vec![0.0; self.ndof];
        let mut k = [[0.0; 2]; 2];
        let mut m = [[0.0; 2]; 2];
        for q in 0..2 {
            self.k.mul_vec(&basis[q], &mut y);
            for r in 0..2 {
                k[r][q] = basis[r].iter().zip(&y).map(|(a, b)| a * b).sum();
            }
            for r in 0..2 {
                m[r][q] = (0..self.ndof - 1)
                    .map(|i| basis[r][i] * basis[q][i] * self.mass[i / 3])
                    .sum();
            }
        }
        (k, m)
    }

    /// Natural frequencies ω [rad/s] of the laterally uniform in-plane modes of order n
    /// (flexural branch first), rim fixed, no rotation. For n = 0 the two entries are
    /// the breathing and the rigid-rotation mode.
    pub fn ring_frequencies(&self, n: usize) -> [f64; 2] {
        let (k, m) = self.fourier_matrices(n);
        if n == 0 {
            return [(k[0][0] / m[0][0]).sqrt(), (k[1][1] / m[1][1]).sqrt()];
        }
        // generalised 2×2 eigenproblem det(K − λM) = 0
        let a = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let b = -(k[0][0] * m[1][1] + k[1][1] * m[0][0] - k[0][1] * m[1][0] - k[1][0] * m[0][1]);
        let c = k[0][0] * k[1][1] - k[0][1] * k[1][0];
        let disc = (b * b - 4.0 * a * c).max(0.0).sqrt();
        let l1 = (-b - disc) / (2.0 * a);
        let l2 = (-b + disc) / (2.0 * a);
        [l1.max(0.0).sqrt(), l2.max(0.0).sqrt()]
    }

    /// Standing-wave critical speed of the rolling belt [m/s] and the mode order n at
    /// which it occurs. A deformation pattern fixed in space, w = W cos(nφ + nΩt),
    /// v = V sin(nφ + nΩt), solves the rotating-frame equations of this model
    /// (centrifugal softening −mΩ²u, Coriolis 2mΩ e_y × u̇, no centrifugal hoop
    /// stiffening) when det(K_n − Ω² m [[1 + n², 2n], [2n, 1 + n²]]) = 0; the
    /// critical speed is v = R_b·min_n Ω. For a thin ring this tends to the classical
    /// v_cr² = (T₀ + 2√(EI k_r))/ρA.
    pub fn critical_speed(&self) -> (f64, usize) {
        self.critical_speed_upto(self.nc / 2 - 1)
    }

    /// [`Model::critical_speed`] restricted to mode orders 2 ≤ n ≤ `n_max`.
    pub fn critical_speed_upto(&self, n_max: usize) -> (f64, usize) {
        let mut best = (f64::INFINITY, 0);
        for n in 2..=n_max.min(self.nc / 2 - 1) {
            let (k, mm) = self.fourier_matrices(n);
            let m = 0.5 * (mm[0][0] + mm[1][1]);
            let nf = n as f64;
            let b = [[1.0 + nf * nf, 2.0 * nf], [2.0 * nf, 1.0 + nf * nf]];
            // det(K − λ m B) = 0, smallest positive λ = Ω²
            let a2 = m * m * (b[0][0] * b[1][1] - b[0][1] * b[1][0]);
            let a1 = -m
                * (k[0][0] * b[1][1] + k[1][1] * b[0][0] - k[0][1] * b[1][0] - k[1][0] * b[0][1]);
            let a0 = k[0][0] * k[1][1] - k[0][1] * k[1][0];
            let disc = a1 * a1 - 4.0 * a2 * a0;
            if disc < 0.0 {
                continue;
            }
            let r = [
                (-a1 - disc.sqrt()) / (2.0 * a2),
                (-a1 + disc.sqrt()) / (2.0 * a2),
            ];
            for lam in r {
                if lam > 0.0 {
                    let v = self.rb * lam.sqrt();
                    if v < best.0 {
                        best = (v, n);
                    }
                }
            }
        }
        best
    }
}

/// d/dt of [`catmull_rom`].
pub fn catmull_rom_derivative(t: f64) -> [f64; 4] {
    let t2 = t * t;
    [
        0.5 * (-3.0 * t2 + 4.0 * t - 1.0),
        0.5 * (9.0 * t2 - 10.0 * t),
        0.5 * (-9.0 * t2 + 8.0 * t + 1.0),
        0.5 * (3.0 * t2 - 2.0 * t),
    ]
}

/// Catmull–Rom weights for stations (i−1, i, i+1, i+2) at t ∈ [0, 1]; reproduces
/// quadratics (so a flattened belt stays flat between nodes).
pub fn catmull_rom(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rigid(model: &Model, f: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<f64> {
        let mut u = vec![0.0; model.ndof];
        for (a, x) in model.xref.iter().enumerate() {
            let d = f(*x);
            u[3 * a..3 * a + 3].copy_from_slice(&d);
        }
        u
    }

    /// K without foundations must annihilate rigid translations exactly and the in-plane
    /// rigid rotation (pressure + tension pair) to round-off.
    #[test]
    fn belt_stiffness_is_rigid_body_free() {
        let p = Params {
            found_radial: 0.0,
            found_radial_pressure: 0.0,
            found_tangential: 0.0,
            found_tangential_pressure: 0.0,
            found_lateral: 0.0,
            ..Params::default()
        };
        let model = Model::new(&p);
        let kmax = (0..model.ndof)
            .map(|i| model.k.get(i, i))
            .fold(0.0, f64::max);
        let mut y = vec![0.0; model.ndof];
        for (name, u) in [
            ("x", rigid(&model, |_| [1e-3, 0.0, 0.0])),
            ("y", rigid(&model, |_| [0.0, 1e-3, 0.0])),
            ("z", rigid(&model, |_| [0.0, 0.0, 1e-3])),
            ("rot_y", rigid(&model, |x| [1e-3 * x[2], 0.0, -1e-3 * x[0]])),
        ] {
            model.k.mul_vec(&u, &mut y);
            let r = y.iter().map(|v| v.abs()).fold(0.0, f64::max);
            assert!(r < 1e-9 * kmax * 1e-3, "{name}: residual force {r}");
        }
    }

    #[test]
    fn structured_products_equal_envelope_products() {
        let model = Model::new(&Params::default());
        let x: Vec<f64> = (0..model.ndof)
            .map(|i| ((i * 7919) % 1000) as f64 * 1e-3 - 0.5)
            .collect();
        let (mut y1, mut y2) = (vec![0.0; model.ndof], vec![0.0; model.ndof]);
        model.m.mul_vec(&x, &mut y1);
        model.mass_mul(&x, &mut y2);
        let e = y1
            .iter()
            .zip(&y2)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(e < 1e-12, "mass {e}");
        model.c.mul_vec(&x, &mut y1);
        model.damping_mul(&x, &mut y2);
        let e = y1
            .iter()
            .zip(&y2)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(e < 1e-9, "damping {e}");
    }

    #[test]
    fn tread_weights_partition_unity_and_tips_on_crown() {
        let p = Params::default();
        let model = Model::new(&p);
        for tp in &model.tread {
            let s: f64 = tp.weights.iter().sum();
            assert!((s - 1.0).abs() < 1e-12);
            let r = (tp.tip_ref[0].powi(2) + tp.tip_ref[2].powi(2)).sqrt();
            let want = p.radius - tp.y * tp.y / (2.0 * p.crown_radius);
            assert!((r - want).abs() < 2e-5, "tip radius {r} vs {want}");
        }
    }

    /// The factorised interpolation of the contact search (`col_rows`, `sub_weights`)
    /// reproduces every tread point's nodes, weights and derivative weights.
    #[test]
    fn factorised_tread_weights_equal_the_point_weights() {
        for (nc, nw, sub, cpr) in [(100usize, 7usize, 4usize, 2usize), (31, 4, 3, 1)] {
            let p = Params {
                n_circ: nc,
                n_lat: nw,
                tread_sub: sub,
                tread_cols_per_rib: cpr,
                ..Params::default()
            };
            let m = Model::new(&p);
            for (k, tp) in m.tread.iter().enumerate() {
                let col = k % m.n_cols;
                let s = (k / m.n_cols) % m.n_sub;
                let st = k / (m.n_cols * m.n_sub);
                let (j0, tau) = m.col_rows[col];
                let (cr, dcr) = m.sub_weights[s];
                for q in 0..4 {
                    let i = st as isize - 1 + q as isize;
                    assert_eq!(tp.nodes[2 * q] as usize, m.node(i, j0));
                    assert_eq!(tp.nodes[2 * q + 1] as usize, m.node(i, j0 + 1));
                    for (r, lat) in [(0, 1.0 - tau), (1, tau)] {
                        assert!((tp.weights[2 * q + r] - cr[q] * lat).abs() < 1e-15);
                        let d = dcr[q] * lat;
                        assert!((tp.dweights[2 * q + r] - d).abs() < 1e-13 * d.abs().max(1.0));
                    }
                }
            }
        }
    }
}
