//! Block-circulant solve of the effective Newmark matrix by a DFT along the
//! circumference.
//!
//! The belt mesh is invariant under a shift by one station. In the polar components of
//! each node (radial e_r(φᵢ), lateral e_y, tangential e_t(φᵢ)) the belt part of
//! A = K + a₀M + a₁C is therefore block-circulant: A[i, i'] = B_{(i'−i) mod N_c} with
//! blocks of size m = 3 N_w. The DFT along the stations, X_n = Σᵢ xᵢ ω^{−ni}
//! (ω = e^{2πi/N_c}), turns it into N_c/2 + 1 independent Hermitian blocks
//! Âₙ = Σ_d B_d ω^{nd} (the other half follows by conjugate symmetry of real data).
//! The rim rotation couples only to the mean tangential displacement (the mass
//! coupling m R_b e_t is the same at every station), i.e. to order n = 0: with
//! X₀ = N_c w the order-0 system is the symmetric
//! [Â₀ c; cᵀ M_θθ/N_c] [w; θ] = [B̂₀/N_c; b_θ/N_c].
//! In slip mode (rim row replaced by the identity) θ = b_θ and the blocks decouple.
//!
//! Each block is factorised once (complex Cholesky L Lᴴ) together with the envelope
//! factor; a solve is a rotation to polar components, one forward FFT of 3 N_w
//! complex rows (real data of two stations packed into one complex row would halve
//! it; not done), N_c/2 + 1 small triangular solves, one inverse FFT and the rotation
//! back. The FFT is a mixed-radix Cooley–Tukey on whole rows (radices 4, 2, 3, 5 and
//! any remaining prime by its direct DFT), so every N_c works; smooth N_c (the
//! default 100 = 4·5·5) is fastest.
//!
//! The construction checks the circulant structure numerically against the assembled
//! matrix (every station against station 0); [`Circulant::new`] returns `None` if it
//! does not hold (the caller keeps the envelope solve).

use crate::envelope::Envelope;
use crate::model::{Model, e_r, e_t};

/// Precomputed block-circulant factorisation of the belt part of an envelope matrix.
#[derive(Debug, Clone)]
pub struct Circulant {
    nc: usize,
    nw: usize,
    m: usize,
    /// (sin φᵢ, cos φᵢ) per station.
    sc: Vec<(f64, f64)>,
    /// e^{−2πi j/N} as (cos, sin·(−1)) for j < N.
    tw: Vec<(f64, f64)>,
    radices: Vec<usize>,
    /// Radices of N/2 (even N: two real stations packed into one complex row).
    half_radices: Vec<usize>,
    /// Dense inverses of Sₙ = Dᴴ Âₙ D per order n = 0..=N/2 (D = diag(1, 1, i) per
    /// node and i for the rim), transposed with rows padded to a multiple of
    /// [`LANES`] (see [`symv2`]).
    factors: Vec<Vec<f64>>,
    /// Dimension of each block (m, or m + 1 for n = 0 with the rim).
    dims: Vec<usize>,
    /// Rim DOF coupled into the order-0 block (torque mode) or prescribed.
    rim_coupled: bool,
    rim: usize,
    // scratch
    re: Vec<f64>,
    im: Vec<f64>,
    re2: Vec<f64>,
    im2: Vec<f64>,
    tre: Vec<f64>,
    tim: Vec<f64>,
    zr: Vec<f64>,
    zi: Vec<f64>,
    y2: Vec<f64>,
}

/// Cartesian rim-frame node components → polar (e_r, e_y, e_t) at a station with
/// (sin φ, cos φ) = (s, c): e_r = (−s, 0, −c), e_t = (−c, 0, s).
#[inline(always)]
fn to_polar(dst: &mut [f64], src: &[f64], (s, c): (f64, f64)) {
    // index loop (a `zip` of `chunks_exact` stays a call inside the inlined step)
    let n = dst.len().min(src.len()) / 3;
    let (dst, src) = (&mut dst[..3 * n], &src[..3 * n]);
    for j in 0..n {
        let (bx, by, bz) = (src[3 * j], src[3 * j + 1], src[3 * j + 2]);
        dst[3 * j] = -s * bx - c * bz;
        dst[3 * j + 1] = by;
        dst[3 * j + 2] = -c * bx + s * bz;
    }
}

/// Polar components times `scale` → Cartesian (inverse of [`to_polar`]).
#[inline(always)]
fn from_polar(dst: &mut [f64], src: &[f64], (s, c): (f64, f64), scale: f64) {
    let n = dst.len().min(src.len()) / 3;
    let (dst, src) = (&mut dst[..3 * n], &src[..3 * n]);
    for j in 0..n {
        let (r, y, t) = (
            src[3 * j] * scale,
            src[3 * j + 1] * scale,
            src[3 * j + 2] * scale,
        );
        dst[3 * j] = -s * r - c * t;
        dst[3 * j + 1] = y;
        dst[3 * j + 2] = -c * r + s * t;
    }
}

/// Rows of the transposed block inverses are padded to a multiple of this many
/// entries, and [`symv2`] accumulates this many outputs at a time.
const LANES: usize = 12;

