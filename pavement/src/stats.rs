//! Contact-force and particle-motion statistics, split as the seeds split them:
//! by phase pair (mastic / coarse aggregate / base), strong versus weak network
//! (normal force above / below the mean, seed 000 Fig. 11), per-decade histograms,
//! and per-layer particle velocities and rotation rates (seed 001).

use dem_engine::{ContactForce, Particles, Vector3};

use crate::specimen::{layer_of, phase_of};

/// Decades of the normal-force histogram: [1e-4, 1e-3), …, [1e3, 1e4) N.
pub const HISTOGRAM_DECADES: usize = 8;
/// Lower edge of the first decade [N].
pub const HISTOGRAM_MIN: f64 = 1e-4;

/// Statistics of one group of contacts.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ForceStats {
    /// Number of contacts.
    pub count: usize,
    /// Sum of normal-force magnitudes [N].
    pub sum: f64,
    /// Largest normal-force magnitude [N].
    pub max: f64,
}

impl ForceStats {
    fn add(&mut self, f: f64) {
        self.count += 1;
        self.sum += f;
        self.max = self.max.max(f);
    }

    /// Mean normal force [N] (0 without contacts).
    pub fn mean(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.sum / self.count as f64
        }
    }
}

/// Particle–particle contact statistics.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactStats {
    /// All particle–particle contacts.
    pub all: ForceStats,
    /// By phase pair (unordered): index [min(phase), max(phase)] of the 3 × 3 table.
    pub by_phase: [[ForceStats; 3]; 3],
    /// Share of contacts in the strong network (normal force > mean).
    pub strong_share: f64,
    /// Share of the total normal force carried by the strong network.
    pub strong_force_share: f64,
    /// Contacts per decade of normal force, [1e-4 · 10^k, 1e-4 · 10^(k+1)) N.
    pub histogram: [usize; HISTOGRAM_DECADES],
}

/// Statistics of the particle–particle contacts; `tag_of(gid)` gives a particle's tag.
pub fn contact_stats(contacts: &[ContactForce], tag_of: impl Fn(u32) -> u32) -> ContactStats {
    let mut s = ContactStats::default();
    let mut normals = Vec::with_capacity(contacts.len());
    for c in contacts {
        let Some(j) = c.j else { continue };
        let fn_ = c.force.dot(&c.normal).abs();
        normals.push(fn_);
        s.all.add(fn_);
        let (a, b) = (
            phase_of(tag_of(c.i)).min(2) as usize,
            phase_of(tag_of(j)).min(2) as usize,
        );
        s.by_phase[a.min(b)][a.max(b)].add(fn_);
        if fn_ >= HISTOGRAM_MIN {
            let k = (fn_ / HISTOGRAM_MIN).log10().floor() as usize;
            if k < HISTOGRAM_DECADES {
                s.histogram[k] += 1;
            }
        }
    }
    let mean = s.all.mean();
    if s.all.count > 0 {
        let strong: Vec<f64> = normals.iter().copied().filter(|&f| f > mean).collect();
        s.strong_share = strong.len() as f64 / s.all.count as f64;
        s.strong_force_share = if s.all.sum > 0.0 {
            strong.iter().sum::<f64>() / s.all.sum
        } else {
            0.0
        };
    }
    s
}

/// Motion of the particles of one layer.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotionStats {
    /// Number of particles.
    pub count: usize,
    /// Root-mean-square velocity components [m/s].
    pub v_rms: [f64; 3],
    /// Largest velocity magnitude [m/s].
    pub v_max: f64,
    /// Root-mean-square rotation-rate components [rad/s].
    pub w_rms: [f64; 3],
}

/// Per-layer motion statistics for layers 0..n_layers.
pub fn motion_stats(p: &Particles, n_layers: usize) -> Vec<MotionStats> {
    let mut out = vec![MotionStats::default(); n_layers];
    for i in 0..p.len() {
        let layer = layer_of(p.tag[i]) as usize;
        let Some(m) = out.get_mut(layer) else {
            continue;
        };
        let (v, w): (Vector3<f64>, Vector3<f64>) = (p.vel[i], p.omega[i]);
        m.count += 1;
        for k in 0..3 {
            m.v_rms[k] += v[k] * v[k];
            m.w_rms[k] += w[k] * w[k];
        }
        m.v_max = m.v_max.max(v.norm());
    }
    for m in &mut out {
        if m.count > 0 {
            for k in 0..3 {
                m.v_rms[k] = (m.v_rms[k] / m.count as f64).sqrt();
                m.w_rms[k] = (m.w_rms[k] / m.count as f64).sqrt();
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::specimen::{Phase, tag};

    fn contact(i: u32, j: u32, f: f64) -> ContactForce {
        ContactForce {
            i,
            j: Some(j),
            wall: None,
            point: Vector3::zeros(),
            normal: Vector3::z(),
            overlap: 1e-6,
            force: Vector3::new(0.3 * f, 0.0, -f),
        }
    }

    #[test]
    fn strong_network_phases_and_histogram_are_counted() {
        // Particles 0, 1 mastic; 2, 3 coarse.
        let tags = [
            tag(0, Phase::Mastic),
            tag(0, Phase::Mastic),
            tag(0, Phase::Coarse),
            tag(0, Phase::Coarse),
        ];
        let contacts = vec![
            contact(0, 1, 1.0),
            contact(0, 2, 2.0),
            contact(2, 3, 9.0),
            contact(1, 3, 0.002),
        ];
        let s = contact_stats(&contacts, |g| tags[g as usize]);
        assert_eq!(s.all.count, 4);
        let mean = (1.0 + 2.0 + 9.0 + 0.002) / 4.0;
        assert!((s.all.mean() - mean).abs() < 1e-12);
        // Only the 9 N contact is above the mean (3.0005 N).
        assert_eq!(s.strong_share, 0.25);
        assert!((s.strong_force_share - 9.0 / (4.0 * mean)).abs() < 1e-12);
        assert_eq!(s.by_phase[0][0].count, 1);
        assert_eq!(s.by_phase[0][1].count, 2);
        assert_eq!(s.by_phase[1][1].count, 1);
        assert_eq!(s.by_phase[1][1].max, 9.0);
        // 0.002 N in [1e-3, 1e-2): decade 1; 1, 2 N in decade 4; 9 N in decade 4.
        assert_eq!(s.histogram[1], 1);
        assert_eq!(s.histogram[4], 3);
    }
}
