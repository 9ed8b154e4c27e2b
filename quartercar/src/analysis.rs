//! Closed-form references for the quarter car, independent of the time stepper:
//! undamped eigenfrequencies, frequency responses, the response RMS on an ISO road,
//! and a Welch PSD estimator for checking generated roads.

use nalgebra::Complex;

use crate::params::Params;

/// Undamped eigenfrequencies [Hz] (body mode, wheel-hop mode) from
/// det(K − ω² M) = 0 with M = diag(m1, m2), K = [[ks + kt, −ks], [−ks, ks]].
pub fn undamped_eigenfrequencies(p: &Params) -> (f64, f64) {
    // m1 m2 λ² − (m1 ks + m2 (ks + kt)) λ + kt ks = 0, λ = ω².
    let a = p.m1 * p.m2;
    let b = -(p.m1 * p.ks + p.m2 * (p.ks + p.kt));
    let c = p.kt * p.ks;
    let disc = (b * b - 4.0 * a * c).sqrt();
    let l1 = (-b - disc) / (2.0 * a);
    let l2 = (-b + disc) / (2.0 * a);
    let tau = 2.0 * std::f64::consts::PI;
    (l1.sqrt() / tau, l2.sqrt() / tau)
}

/// Complex amplitudes (Z1, Z2) of the steady response to road q = e^{iωt}.
pub fn road_response(p: &Params, omega: f64) -> (Complex<f64>, Complex<f64>) {
    let iw = Complex::new(0.0, omega);
    let w2 = Complex::new(omega * omega, 0.0);
    let s = Complex::new(p.ks, 0.0) + iw * p.cs; // suspension impedance
    let t = Complex::new(p.kt, 0.0) + iw * p.ct; // tire impedance
    // [ -w² m1 + s + t , -s ] [Z1]   [t]
    // [ -s , -w² m2 + s    ] [Z2] = [0]
    let a11 = -w2 * p.m1 + s + t;
    let a12 = -s;
    let a22 = -w2 * p.m2 + s;
    let det = a11 * a22 - a12 * a12;
    let z1 = t * a22 / det;
    let z2 = -a12 * t / det;
    (z1, z2)
}

/// |H(n)|² of body acceleration per unit road height at spatial frequency n [1/m]
/// and speed v [m/s].
pub fn body_accel_gain2(p: &Params, n: f64, v: f64) -> f64 {
    let omega = 2.0 * std::f64::consts::PI * n * v;
    let (_, z2) = road_response(p, omega);
    (z2 * omega * omega).norm_sqr()
}

/// Expected RMS body acceleration [m/s²] on a road of displacement PSD `gd(n)`
/// over [n_min, n_max]: √(∫ |H(n)|² Gd(n) dn), by composite Simpson with `n` panels.
pub fn body_accel_rms(
    p: &Params,
    v: f64,
    gd: impl Fn(f64) -> f64,
    n_min: f64,
    n_max: f64,
    panels: usize,
) -> f64 {
    let panels = panels.max(2) & !1;
    let h = (n_max - n_min) / panels as f64;
    let f = |n: f64| body_accel_gain2(p, n, v) * gd(n);
    let mut sum = f(n_min) + f(n_max);
    for i in 1..panels {
        let w = if i % 2 == 1 { 4.0 } else { 2.0 };
        sum += w * f(n_min + i as f64 * h);
    }
    (sum * h / 3.0).sqrt()
}

/// In-place radix-2 FFT (length must be a power of two).
pub fn fft(data: &mut [Complex<f64>]) {
    let n = data.len();
    assert!(n.is_power_of_two(), "FFT length {n} is not a power of two");
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            data.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * std::f64::consts::PI / len as f64;
        let w_len = Complex::new(ang.cos(), ang.sin());
        for start in (0..n).step_by(len) {
            let mut w = Complex::new(1.0, 0.0);
            for k in 0..len / 2 {
                let u = data[start + k];
                let v = data[start + k + len / 2] * w;
                data[start + k] = u + v;
                data[start + k + len / 2] = u - v;
                w *= w_len;
            }
        }
        len <<= 1;
    }
}

/// One-sided Welch PSD of `signal` sampled at spacing `dx`: Hann windows of
/// `segment` samples (a power of two), 50 % overlap. Returns (frequencies, PSD).
pub fn welch_psd(signal: &[f64], dx: f64, segment: usize) -> (Vec<f64>, Vec<f64>) {
    let window: Vec<f64> = (0..segment)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / segment as f64).cos())
        .collect();
    let u: f64 = window.iter().map(|w| w * w).sum();
    let mut psd = vec![0.0; segment / 2 + 1];
    let mut count = 0;
    let mut buf = vec![Complex::new(0.0, 0.0); segment];
    let mut start = 0;
    while start + segment <= signal.len() {
        let mean = signal[start..start + segment].iter().sum::<f64>() / segment as f64;
        for i in 0..segment {
            buf[i] = Complex::new((signal[start + i] - mean) * window[i], 0.0);
        }
        fft(&mut buf);
        for (k, p) in psd.iter_mut().enumerate() {
            let scale = if k == 0 || k == segment / 2 { 1.0 } else { 2.0 };
            *p += scale * buf[k].norm_sqr() * dx / u;
        }
        count += 1;
        start += segment / 2;
    }
    for p in &mut psd {
        *p /= count.max(1) as f64;
    }
    let freqs = (0..=segment / 2)
        .map(|k| k as f64 / (segment as f64 * dx))
        .collect();
    (freqs, psd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_eigenfrequencies_match_the_issue() {
        let (f1, f2) = undamped_eigenfrequencies(&Params::default());
        assert!((f1 / 1.070 - 1.0).abs() < 0.005, "body mode {f1} Hz");
        assert!((f2 / 11.44 - 1.0).abs() < 0.005, "wheel-hop mode {f2} Hz");
    }

    #[test]
    fn static_response_is_unity() {
        let (z1, z2) = road_response(&Params::default(), 0.0);
        assert!((z1.re - 1.0).abs() < 1e-12 && (z2.re - 1.0).abs() < 1e-12);
    }

    #[test]
    fn welch_recovers_a_sine_power() {
        let dx = 0.01;
        let n = 1 << 16;
        let amp: f64 = 0.003;
        let f0 = 50.0 / (1024.0 * dx); // on a bin
        let s: Vec<f64> = (0..n)
            .map(|i| amp * (2.0 * std::f64::consts::PI * f0 * i as f64 * dx).cos())
            .collect();
        let (f, p) = welch_psd(&s, dx, 1024);
        let df = f[1] - f[0];
        let power: f64 = p.iter().map(|x| x * df).sum();
        assert!(
            (power / (amp * amp / 2.0) - 1.0).abs() < 0.01,
            "power {power}"
        );
    }
}
