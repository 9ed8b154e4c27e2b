//! Road profiles: ISO 8608 random roads by harmonic superposition, and measured or
//! prescribed profiles, all evaluated as piecewise-linear functions of x.
//!
//! ISO 8608: displacement PSD Gd(n) = Gd(n0) (n/n0)^(−w), n0 = 0.1 cycles/m, w = 2,
//! with the class means Gd(n0) = 16e-6 · 4^k m³ for classes A (k = 0) … H (k = 7).
//! The generated road is q(x) = Σ_i a_i cos(2π n_i x + φ_i), n_i on a uniform grid
//! of N bins over [n_min, n_max], a_i = √(2 Gd(n_i) Δn), φ_i uniform and seeded; its
//! one-sided PSD is Gd(n) in each bin. It is sampled every `dx` metres and linearly
//! interpolated, so that the quarter car can integrate it exactly; the interpolation
//! attenuates the PSD by about (π n dx)²/3 (0.26 % at 2.83 cycles/m for dx = 1 cm).

use serde::{Deserialize, Serialize};

use crate::params::{ParamsError, check};

/// ISO 8608 class mean Gd(n0) [m³] for class index 0 = A … 7 = H.
pub fn iso8608_gd0(class: usize) -> f64 {
    16e-6 * 4f64.powi(class as i32)
}

/// ISO 8608 reference spatial frequency n0 [cycles/m].
pub const N0: f64 = 0.1;
/// ISO 8608 waviness.
pub const WAVINESS: f64 = 2.0;

/// How a road is described.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RoadSpec {
    /// A flat road, q = 0.
    Flat,
    /// An ISO 8608 random road.
    Iso8608 {
        /// Class index 0 = A … 7 = H.
        class: usize,
        /// Seed of the phase generator.
        seed: u64,
        /// Lowest spatial frequency [cycles/m]. Default 0.011 (ISO 8608 band).
        n_min: f64,
        /// Highest spatial frequency [cycles/m]. Default 2.83 (ISO 8608 band).
        n_max: f64,
        /// Number of harmonics. Default 1000.
        harmonics: usize,
        /// Sampling distance [m]. Default 0.01.
        dx: f64,
    },
    /// A piecewise-linear profile through (x, q) points, x strictly increasing;
    /// constant beyond the ends.
    Profile {
        /// Positions [m].
        x: Vec<f64>,
        /// Heights [m].
        q: Vec<f64>,
    },
}

impl RoadSpec {
    /// ISO 8608 road with the default band, harmonics and sampling.
    pub fn iso(class: usize, seed: u64) -> Self {
        RoadSpec::Iso8608 {
            class,
            seed,
            n_min: 0.011,
            n_max: 2.83,
            harmonics: 1000,
            dx: 0.01,
        }
    }

    /// Checks the description.
    pub fn validate(&self) -> Result<(), ParamsError> {
        match self {
            RoadSpec::Flat => Ok(()),
            RoadSpec::Iso8608 {
                class,
                n_min,
                n_max,
                harmonics,
                dx,
                ..
            } => {
                check(
                    "road_class",
                    *class as f64,
                    "",
                    *class < 8,
                    "must be 1 (A) … 8 (H)",
                )?;
                check(
                    "road_n_min",
                    *n_min,
                    "1/m",
                    *n_min > 0.0,
                    "must be positive",
                )?;
                check(
                    "road_n_max",
                    *n_max,
                    "1/m",
                    *n_max > *n_min,
                    "must exceed road_n_min",
                )?;
                check(
                    "road_harmonics",
                    *harmonics as f64,
                    "",
                    (1..=100_000).contains(harmonics),
                    "must be 1 … 100000",
                )?;
                check(
                    "road_dx",
                    *dx,
                    "m",
                    *dx > 0.0 && *dx <= 0.25 / n_max,
                    "must be positive and resolve the shortest wavelength with 4 samples (dx <= 0.25/road_n_max)",
                )
            }
            RoadSpec::Profile { x, q } => {
                check(
                    "road profile",
                    x.len() as f64,
                    "points",
                    x.len() >= 2 && x.len() == q.len(),
                    "needs at least 2 points and as many heights as positions",
                )?;
                for w in x.windows(2) {
                    check(
                        "road profile x",
                        w[1],
                        "m",
                        w[1] > w[0],
                        "positions must increase strictly",
                    )?;
                }
                for &h in q.iter().chain(x.iter()) {
                    check("road profile value", h, "m", true, "must be finite")?;
                }
                Ok(())
            }
        }
    }
}