/// z_r = Σ_k A[r][k] y_k for a dense `dim × dim` block inverse A and two right-hand
/// sides interleaved in `y2` (re, im), results in `zr`, `zi`. `inv_t` holds A transposed with rows padded to
/// `dimp` (a multiple of [`LANES`], zeros beyond `dim`): for each k the column
/// A[·][k] is one contiguous row, so [`LANES`] outputs are accumulated side by side in
/// fixed-size arrays (packed SIMD: 3 AVX or 6 SSE2 registers per right-hand side).
/// Every output is still the sum over k = 0, 1, … in order, started from 0 — the same
/// operations as the row-wise dot products, so the result is bitwise identical.
#[inline(always)]
fn symv2(inv_t: &[f64], dim: usize, dimp: usize, y2: &[f64], zr: &mut [f64], zi: &mut [f64]) {
    let rows = &inv_t[..dim * dimp];
    for b in (0..dimp).step_by(LANES) {
        let mut ar = [0.0f64; LANES];
        let mut ai = [0.0f64; LANES];
        for (col, y) in rows.chunks_exact(dimp).zip(y2.chunks_exact(2)) {
            let c: &[f64; LANES] = col[b..b + LANES].try_into().expect("padded row");
            let (u, v) = (y[0], y[1]);
            for l in 0..LANES {
                ar[l] += c[l] * u;
                ai[l] += c[l] * v;
            }
        }
        // fixed-size copies (`zr`, `zi` are padded to `dimp`): no memcpy call
        let (zr4, zi4): (&mut [f64; LANES], &mut [f64; LANES]) = (
            (&mut zr[b..b + LANES]).try_into().expect("padded z"),
            (&mut zi[b..b + LANES]).try_into().expect("padded z"),
        );
        *zr4 = ar;
        *zi4 = ai;
    }
}

/// `inv` (row-major `dim × dim`) transposed, rows padded with zeros to `dimp`.
fn transpose_padded(inv: &[f64], dim: usize, dimp: usize) -> Vec<f64> {
    let mut t = vec![0.0; dim * dimp];
    for r in 0..dim {
        for k in 0..dim {
            t[k * dimp + r] = inv[r * dim + k];
        }
    }
    t
}

fn radices_of(mut n: usize) -> Vec<usize> {
    let mut r = Vec::new();
    for p in [5usize, 2, 3] {
        while n.is_multiple_of(p) {
            r.push(p);
            n /= p;
        }
    }
    let mut p = 7;
    while n > 1 {
        while n.is_multiple_of(p) {
            r.push(p);
            n /= p;
        }
        p += 2;
    }
    r
}

impl Circulant {
    /// Builds the block factorisation of the belt part of `a` (unfactorised envelope in
    /// Cartesian rim-frame components, DOF order of [`Model`]); `prescribed` = the rim
    /// row is the identity (slip mode). Returns `None` if `a` is not block-circulant
    /// to 1e-10 relative, or a block is not positive definite.
    ///
    /// `translation` = Some(s) adds the dense rank-3 term s U Uᵀ of the implicit
    /// belt-translation damper (U_c = m/M on the Cartesian c-components of every node;
    /// orders 0 and 1 only), so no Woodbury correction is needed.
    pub fn new(
        model: &Model,
        a: &Envelope,
        prescribed: bool,
        translation: Option<f64>,
    ) -> Option<Self> {
        let blocks = Self::order_blocks(model, a, prescribed, translation)?;
        let (nc, nw) = (model.nc, model.nw);
        let m = 3 * nw;
        let dphi = model.dphi;
        let tau = std::f64::consts::TAU;
        let sc: Vec<(f64, f64)> = (0..nc).map(|i| (i as f64 * dphi).sin_cos()).collect();
        let tw: Vec<(f64, f64)> = (0..nc)
            .map(|j| {
                let (s, c) = (tau * j as f64 / nc as f64).sin_cos();
                (c, -s)
            })
            .collect();
        let mut factors = Vec::with_capacity(blocks.len());
        let mut dims = Vec::with_capacity(blocks.len());
        for sm in blocks {
            let dim = (sm.len() as f64).sqrt().round() as usize;
            // explicit inverse from the Cholesky factor: the solve becomes a symmetric
            // mat-vec (independent axpys, no triangular dependency chain)
            let l = cholesky_real(&sm, dim)?;
            let mut inv = vec![0.0; dim * dim];
            let mut e = vec![0.0; dim];
            for q in 0..dim {
                e.iter_mut().for_each(|v| *v = 0.0);
                e[q] = 1.0;
                chol_solve_real(&l, dim, &mut e);
                inv[q * dim..(q + 1) * dim].copy_from_slice(&e);
            }
            factors.push(transpose_padded(&inv, dim, dim.div_ceil(LANES) * LANES));
            dims.push(dim);
        }
        Some(Self {
            nc,
            nw,
            m,
            sc,
            tw,
            radices: radices_of(nc),
            half_radices: radices_of(nc / 2),
            factors,
            dims,
            rim_coupled: !prescribed,
            rim: model.rim_dof,
            re: vec![0.0; nc * m],
            im: vec![0.0; nc * m],
            re2: vec![0.0; nc * m],
            im2: vec![0.0; nc * m],
            tre: vec![0.0; 16 * m],
            tim: vec![0.0; 16 * m],
            zr: vec![0.0; (m + 1).div_ceil(LANES) * LANES],
            zi: vec![0.0; (m + 1).div_ceil(LANES) * LANES],
            y2: vec![0.0; 2 * m + 2],
        })
    }

