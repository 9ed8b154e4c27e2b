#![allow(clippy::needless_range_loop)]
//! Belt vs ring-on-elastic-foundation theory, implemented here independently of the
//! model code from the continuum energy of a Love ring (radius R, per whole width b):
//! U = ½∮[(EA/R)(v′ + w)² + (EI/R³)(v′ − w″)² + p b (w′² − w²) + k_r R w² + k_t R v²] dφ,
//! T = ½∮ ρA R (ẇ² + v̇²) dφ. For w = W cos nφ, v = V sin nφ the stiffness per π is
//! K_WW = EA/R + EI n⁴/R³ + p b (n² − 1) + k_r R, K_WV = EA n/R + EI n³/R³,
//! K_VV = EA n²/R + EI n²/R³ + k_t R, mass ρA R.
use tire_fem::Params;
use tire_fem::model::Model;

struct Ring {
    r: f64,
    ea: f64,
    ei: f64,
    pb: f64,
    kr: f64,
    kt: f64,
    rho_a: f64,
}

impl Ring {
    fn of(p: &Params) -> Self {
        let b = p.tread_width;
        Ring {
            r: p.radius - p.tread_depth,
            ea: p.belt_membrane_circ * b,
            ei: p.belt_bending_circ * b,
            pb: p.pressure * b,
            kr: p.found_radial + p.found_radial_pressure * p.pressure,
            kt: p.found_tangential + p.found_tangential_pressure * p.pressure,
            rho_a: p.belt_areal_mass * b,
        }
    }
    fn k(&self, n: usize) -> [[f64; 3]; 1] {
        let (r, nf) = (self.r, n as f64);
        let kww = self.ea / r
            + self.ei * nf.powi(4) / r.powi(3)
            + self.pb * (nf * nf - 1.0)
            + self.kr * r;
        let kwv = self.ea * nf / r + self.ei * nf.powi(3) / r.powi(3);
        let kvv = self.ea * nf * nf / r + self.ei * nf * nf / r.powi(3) + self.kt * r;
        [[kww, kwv, kvv]]
    }
    /// Lowest (flexural) ω_n [rad/s]; n = 0: breathing mode.
    fn omega(&self, n: usize) -> f64 {
        let m = self.rho_a * self.r;
        if n == 0 {
            return ((self.ea / self.r + self.kr * self.r - self.pb) / m).sqrt();
        }
        let [[a, b, c]] = self.k(n);
        let tr = (a + c) / m;
        let det = (a * c - b * b) / (m * m);
        (0.5 * (tr - (tr * tr - 4.0 * det).sqrt())).sqrt()
    }
    /// Radial deflection w(φ) under an inward point load P at φ = 0 (series).
    fn point_load_w(&self, p: f64, phi: f64) -> f64 {
        let k0 = self.ea / self.r + self.kr * self.r - self.pb;
        let mut w = -p / (2.0 * std::f64::consts::PI * k0);
        for n in 1..20000 {
            let [[a, b, c]] = self.k(n);
            // π K [W, V] = [−P, 0]
            let det = a * c - b * b;
            let wn = -p * c / (std::f64::consts::PI * det);
            w += wn * (n as f64 * phi).cos();
        }
        w
    }
}

fn params(nc: usize) -> Params {
    Params {
        n_circ: nc,
        n_lat: 3,
        contact_window: 0.6_f64.max(4.0 * std::f64::consts::TAU / nc as f64),
        // the lateral–radial sidewall coupling is not part of the ring model
        found_lateral_coupling: 0.0,
        ..Params::default()
    }
}

#[test]
fn belt_modes_match_ring_theory_with_second_order_convergence() {
    let ring = Ring::of(&params(100));
    let meshes = [50usize, 100, 200];
    let mut errs = vec![[0.0; 7]; meshes.len()];
    for (mi, &nc) in meshes.iter().enumerate() {
        let p = params(nc);
        p.validate().unwrap();
        let model = Model::new(&p);
        for n in 0..=6 {
            let w_fem = if n == 0 {
                model.ring_frequencies(0)[0]
            } else {
                model.ring_frequencies(n)[0]
            };
            let w_ref = ring.omega(n);
            errs[mi][n] = (w_fem - w_ref) / w_ref;
            if nc == 100 {
                println!(
                    "n={n}: FEM {:.2} Hz, ring theory {:.2} Hz, rel. err {:+.2e}",
                    w_fem / std::f64::consts::TAU,
                    w_ref / std::f64::consts::TAU,
                    errs[mi][n]
                );
            }
        }
    }
    for n in 0..=6 {
        assert!(
            errs[1][n].abs() < 6e-3,
            "n={n}: error {:.3e} at N=100",
            errs[1][n]
        );
        assert!(
            errs[2][n].abs() < 1.5e-3,
            "n={n}: error {:.3e} at N=200",
            errs[2][n]
        );
        if n >= 2 {
            // second order: halving h divides the error by ~4
            let r1 = errs[0][n] / errs[1][n];
            let r2 = errs[1][n] / errs[2][n];
            println!("n={n}: ratios {r1:.2} {r2:.2}");
            assert!(
                (3.5..4.5).contains(&r1) && (3.5..4.5).contains(&r2),
                "n={n}: ratios {r1} {r2}"
            );
        }
    }
}