const CHUNK: usize = 1024;

/// A road ready for evaluation. Samples of an ISO road are generated lazily in chunks
/// (deterministic from the seed), so memory does not grow with the distance driven.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Road {
    spec: RoadSpec,
    /// Harmonic amplitudes, wavenumbers (rad/m) and phases of an ISO road.
    harmonics: Vec<(f64, f64, f64)>,
    /// The two most recently used sample chunks (a step straddling a chunk boundary
    /// reads both), regenerated on demand.
    #[serde(skip)]
    chunks: Vec<(i64, Vec<f64>)>,
}

/// SplitMix64: a tiny, well-tested, seedable generator; enough for road phases.
struct SplitMix64(u64);
impl SplitMix64 {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

impl Road {
    /// Builds a road from a validated description.
    pub fn new(spec: RoadSpec) -> Result<Self, ParamsError> {
        spec.validate()?;
        let harmonics = match &spec {
            RoadSpec::Iso8608 {
                class,
                seed,
                n_min,
                n_max,
                harmonics,
                ..
            } => {
                let gd0 = iso8608_gd0(*class);
                let dn = (n_max - n_min) / *harmonics as f64;
                let mut rng = SplitMix64(*seed);
                (0..*harmonics)
                    .map(|i| {
                        let n = n_min + (i as f64 + 0.5) * dn;
                        let gd = gd0 * (n / N0).powf(-WAVINESS);
                        let amplitude = (2.0 * gd * dn).sqrt();
                        let phase = 2.0 * std::f64::consts::PI * rng.next_f64();
                        (amplitude, 2.0 * std::f64::consts::PI * n, phase)
                    })
                    .collect()
            }
            _ => Vec::new(),
        };
        Ok(Road {
            spec,
            harmonics,
            chunks: Vec::with_capacity(2),
        })
    }

    /// The description.
    pub fn spec(&self) -> &RoadSpec {
        &self.spec
    }

    /// Exact harmonic sum at x (not interpolated), for checks.
    pub fn harmonic_sum(&self, x: f64) -> f64 {
        self.harmonics
            .iter()
            .map(|&(a, k, p)| a * (k * x + p).cos())
            .sum()
    }

    fn sample(&mut self, j: i64) -> f64 {
        let RoadSpec::Iso8608 { dx, .. } = self.spec else {
            return 0.0;
        };
        let c = j.div_euclid(CHUNK as i64);
        let within = j.rem_euclid(CHUNK as i64) as usize;
        if let Some(pos) = self.chunks.iter().position(|(k, _)| *k == c) {
            return self.chunks[pos].1[within];
        }
        // Rotate each harmonic's phasor sample by sample; start exact at the chunk.
        let x0 = (c * CHUNK as i64) as f64 * dx;
        let mut values = if self.chunks.len() == 2 {
            self.chunks.remove(0).1
        } else {
            vec![0.0; CHUNK]
        };
        // Each harmonic y_j = a cos(k x_j + φ) obeys the Chebyshev recurrence
        // y_{j+1} = 2 cos(k dx) y_j − y_{j−1}, started exactly at the chunk; all
        // harmonics advance together in independent lanes so the loop vectorizes.
        const LANES: usize = 8;
        let n = self.harmonics.len().div_ceil(LANES) * LANES;
        let (mut prev, mut cur, mut twice_cos) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (h, &(a, k, p)) in self.harmonics.iter().enumerate() {
            prev[h] = a * (k * (x0 - dx) + p).cos();
            cur[h] = a * (k * x0 + p).cos();
            twice_cos[h] = 2.0 * (k * dx).cos();
        }
        for v in values.iter_mut() {
            let mut lanes = [0.0f64; LANES];
            for ((p, c), t) in prev
                .chunks_exact_mut(LANES)
                .zip(cur.chunks_exact_mut(LANES))
                .zip(twice_cos.chunks_exact(LANES))
            {
                for l in 0..LANES {
                    lanes[l] += c[l];
                    let next = t[l] * c[l] - p[l];
                    p[l] = c[l];
                    c[l] = next;
                }
            }
            *v = lanes.iter().sum();
        }
        let q = values[within];
        self.chunks.push((c, values));
        q
    }