    /// The real symmetric order blocks Sₙ = Dᴴ Âₙ D (row-major, n = 0..=N_c/2; order 0
    /// includes the rim row unless `prescribed`) of the belt part of `a`, or `None` if
    /// `a` is not block-circulant (see [`Circulant::new`]). Used by `new` and for modal
    /// analysis per Fourier order.
    pub fn order_blocks(
        model: &Model,
        a: &Envelope,
        prescribed: bool,
        translation: Option<f64>,
    ) -> Option<Vec<Vec<f64>>> {
        let nc = model.nc;
        let nw = model.nw;
        let m = 3 * nw;
        let rim = model.rim_dof;
        let dphi = model.dphi;
        let tau = std::f64::consts::TAU;
        let tw: Vec<(f64, f64)> = (0..nc)
            .map(|j| {
                let (s, c) = (tau * j as f64 / nc as f64).sin_cos();
                (c, -s)
            })
            .collect();
        // polar basis vectors (Cartesian) at station i: r, y, t
        let basis = |i: usize| -> [[f64; 3]; 3] {
            let phi = i as f64 * dphi;
            [e_r(phi), [0.0, 1.0, 0.0], e_t(phi)]
        };
        // B_d for station i: polar block A[i, i + d]
        let block = |i: usize, d: usize| -> Vec<f64> {
            let i2 = (i + d) % nc;
            let (ei, ed) = (basis(i), basis(i2));
            let mut b = vec![0.0; m * m];
            for j in 0..nw {
                for j2 in 0..nw {
                    let r0 = 3 * (i * nw + j);
                    let c0 = 3 * (i2 * nw + j2);
                    let mut cart = [[0.0; 3]; 3];
                    let mut any = false;
                    for (r, row) in cart.iter_mut().enumerate() {
                        for (s, v) in row.iter_mut().enumerate() {
                            *v = a.get(r0 + r, c0 + s);
                            any |= *v != 0.0;
                        }
                    }
                    if !any {
                        continue;
                    }
                    for p in 0..3 {
                        for q in 0..3 {
                            let mut v = 0.0;
                            for r in 0..3 {
                                for s in 0..3 {
                                    v += ei[p][r] * cart[r][s] * ed[q][s];
                                }
                            }
                            b[(3 * j + p) * m + 3 * j2 + q] = v;
                        }
                    }
                }
            }
            b
        };
        let scale = (0..rim).map(|i| a.get(i, i).abs()).fold(0.0, f64::max);
        let mut blocks: Vec<(usize, Vec<f64>)> = Vec::new();
        for d in 0..nc {
            let b = block(0, d);
            if b.iter().any(|v| v.abs() > 1e-300) {
                blocks.push((d, b));
            }
        }
        // circulant check: every station reproduces station 0's blocks
        for i in 1..nc {
            for (d, b0) in &blocks {
                let bi = block(i, *d);
                let err = b0
                    .iter()
                    .zip(&bi)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                if err > 1e-10 * scale {
                    return None;
                }
            }
        }
        // rim column in polar components (same at every station) and M_θθ
        let e0 = basis(0);
        let mut cvec = vec![0.0; m];
        for j in 0..nw {
            for p in 0..3 {
                cvec[3 * j + p] = (0..3).map(|r| e0[p][r] * a.get(3 * j + r, rim)).sum();
            }
        }
        for i in 1..nc {
            let ei = basis(i);
            for j in 0..nw {
                for p in 0..3 {
                    let v: f64 = (0..3)
                        .map(|r| ei[p][r] * a.get(3 * (i * nw + j) + r, rim))
                        .sum();
                    if (v - cvec[3 * j + p]).abs() > 1e-10 * scale.max(1.0) {
                        return None;
                    }
                }
            }
        }
        // dense rank-3 translation term: B_d += s (m_j m_j'/M²) E_p(φ₀)·E_q(φ_d)
        if let Some(st) = translation {
            let mb = model.belt_mass;
            let mut present: Vec<bool> = vec![false; nc];
            for (d, _) in &blocks {
                present[*d] = true;
            }
            for (d, p) in present.iter().enumerate() {
                if !p {
                    blocks.push((d, vec![0.0; m * m]));
                }
            }
            for (d, b) in blocks.iter_mut() {
                let ed = basis(*d);
                for j in 0..nw {
                    for j2 in 0..nw {
                        let w = st * model.mass[j] * model.mass[j2] / (mb * mb);
                        for p in 0..3 {
                            for q in 0..3 {
                                let dotpq: f64 = (0..3).map(|r| e0[p][r] * ed[q][r]).sum();
                                b[(3 * j + p) * m + 3 * j2 + q] += w * dotpq;
                            }
                        }
                    }
                }
            }
        }
        let mtt = a.get(rim, rim);
        let rim_coupled = !prescribed;
        let nh = nc / 2 + 1;
        let mut factors = Vec::with_capacity(nh);
        let mut dims = Vec::with_capacity(nh);
        for n in 0..nh {
            let dim = if n == 0 && rim_coupled { m + 1 } else { m };
            // dense Hermitian Âₙ (full storage), then Cholesky
            let mut hr = vec![0.0; dim * dim];
            let mut hi = vec![0.0; dim * dim];
            for (d, b) in &blocks {
                // ω^{nd} = conj(tw[(n d) mod N])
                let (c, s) = tw[(n * d) % nc];
                let (wr, wi) = (c, -s);
                for r in 0..m {
                    for q in 0..m {
                        let v = b[r * m + q];
                        hr[r * dim + q] += v * wr;
                        hi[r * dim + q] += v * wi;
                    }
                }
            }
            if dim == m + 1 {
                for r in 0..m {
                    hr[r * dim + m] = cvec[r];
                    hr[m * dim + r] = cvec[r];
                }
                hr[m * dim + m] = mtt / nc as f64;
            }
            // Sₙ = Dᴴ Âₙ D is real symmetric by the mirror symmetry of the ring
            // (φ → −φ flips the tangential component): the radial/lateral–tangential
            // couplings of Âₙ are purely imaginary, all others real
            let tang = |r: usize| r == m || r % 3 == 2;
            let mut sm = vec![0.0; dim * dim];
            let mut smax = 0.0f64;
            let mut imax = 0.0f64;
            for r in 0..dim {
                for q in 0..dim {
                    // conj(d_r) d_q Â_rq with d = 1 or i
                    let (ar, ai) = (hr[r * dim + q], hi[r * dim + q]);
                    let (vr, vi) = match (tang(r), tang(q)) {
                        (false, false) | (true, true) => (ar, ai),
                        (false, true) => (-ai, ar),
                        (true, false) => (ai, -ar),
                    };
                    sm[r * dim + q] = vr;
                    smax = smax.max(vr.abs());
                    imax = imax.max(vi.abs());
                }
            }
            if imax > 1e-10 * smax {
                return None;
            }
            factors.push(sm);
            dims.push(dim);
        }
        debug_assert_eq!(dims.len(), factors.len());
        Some(factors)
    }

