//! Modal content per Fourier order: the non-rotating, rim-fixed belt modes of each
//! circumferential order n (eigenvalues of the 21 × 21 order blocks of K and M from the
//! block-circulant decomposition). Tells how many modes a reduced (modal) model per
//! order needs for a frequency band, and the damping ratio the foundation dampers give
//! the lowest mode of each order (`TIRE_PARAMS` JSON overrides the parameters).
//! `cargo run --release -p tire_fem --example order_modes`
use tire_fem::Params;
use tire_fem::circulant::Circulant;
use tire_fem::model::Model;

/// Eigenvalues and eigenvectors (columns of the returned row-major matrix, in the
/// order of the eigenvalues) of a dense symmetric matrix (cyclic Jacobi).
fn eig_sym(mut a: Vec<f64>, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut v = vec![0.0; n * n];
    for i in 0..n {
        v[i * n + i] = 1.0;
    }
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i * n + j] * a[i * n + j])
            .sum();
        let diag: f64 = (0..n).map(|i| a[i * n + i] * a[i * n + i]).sum();
        if off <= 1e-28 * diag {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq.abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k * n + p], a[k * n + q]);
                    a[k * n + p] = c * akp - s * akq;
                    a[k * n + q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p * n + k], a[q * n + k]);
                    a[p * n + k] = c * apk - s * aqk;
                    a[q * n + k] = s * apk + c * aqk;
                }
                for k in 0..n {
                    let (vkp, vkq) = (v[k * n + p], v[k * n + q]);
                    v[k * n + p] = c * vkp - s * vkq;
                    v[k * n + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&i, &j| a[i * n + i].total_cmp(&a[j * n + j]));
    let ev = idx.iter().map(|&i| a[i * n + i]).collect();
    let mut vs = vec![0.0; n * n];
    for (c, &i) in idx.iter().enumerate() {
        for k in 0..n {
            vs[k * n + c] = v[k * n + i];
        }
    }
    (ev, vs)
}

fn main() {
    let mut pv = serde_json::to_value(Params::default()).expect("params");
    if let Ok(s) = std::env::var("TIRE_PARAMS") {
        let o: serde_json::Value = serde_json::from_str(&s).expect("TIRE_PARAMS: JSON");
        for (k, x) in o.as_object().expect("TIRE_PARAMS: object") {
            pv[k] = x.clone();
        }
    }
    let p: Params = serde_json::from_value(pv).expect("TIRE_PARAMS: parameters");
    let model = Model::new(&p);
    let kb = Circulant::order_blocks(&model, &model.k, true, None).expect("K circulant");
    let mb = Circulant::order_blocks(&model, &model.m, true, None).expect("M circulant");
    // foundation dampers c_r, c_t, c_y (the belt-translation damper c_h is not in C)
    let cb = Circulant::order_blocks(&model, &model.c, true, None).expect("C circulant");
    let bands = [500.0, 1000.0, 2000.0, 5000.0];
    let mut totals = [0usize; 4];
    let mut all = 0usize;
    println!(
        "order n: lowest 4 frequencies [Hz] (damping ratio of the foundation dampers \
         φᵀCφ/(2ω φᵀMφ) of the lowest), modes below 0.5 / 1 / 2 / 5 kHz (of 21)"
    );
    for (n, ((k, m), cm)) in kb.iter().zip(&mb).zip(&cb).enumerate() {
        let d = (k.len() as f64).sqrt().round() as usize;
        // M is diagonal per component: A = M^-1/2 K M^-1/2
        let md: Vec<f64> = (0..d).map(|i| m[i * d + i]).collect();
        let a: Vec<f64> = (0..d * d)
            .map(|ij| {
                let (i, j) = (ij / d, ij % d);
                k[ij] / (md[i] * md[j]).sqrt()
            })
            .collect();
        let (ev, vs) = eig_sym(a, d);
        let f: Vec<f64> = ev
            .iter()
            .map(|l| l.max(0.0).sqrt() / std::f64::consts::TAU)
            .collect();
        // lowest mode φ = M^-1/2 y: ζ = φᵀCφ / (2 ω φᵀMφ)
        let phi: Vec<f64> = (0..d).map(|i| vs[i * d] / md[i].sqrt()).collect();
        let ctc: f64 = (0..d)
            .flat_map(|i| (0..d).map(move |j| (i, j)))
            .map(|(i, j)| phi[i] * cm[i * d + j] * phi[j])
            .sum();
        let mtm: f64 = (0..d).map(|i| phi[i] * phi[i] * md[i]).sum();
        let zeta = ctc / (2.0 * (ev[0].max(1e-300)).sqrt() * mtm);
        let counts: Vec<usize> = bands
            .iter()
            .map(|b| f.iter().filter(|x| **x < *b).count())
            .collect();
        for (t, c) in totals.iter_mut().zip(&counts) {
            *t += if n == 0 || 2 * n == model.nc {
                *c
            } else {
                2 * c
            };
        }
        all += if n == 0 || 2 * n == model.nc {
            d
        } else {
            2 * d
        };
        if n <= 12 || n % 5 == 0 {
            println!(
                "n {n:>2}: {:>7.1} ({:>5.1} %) {:>7.1} {:>7.1} {:>7.1}  | {:>2} {:>2} {:>2} {:>2}",
                f[0],
                100.0 * zeta,
                f[1],
                f[2],
                f[3],
                counts[0],
                counts[1],
                counts[2],
                counts[3]
            );
        }
    }
    println!(
        "all orders (real DOFs, cos+sin): {} / {} / {} / {} modes below 0.5 / 1 / 2 / 5 kHz of {all}",
        totals[0], totals[1], totals[2], totals[3]
    );
}