#[test]
fn fourier_subspace_is_invariant_so_modes_are_exact_eigenpairs() {
    // K x_n must lie in span{x_W, x_V}: check the residual of the 2×2 eigenvector.
    let p = params(64);
    let model = Model::new(&p);
    let n = 4;
    let (k, m) = model.fourier_matrices(n);
    let lam = model.ring_frequencies(n)[0].powi(2);
    // eigenvector of (K − λM) q = 0
    let q = [-(k[0][1] - lam * m[0][1]), k[0][0] - lam * m[0][0]];
    let mut x = vec![0.0; model.ndof];
    for i in 0..model.nc {
        let phi = i as f64 * model.dphi;
        let er = tire_fem::model::e_r(phi);
        let et = tire_fem::model::e_t(phi);
        for j in 0..model.nw {
            let a = i * model.nw + j;
            for c in [0usize, 2] {
                x[3 * a + c] =
                    q[0] * (n as f64 * phi).cos() * er[c] + q[1] * (n as f64 * phi).sin() * et[c];
            }
        }
    }
    let mut kx = vec![0.0; model.ndof];
    model.k.mul_vec(&x, &mut kx);
    let mut res = 0.0f64;
    let mut scale = 0.0f64;
    for i in 0..model.ndof - 1 {
        let mx = lam * model.mass[i / 3] * x[i];
        res = res.max((kx[i] - mx).abs());
        scale = scale.max(kx[i].abs());
    }
    assert!(res < 1e-9 * scale, "residual {res} vs {scale}");
}

#[test]
fn rigid_ring_vertical_stiffness_is_pi_r_kr_plus_kt() {
    // pure-foundation case: a (nearly) rigid belt on the foundations, rim fixed
    let p = Params {
        belt_membrane_circ: 1e10,
        belt_bending_circ: 1e5,
        belt_membrane_lat: 1e9,
        belt_bending_lat: 1e5,
        belt_shear: 1e9,
        ..params(60)
    };
    let model = Model::new(&p);
    let mut k = model.k.clone();
    k.set_identity_row(model.rim_dof);
    k.factorize().unwrap();
    let mut f = vec![0.0; model.ndof];
    let load = -1000.0;
    for j in 0..model.nw {
        let a = model.node(0, j);
        f[3 * a + 2] = load * model.bw[j] / p.tread_width;
    }
    k.solve_in_place(&mut f);
    let uz: f64 = (0..model.nc * model.nw)
        .map(|a| f[3 * a + 2] * model.mass[a])
        .sum::<f64>()
        / model.belt_mass;
    let k_fem = load / uz;
    let rb = p.radius - p.tread_depth;
    let k_ref = std::f64::consts::PI * rb * (p.kr() + p.kt());
    println!("rigid ring: K_fem = {k_fem:.1} N/m, πR(kr+kt) = {k_ref:.1} N/m");
    assert!((k_fem - k_ref).abs() < 1e-3 * k_ref);
}

#[test]
fn point_load_deflection_matches_ring_series() {
    let ring = Ring::of(&params(100));
    let load = 500.0;
    let mut prev_err: Option<f64> = None;
    for nc in [200usize, 400] {
        let p = params(nc);
        let model = Model::new(&p);
        let mut k = model.k.clone();
        k.set_identity_row(model.rim_dof);
        k.factorize().unwrap();
        let mut f = vec![0.0; model.ndof];
        for j in 0..model.nw {
            let a = model.node(0, j);
            // inward radial load at φ = 0: e_r(0) = (0, 0, −1) → +z
            f[3 * a + 2] = load * model.bw[j] / p.tread_width;
        }
        k.solve_in_place(&mut f);
        let mut err_max = 0.0f64;
        let w0 = ring.point_load_w(load, 0.0);
        for i in [0usize, nc / 8, nc / 4, nc / 2] {
            let phi = i as f64 * model.dphi;
            let er = tire_fem::model::e_r(phi);
            let a = model.node(i as isize, 1);
            let w_fem = f[3 * a] * er[0] + f[3 * a + 2] * er[2];
            let w_ref = ring.point_load_w(load, phi);
            println!(
                "N={nc} φ={phi:.3}: w_fem {:.4e} m, series {:.4e} m",
                w_fem, w_ref
            );
            err_max = err_max.max((w_fem - w_ref).abs() / w0.abs());
        }
        println!("N={nc}: max error / w(0) = {err_max:.2e}");
        assert!(
            err_max < if nc > 300 { 0.004 } else { 0.012 },
            "N={nc}: {err_max}"
        );
        if let Some(e) = prev_err {
            println!("convergence ratio {:.2}", e / err_max);
            assert!(e / err_max > 3.0, "convergence ratio {}", e / err_max);
        }
        prev_err = Some(err_max);
    }
}

#[test]
fn critical_speed_is_above_30_mps_and_matches_ring_formula() {
    let p = Params::default();
    let model = Model::new(&p);
    let (v_fem, n) = model.critical_speed();
    let (v_res, n_res) = model.critical_speed_upto(model.nc / 4);
    // thin-ring limit: v² = min_n [EI n²(n²−1)²/R² + T0 n²(n²−1) + R²(k_r n² + k_t)] / (ρA (n²−1)²)
    let ring = Ring::of(&p);
    let r = ring.r;
    let t0 = ring.pb * r;
    let mut v_ref = f64::INFINITY;
    let mut n_ref = 0;
    for n in 2..200 {
        let nf = n as f64;
        let a = nf * nf - 1.0;
        let v2 = (ring.ei * nf * nf * a * a / (r * r)
            + t0 * nf * nf * a
            + r * r * (ring.kr * nf * nf + ring.kt))
            / (ring.rho_a * a * a);
        if v2.sqrt() < v_ref {
            v_ref = v2.sqrt();
            n_ref = n;
        }
    }
    println!(
        "critical speed: mesh {v_fem:.1} m/s (n = {n}); resolved modes n <= N/4: {v_res:.1} m/s (n = {n_res}); inextensible ring {v_ref:.1} m/s (n = {n_ref})"
    );
    assert!(v_fem > 30.0);
    assert!((v_res - v_ref).abs() < 0.03 * v_ref);
}