    /// Solves A x = b in place (`b` holds x on return).
    #[inline(always)]
    pub fn solve_in_place(&mut self, b: &mut [f64]) {
        let (nc, nw, m) = (self.nc, self.nw, self.m);
        let packed = nc % 2 == 0;
        let nh = nc / 2;
        let sn = 3 * nw;
        // 1. polar components; even N: station 2k → re row k, 2k+1 → im row k
        // (e_r = (−s, 0, −c), e_t = (−c, 0, s))
        let to_polar = to_polar;
        if packed {
            for k in 0..nh {
                let (i0, i1) = (2 * k, 2 * k + 1);
                to_polar(
                    &mut self.re[k * m..(k + 1) * m],
                    &b[i0 * sn..(i0 + 1) * sn],
                    self.sc[i0],
                );
                to_polar(
                    &mut self.im[k * m..(k + 1) * m],
                    &b[i1 * sn..(i1 + 1) * sn],
                    self.sc[i1],
                );
            }
        } else {
            for i in 0..nc {
                to_polar(
                    &mut self.re[i * m..(i + 1) * m],
                    &b[i * sn..(i + 1) * sn],
                    self.sc[i],
                );
            }
            self.im.iter_mut().for_each(|v| *v = 0.0);
        }
        // 2. forward DFT: spectrum rows n = 0..=N/2 in (re2, im2)
        if packed {
            self.fft(false, true);
            // Zₙ in (re2, im2) rows 0..N/2 → Xₙ = Eₙ + W_N^n Oₙ into (re, im) rows 0..=N/2
            for n in 0..=nh {
                let (a, b2) = (n % nh, (nh - n) % nh);
                let (wr, wi) = self.tw[n % nc];
                let (zar, zai) = (&self.re2[a * m..(a + 1) * m], &self.im2[a * m..(a + 1) * m]);
                let (zbr, zbi) = (
                    &self.re2[b2 * m..(b2 + 1) * m],
                    &self.im2[b2 * m..(b2 + 1) * m],
                );
                let (xr, xi) = (
                    &mut self.re[n * m..(n + 1) * m],
                    &mut self.im[n * m..(n + 1) * m],
                );
                for k in 0..m {
                    let (zr, zi) = (zar[k], zai[k]);
                    let (cr, ci) = (zbr[k], -zbi[k]);
                    let (er, ei) = (0.5 * (zr + cr), 0.5 * (zi + ci));
                    // O = −i (Z − conj Z')/2
                    let (or, oi) = (0.5 * (zi - ci), -0.5 * (zr - cr));
                    xr[k] = er + wr * or - wi * oi;
                    xi[k] = ei + wr * oi + wi * or;
                }
            }
        } else {
            self.fft(false, false);
            std::mem::swap(&mut self.re, &mut self.re2);
            std::mem::swap(&mut self.im, &mut self.im2);
        }
        // 3. block solves on (re, im) rows n = 0..=N/2
        let inv_n = 1.0 / nc as f64;
        let mut theta = b[self.rim];
        debug_assert_eq!(self.dims[0] > m, self.rim_coupled);
        for n in 0..self.factors.len() {
            let dim = self.dims[n];
            let o = n * m;
            // y = Dᴴ x (t components and the rim times −i), interleaved (re, im) so
            // both right-hand sides share each matrix load
            let y2 = &mut self.y2[..2 * dim];
            {
                let (xr, xi) = (&self.re[o..o + m], &self.im[o..o + m]);
                if dim > m {
                    // [Â₀ c; cᵀ M/N][w; θ] = [B̂₀/N; b_θ/N], X₀ = N w
                    for k in 0..m {
                        let (a, c) = (xr[k] * inv_n, xi[k] * inv_n);
                        if k % 3 == 2 {
                            y2[2 * k] = c;
                            y2[2 * k + 1] = -a;
                        } else {
                            y2[2 * k] = a;
                            y2[2 * k + 1] = c;
                        }
                    }
                    y2[2 * m] = 0.0;
                    y2[2 * m + 1] = -theta * inv_n;
                } else {
                    for ((y, a), c) in y2
                        .chunks_exact_mut(6)
                        .zip(xr.chunks_exact(3))
                        .zip(xi.chunks_exact(3))
                    {
                        y[0] = a[0];
                        y[1] = c[0];
                        y[2] = a[1];
                        y[3] = c[1];
                        y[4] = c[2];
                        y[5] = -a[2];
                    }
                }
            }
            let dimp = dim.div_ceil(LANES) * LANES;
            let (zr, zi) = (&mut self.zr[..dimp], &mut self.zi[..dimp]);
            symv2(&self.factors[n], dim, dimp, y2, zr, zi);
            // x = D z back into the rows
            let (xr, xi) = (&mut self.re[o..o + m], &mut self.im[o..o + m]);
            if dim > m {
                let sc = nc as f64;
                for k in 0..m {
                    let (pr, pi) = if k % 3 == 2 {
                        (-zi[k], zr[k])
                    } else {
                        (zr[k], zi[k])
                    };
                    xr[k] = pr * sc;
                    xi[k] = pi * sc;
                }
                theta = -zi[m];
            } else {
                for (((pr, pi), a), c) in xr
                    .chunks_exact_mut(3)
                    .zip(xi.chunks_exact_mut(3))
                    .zip(zr.chunks_exact(3))
                    .zip(zi.chunks_exact(3))
                {
                    pr[0] = a[0];
                    pi[0] = c[0];
                    pr[1] = a[1];
                    pi[1] = c[1];
                    pr[2] = -c[2];
                    pi[2] = a[2];
                }
            }
        }
        // 4. inverse DFT and 5. back to Cartesian
        let scale;
        if packed {
            // Zₙ = Eₙ + i Oₙ, Eₙ = (Xₙ + conj X_{N/2−n})/2, Oₙ = (Xₙ − conj X_{N/2−n}) W_N^{−n}/2
            for n in 0..nh {
                let bn = nh - n;
                let (wr, wi) = self.tw[n];
                let (wr, wi) = (wr, -wi);
                let (xar, xai) = (&self.re[n * m..(n + 1) * m], &self.im[n * m..(n + 1) * m]);
                let (xbr, xbi) = (
                    &self.re[bn * m..(bn + 1) * m],
                    &self.im[bn * m..(bn + 1) * m],
                );
                let (zr, zi) = (
                    &mut self.re2[n * m..(n + 1) * m],
                    &mut self.im2[n * m..(n + 1) * m],
                );
                for k in 0..m {
                    let (xr, xi) = (xar[k], xai[k]);
                    let (cr, ci) = (xbr[k], -xbi[k]);
                    let (er, ei) = (0.5 * (xr + cr), 0.5 * (xi + ci));
                    let (dr, di) = (0.5 * (xr - cr), 0.5 * (xi - ci));
                    let (or, oi) = (dr * wr - di * wi, dr * wi + di * wr);
                    // Z = E + i O
                    zr[k] = er - oi;
                    zi[k] = ei + or;
                }
            }
            std::mem::swap(&mut self.re, &mut self.re2);
            std::mem::swap(&mut self.im, &mut self.im2);
            self.fft(true, true);
            scale = 2.0 * inv_n;
        } else {
            for n in self.factors.len()..nc {
                let src = (nc - n) * m;
                let dst = n * m;
                for k in 0..m {
                    self.re[dst + k] = self.re[src + k];
                    self.im[dst + k] = -self.im[src + k];
                }
            }
            self.fft(true, false);
            scale = inv_n;
        }
        if packed {
            for k in 0..nh {
                let (i0, i1) = (2 * k, 2 * k + 1);
                from_polar(
                    &mut b[i0 * sn..(i0 + 1) * sn],
                    &self.re2[k * m..(k + 1) * m],
                    self.sc[i0],
                    scale,
                );
                from_polar(
                    &mut b[i1 * sn..(i1 + 1) * sn],
                    &self.im2[k * m..(k + 1) * m],
                    self.sc[i1],
                    scale,
                );
            }
        } else {
            for i in 0..nc {
                from_polar(
                    &mut b[i * sn..(i + 1) * sn],
                    &self.re2[i * m..(i + 1) * m],
                    self.sc[i],
                    scale,
                );
            }
        }
        b[self.rim] = theta;
    }