    /// Height q(x) [m] and slope dq/dx of the piece containing x (right-continuous).
    pub fn eval(&mut self, x: f64) -> (f64, f64) {
        match &self.spec {
            RoadSpec::Flat => (0.0, 0.0),
            RoadSpec::Iso8608 { dx, .. } => {
                let dx = *dx;
                // Right-continuous slope; a position within rounding of a grid point
                // counts as on it, so the answer does not depend on round-off.
                let j = (x / dx + 1e-9).floor() as i64;
                let (qa, qb) = (self.sample(j), self.sample(j + 1));
                let slope = (qb - qa) / dx;
                (qa + slope * (x - j as f64 * dx), slope)
            }
            RoadSpec::Profile { x: xs, q } => {
                let n = xs.len();
                if x < xs[0] {
                    return (q[0], 0.0);
                }
                if x >= xs[n - 1] {
                    return (q[n - 1], 0.0);
                }
                let i = xs.partition_point(|&xi| xi <= x) - 1;
                let slope = (q[i + 1] - q[i]) / (xs[i + 1] - xs[i]);
                (q[i] + slope * (x - xs[i]), slope)
            }
        }
    }

    /// The first breakpoint strictly after x (where the slope may change), if any.
    pub fn next_breakpoint(&self, x: f64) -> Option<f64> {
        match &self.spec {
            RoadSpec::Flat => None,
            RoadSpec::Iso8608 { dx, .. } => {
                let next = ((x / dx).floor() + 1.0) * dx;
                // Guard against x sitting a rounding error below a grid point.
                Some(if next - x < 1e-12 * dx {
                    next + dx
                } else {
                    next
                })
            }
            RoadSpec::Profile { x: xs, .. } => xs.iter().copied().find(|&xi| xi > x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_means_follow_iso8608() {
        assert_eq!(iso8608_gd0(0), 16e-6);
        assert!((iso8608_gd0(1) - 64e-6).abs() < 1e-18);
        assert!((iso8608_gd0(7) - 262_144e-6).abs() < 1e-12);
    }

    #[test]
    fn chunked_samples_equal_direct_harmonic_sum() {
        let mut road = Road::new(RoadSpec::iso(1, 7)).unwrap();
        for &x in &[0.0, 0.01, 10.23, 10.24, 123.45, -3.0] {
            let j = (x / 0.01f64).round();
            let (q, _) = road.eval(j * 0.01);
            assert!((q - road.harmonic_sum(j * 0.01)).abs() < 1e-12, "x = {x}");
        }
    }

    #[test]
    fn profile_interpolates_and_holds_ends() {
        let mut road = Road::new(RoadSpec::Profile {
            x: vec![0.0, 1.0, 2.0],
            q: vec![0.0, 0.1, 0.0],
        })
        .unwrap();
        assert_eq!(road.eval(0.5), (0.05, 0.1));
        assert_eq!(road.eval(-1.0), (0.0, 0.0));
        assert_eq!(road.eval(5.0), (0.0, 0.0));
        assert_eq!(road.next_breakpoint(0.5), Some(1.0));
        assert_eq!(road.next_breakpoint(2.0), None);
    }

    #[test]
    fn bad_descriptions_name_the_parameter() {
        let e = RoadSpec::Iso8608 {
            class: 9,
            seed: 0,
            n_min: 0.011,
            n_max: 2.83,
            harmonics: 10,
            dx: 0.01,
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.name, "road_class");
        let e = RoadSpec::Profile {
            x: vec![0.0, 0.0],
            q: vec![0.0, 1.0],
        }
        .validate()
        .unwrap_err();
        assert!(e.to_string().contains("increase"));
    }
}