    /// DFT of the rows of (re, im) into (re2, im2); `inverse` uses e^{+2πi…}
    /// (unscaled); `half` = length N/2 (packed real data).
    #[inline(always)]
    fn fft(&mut self, inverse: bool, half: bool) {
        let nc = self.nc;
        let Self {
            re,
            im,
            re2,
            im2,
            tre,
            tim,
            tw,
            radices,
            half_radices,
            m,
            ..
        } = self;
        let (n, stride, rad) = if half {
            (nc / 2, 2, &*half_radices)
        } else {
            (nc, 1, &*radices)
        };
        let mut ctx = Fft {
            m: *m,
            n_total: n,
            tw_stride: stride,
            tw,
            inverse,
            tre,
            tim,
        };
        ctx.run(n, re, im, re2, im2, rad);
    }
}

struct Fft<'a> {
    m: usize,
    n_total: usize,
    tw_stride: usize,
    tw: &'a [(f64, f64)],
    inverse: bool,
    tre: &'a mut Vec<f64>,
    tim: &'a mut Vec<f64>,
}

impl Fft<'_> {
    #[inline(always)]
    fn w(&self, j: usize) -> (f64, f64) {
        let (c, s) = self.tw[(j % self.n_total) * self.tw_stride];
        if self.inverse { (c, -s) } else { (c, s) }
    }

    /// Out-of-place mixed-radix DIT: DFT of length n of the input rows into the output
    /// rows, bottom-up without recursion (so it inlines into the AVX2 build of the
    /// step). A sub-transform ("frame") at level d has length n_d = n/(p₀⋯p_{d−1}),
    /// reads the input rows in_off + k·(p₀⋯p_{d−1}) and writes the output rows
    /// out_off..out_off + n_d; its p_d children are the frames of level d + 1 with
    /// in_off + q·(p₀⋯p_{d−1}) and out_off + q·n_{d+1}. Frames of one level write
    /// disjoint rows, so running the levels from the deepest up performs exactly the
    /// butterflies of the depth-first recursion (bitwise the same result).
    #[inline(always)]
    fn run(
        &mut self,
        n: usize,
        ire: &[f64],
        iim: &[f64],
        ore: &mut [f64],
        oim: &mut [f64],
        radices: &[usize],
    ) {
        const MAXD: usize = 64;
        let depth = radices.len();
        assert!(depth < MAXD, "FFT length with too many factors");
        // frame length and input stride per level
        let mut nd = [0usize; MAXD + 1];
        let mut sd = [0usize; MAXD + 1];
        nd[0] = n;
        sd[0] = 1;
        for d in 0..depth {
            nd[d + 1] = nd[d] / radices[d];
            sd[d + 1] = sd[d] * radices[d];
        }
        // radix 2 and 5 over length-1 children read the input rows directly
        let last_direct = depth > 0 && (radices[depth - 1] == 2 || radices[depth - 1] == 5);
        let m = self.m;
        let top = if last_direct { depth - 1 } else { depth };
        for d in (0..=top).rev() {
            // frames of level d: mixed-radix digits q_i < p_i, i < d
            let mut digit = [0usize; MAXD];
            for _ in 0..sd[d] {
                let (mut in_off, mut out_off) = (0, 0);
                for i in 0..d {
                    in_off += digit[i] * sd[i];
                    out_off += digit[i] * nd[i + 1];
                }
                if d == depth {
                    let (i, o) = (in_off * m, out_off * m);
                    ore[o..o + m].copy_from_slice(&ire[i..i + m]);
                    oim[o..o + m].copy_from_slice(&iim[i..i + m]);
                } else {
                    let direct = last_direct && d == depth - 1;
                    self.frame(
                        nd[d], sd[d], in_off, ire, iim, ore, oim, out_off, radices[d], direct,
                    );
                }
                // next frame
                for i in (0..d).rev() {
                    digit[i] += 1;
                    if digit[i] < radices[i] {
                        break;
                    }
                    digit[i] = 0;
                }
            }
        }
    }

    /// The butterflies of one frame of [`Fft::run`] (its children done): length n,
    /// radix p, input rows in_off + q·stride (read directly when `direct`), output
    /// rows out_off..out_off + n.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn frame(
        &mut self,
        n: usize,
        stride: usize,
        in_off: usize,
        ire: &[f64],
        iim: &[f64],
        ore: &mut [f64],
        oim: &mut [f64],
        out_off: usize,
        p: usize,
        direct: bool,
    ) {
        let m = self.m;
        let s = n / p;
        let step_n = self.n_total / n; // W_n^j = tw[j·N/n]
        if p == 2 || p == 5 {
            // fused: twiddles applied while the p rows are read, butterfly in place
            for k in 0..s {
                let mut d = [0usize; 5];
                let mut src = [0usize; 5];
                let mut w = [(1.0, 0.0); 5];
                for q in 0..p {
                    d[q] = (out_off + k + q * s) * m;
                    src[q] = (in_off + q * stride) * m;
                    w[q] = self.w(q * k * step_n);
                }
                let tw = k > 0;
                match (p, direct, tw) {
                    (2, true, _) => self.fused2::<true, false>(ire, iim, ore, oim, d, src, w),
                    (2, false, false) => self.fused2::<false, false>(ire, iim, ore, oim, d, src, w),
                    (2, false, true) => self.fused2::<false, true>(ire, iim, ore, oim, d, src, w),
                    (_, true, _) => self.fused5::<true, false>(ire, iim, ore, oim, d, src, w),
                    (_, false, false) => self.fused5::<false, false>(ire, iim, ore, oim, d, src, w),
                    (_, false, true) => self.fused5::<false, true>(ire, iim, ore, oim, d, src, w),
                }
            }
            return;
        }
        if self.tre.len() < p * m {
            self.tre.resize(p * m, 0.0);
            self.tim.resize(p * m, 0.0);
        }
        for k in 0..s {
            // twiddled rows: t_q = W_n^{qk} Y_q[k]
            for q in 0..p {
                let src = (out_off + q * s + k) * m;
                let (wr, wi) = self.w(q * k * step_n);
                let (tr, ti) = (
                    &mut self.tre[q * m..(q + 1) * m],
                    &mut self.tim[q * m..(q + 1) * m],
                );
                let (yr, yi) = (&ore[src..src + m], &oim[src..src + m]);
                if q == 0 || k == 0 {
                    tr.copy_from_slice(yr);
                    ti.copy_from_slice(yi);
                } else {
                    for c in 0..m {
                        tr[c] = wr * yr[c] - wi * yi[c];
                        ti[c] = wr * yi[c] + wi * yr[c];
                    }
                }
            }
            self.butterfly_generic(ore, oim, out_off + k, s, p);
        }
    }

    /// The first p ≤ 5 rows (m entries each) of `x` starting at the ascending, disjoint
    /// offsets `d` as separate slices (the others empty) (so the butterfly loops run on slices of known length:
    /// no bounds checks, packed arithmetic).
    #[inline(always)]
    fn rows_mut<'a>(x: &'a mut [f64], d: &[usize; 5], m: usize, p: usize) -> [&'a mut [f64]; 5] {
        // (explicit, no closures or `array::from_fn`: inside the large inlined step
        // they stay calls)
        let mut rows: [&'a mut [f64]; 5] = [&mut [], &mut [], &mut [], &mut [], &mut []];
        let mut rest = x;
        let mut pos = 0;
        for q in 0..p.min(5) {
            let tail = std::mem::take(&mut rest);
            let (row, after) = tail[d[q] - pos..].split_at_mut(m);
            rows[q] = row;
            rest = after;
            pos = d[q] + m;
        }
        rows
    }

    /// The 5 input rows `src` of (ire, iim) when DIRECT (the children have length 1),
    /// else empty slices (the rows are then read in place from the output rows).
    #[inline(always)]
    fn rows_in<'a, const DIRECT: bool>(x: &'a [f64], src: &[usize; 5], m: usize) -> [&'a [f64]; 5] {
        let mut rows: [&'a [f64]; 5] = [&[]; 5];
        if DIRECT {
            for q in 0..5 {
                if src[q] + m <= x.len() {
                    rows[q] = &x[src[q]..src[q] + m];
                }
            }
        }
        rows
    }

    /// Twiddled input t_q of column c: the input row (DIRECT) or the output row read in
    /// place, multiplied by w[q] for q > 0 when TW.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn load<const DIRECT: bool, const TW: bool>(
        ir: &[f64],
        ii: &[f64],
        or: &[f64],
        oi: &[f64],
        w: (f64, f64),
        q: usize,
        c: usize,
    ) -> (f64, f64) {
        let (yr, yi) = if DIRECT {
            (ir[c], ii[c])
        } else {
            (or[c], oi[c])
        };
        if TW && q > 0 {
            let (wr, wi) = w;
            (wr * yr - wi * yi, wr * yi + wi * yr)
        } else {
            (yr, yi)
        }
    }

    /// 2-point DFT of the (twiddled) rows into the rows `d` (see [`Fft::load`]).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn fused2<const DIRECT: bool, const TW: bool>(
        &self,
        ire: &[f64],
        iim: &[f64],
        ore: &mut [f64],
        oim: &mut [f64],
        d: [usize; 5],
        src: [usize; 5],
        w: [(f64, f64); 5],
    ) {
        let m = self.m;
        let [or0, or1, ..] = Self::rows_mut(ore, &d, m, 2);
        let [oi0, oi1, ..] = Self::rows_mut(oim, &d, m, 2);
        let [ir0, ir1, ..] = Self::rows_in::<DIRECT>(ire, &src, m);
        let [ii0, ii1, ..] = Self::rows_in::<DIRECT>(iim, &src, m);
        for c in 0..m {
            let (t0r, t0i) = Self::load::<DIRECT, TW>(ir0, ii0, or0, oi0, w[0], 0, c);
            let (t1r, t1i) = Self::load::<DIRECT, TW>(ir1, ii1, or1, oi1, w[1], 1, c);
            or0[c] = t0r + t1r;
            oi0[c] = t0i + t1i;
            or1[c] = t0r - t1r;
            oi1[c] = t0i - t1i;
        }
    }

    /// 5-point DFT with the conjugate-pair symmetry (4 real multiplies per output
    /// pair) of the (twiddled) rows into the rows `d` (see [`Fft::load`]).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn fused5<const DIRECT: bool, const TW: bool>(
        &self,
        ire: &[f64],
        iim: &[f64],
        ore: &mut [f64],
        oim: &mut [f64],
        d: [usize; 5],
        src: [usize; 5],
        w: [(f64, f64); 5],
    ) {
        let tau = std::f64::consts::TAU;
        let (c1, c2) = ((tau / 5.0).cos(), (2.0 * tau / 5.0).cos());
        let sg = if self.inverse { -1.0 } else { 1.0 };
        let (s1, s2) = (sg * (tau / 5.0).sin(), sg * (2.0 * tau / 5.0).sin());
        let m = self.m;
        let or = Self::rows_mut(ore, &d, m, 5);
        let oi = Self::rows_mut(oim, &d, m, 5);
        let ir = Self::rows_in::<DIRECT>(ire, &src, m);
        let ii = Self::rows_in::<DIRECT>(iim, &src, m);
        for c in 0..m {
            let t = |q: usize| Self::load::<DIRECT, TW>(ir[q], ii[q], &*or[q], &*oi[q], w[q], q, c);
            let t = [t(0), t(1), t(2), t(3), t(4)];
            let (t0r, t0i) = t[0];
            let (a1r, a1i) = (t[1].0 + t[4].0, t[1].1 + t[4].1);
            let (b1r, b1i) = (t[1].0 - t[4].0, t[1].1 - t[4].1);
            let (a2r, a2i) = (t[2].0 + t[3].0, t[2].1 + t[3].1);
            let (b2r, b2i) = (t[2].0 - t[3].0, t[2].1 - t[3].1);
            or[0][c] = t0r + a1r + a2r;
            oi[0][c] = t0i + a1i + a2i;
            // X1, X4 = t0 + c1 a1 + c2 a2 ∓ i (s1 b1 + s2 b2)
            let (pr, pi) = (t0r + c1 * a1r + c2 * a2r, t0i + c1 * a1i + c2 * a2i);
            let (qr, qi) = (s1 * b1r + s2 * b2r, s1 * b1i + s2 * b2i);
            // −i q = (q_i, −q_r)
            or[1][c] = pr + qi;
            oi[1][c] = pi - qr;
            or[4][c] = pr - qi;
            oi[4][c] = pi + qr;
            // X2, X3 = t0 + c2 a1 + c1 a2 ∓ i (s2 b1 − s1 b2)
            let (pr, pi) = (t0r + c2 * a1r + c1 * a2r, t0i + c2 * a1i + c1 * a2i);
            let (qr, qi) = (s2 * b1r - s1 * b2r, s2 * b1i - s1 * b2i);
            or[2][c] = pr + qi;
            oi[2][c] = pi - qr;
            or[3][c] = pr - qi;
            oi[3][c] = pi + qr;
        }
    }

    /// X_t = Σ_q t_q W_p^{qt} written to rows base + t·s (generic radix).
    #[inline(always)]
    fn butterfly_generic(&self, ore: &mut [f64], oim: &mut [f64], base: usize, s: usize, p: usize) {
        let m = self.m;
        let step_p = self.n_total / p;
        for t in 0..p {
            let dst = (base + t * s) * m;
            let (xr, xi) = (&mut ore[dst..dst + m], &mut oim[dst..dst + m]);
            xr.copy_from_slice(&self.tre[..m]);
            xi.copy_from_slice(&self.tim[..m]);
            for q in 1..p {
                let (wr, wi) = self.w(((q * t) % p) * step_p);
                let (tr, ti) = (&self.tre[q * m..(q + 1) * m], &self.tim[q * m..(q + 1) * m]);
                for c in 0..m {
                    xr[c] += wr * tr[c] - wi * ti[c];
                    xi[c] += wr * ti[c] + wi * tr[c];
                }
            }
        }
    }
}

/// Cholesky L Lᵀ of a dense symmetric matrix (full row-major storage); returns the
/// packed lower triangle (row i: columns 0..=i), or `None` if not positive definite.
fn cholesky_real(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; n * (n + 1) / 2];
    let idx = |i: usize, j: usize| i * (i + 1) / 2 + j;
    for i in 0..n {
        for j in 0..=i {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= l[idx(i, k)] * l[idx(j, k)];
            }
            if i == j {
                if !(s > 0.0 && s.is_finite()) {
                    return None;
                }
                l[idx(i, i)] = s.sqrt();
            } else {
                l[idx(i, j)] = s / l[idx(j, j)];
            }
        }
    }
    Some(l)
}

/// Solves L Lᵀ x = b in place for a packed factor.
fn chol_solve_real(l: &[f64], n: usize, x: &mut [f64]) {
    let mut p = 0;
    for i in 0..n {
        let row = &l[p..p + i];
        let s: f64 = row.iter().zip(&x[..i]).map(|(a, b)| a * b).sum();
        x[i] = (x[i] - s) / l[p + i];
        p += i + 1;
    }
    for i in (0..n).rev() {
        let p = i * (i + 1) / 2;
        let xi = x[i] / l[p + i];
        x[i] = xi;
        for (xk, &a) in x[..i].iter_mut().zip(&l[p..p + i]) {
            *xk -= a * xi;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    fn effective(model: &Model, prescribed: bool) -> Envelope {
        let mut a = model.k.clone();
        a.add_scaled(3.6e8, &model.m);
        a.add_scaled(2.1e4, &model.c);
        if prescribed {
            a.set_identity_row(model.rim_dof);
        }
        a
    }

    /// The DFT block solve equals the envelope Cholesky solve to round-off, in torque
    /// mode (rim coupled into order 0) and slip mode (rim prescribed), for the default
    /// N_c = 100 = 4·5·5 and a prime N_c = 31 (direct-DFT radix).
    #[test]
    fn block_circulant_solve_equals_envelope_solve() {
        for (nc, nw) in [(100usize, 7usize), (31, 3), (48, 4)] {
            let p = Params {
                n_circ: nc,
                n_lat: nw,
                contact_window: 0.9,
                ..Params::default()
            };
            let model = Model::new(&p);
            for prescribed in [false, true] {
                let a = effective(&model, prescribed);
                let mut circ = Circulant::new(&model, &a, prescribed, None).expect("circulant");
                let mut f = a.clone();
                f.factorize().unwrap();
                let b: Vec<f64> = (0..model.ndof)
                    .map(|i| ((i * 7919) % 1013) as f64 - 500.0)
                    .collect();
                let mut x1 = b.clone();
                f.solve_in_place(&mut x1);
                let mut x2 = b.clone();
                circ.solve_in_place(&mut x2);
                let xmax = x1.iter().map(|v| v.abs()).fold(0.0, f64::max);
                let err = x1
                    .iter()
                    .zip(&x2)
                    .map(|(p, q)| (p - q).abs())
                    .fold(0.0, f64::max);
                assert!(
                    err < 1e-10 * xmax,
                    "N_c {nc} prescribed {prescribed}: err {err} vs {xmax}"
                );
            }
        }
    }

    /// `cargo test --release -p tire_fem --lib circulant_timing -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn circulant_timing() {
        let model = Model::new(&Params::default());
        let a = effective(&model, false);
        let t0 = std::time::Instant::now();
        let mut circ = Circulant::new(&model, &a, false, None).unwrap();
        println!("build {:.1} ms", t0.elapsed().as_secs_f64() * 1e3);
        let mut f = a.clone();
        f.factorize().unwrap();
        let b: Vec<f64> = (0..model.ndof).map(|i| (i % 17) as f64).collect();
        let mut x = b.clone();
        let reps = 3000;
        let cpu = || -> f64 {
            std::fs::read_to_string("/proc/thread-self/schedstat")
                .ok()
                .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
                .map_or(0.0, |ns| ns * 1e-9)
        };
        let t = cpu();
        for _ in 0..reps {
            x.copy_from_slice(&b);
            f.solve_in_place(&mut x);
        }
        let te = (cpu() - t) / reps as f64;
        let t = cpu();
        for _ in 0..reps {
            x.copy_from_slice(&b);
            circ.solve_in_place(&mut x);
        }
        let tc = (cpu() - t) / reps as f64;
        let t = cpu();
        for _ in 0..reps {
            circ.fft(false, true);
        }
        let tf = (cpu() - t) / reps as f64;
        println!(
            "CPU time per solve: envelope {:.1} us, circulant {:.1} us (one FFT {:.1} us)",
            te * 1e6,
            tc * 1e6,
            tf * 1e6
        );
    }

    #[test]
    fn non_circulant_matrix_is_rejected() {
        let model = Model::new(&Params::default());
        let mut a = effective(&model, false);
        a.add(30, 30, 1e3);
        assert!(Circulant::new(&model, &a, false, None).is_none());
    }
}
