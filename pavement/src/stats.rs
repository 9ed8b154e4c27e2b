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
        if let Some(k) = decade(fn_) {
            s.histogram[k] += 1;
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

/// Most layers a specimen has (seed 001: four); per-layer outputs have this many slots.
pub const MAX_LAYERS: usize = 4;

/// Unordered phase pairs in output order: mastic–mastic, mastic–coarse, coarse–coarse,
/// mastic–base, coarse–base, base–base.
pub const PHASE_PAIRS: [(usize, usize); 6] = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)];

/// Index of the unordered phase pair (a, b) in [`PHASE_PAIRS`].
pub fn phase_pair_index(a: usize, b: usize) -> usize {
    let (a, b) = (a.min(b).min(2), a.max(b).min(2));
    PHASE_PAIRS
        .iter()
        .position(|&p| p == (a, b))
        .expect("every pair of phases 0..=2 is listed")
}

/// Decade of a force in the histograms: [1e-4 · 10^k, 1e-4 · 10^(k+1)) N, `None` outside.
fn decade(f: f64) -> Option<usize> {
    if f < HISTOGRAM_MIN {
        return None;
    }
    let k = (f / HISTOGRAM_MIN).log10().floor() as usize;
    (k < HISTOGRAM_DECADES).then_some(k)
}

/// Contact statistics of one layer, split as seed 002 splits them (Table 4, Figs. 5–7):
/// normal and tangential force magnitudes by phase pair, and their histograms.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LayerContactStats {
    /// Normal-force magnitude statistics by phase pair ([`PHASE_PAIRS`] order).
    pub normal: [ForceStats; 6],
    /// Tangential-force magnitude statistics by phase pair.
    pub tangential: [ForceStats; 6],
    /// Contacts per decade of normal force.
    pub normal_histogram: [usize; HISTOGRAM_DECADES],
    /// Contacts per decade of tangential force.
    pub tangential_histogram: [usize; HISTOGRAM_DECADES],
    /// Normal-force statistics of the bonds inside one coarse aggregate (bonded clusters,
    /// `AggregateModel::BondedCluster`; with rigid clumps, as in PFC, an aggregate has no
    /// contacts inside and this stays empty): kept out of everything above.
    pub internal: ForceStats,
    /// Tangential-force statistics of the same bonds inside one aggregate.
    pub internal_tangential: ForceStats,
}

/// Per-layer contact statistics for layers 0..n_layers (0 = top). A contact belongs to
/// the layer of its two particles; one across an interface counts in the upper layer
/// (the smaller index), and contacts of layers ≥ n_layers are left out. Contacts
/// between two particles of one aggregate (`cluster_of` equal and not `u32::MAX`) are
/// counted apart in [`LayerContactStats::internal`].
pub fn layer_contact_stats(
    contacts: &[ContactForce],
    tag_of: impl Fn(u32) -> u32,
    cluster_of: impl Fn(u32) -> u32,
    n_layers: usize,
) -> Vec<LayerContactStats> {
    let mut out = vec![LayerContactStats::default(); n_layers];
    for c in contacts {
        let Some(j) = c.j else { continue };
        let (ti, tj) = (tag_of(c.i), tag_of(j));
        let layer = layer_of(ti).min(layer_of(tj)) as usize;
        let Some(s) = out.get_mut(layer) else {
            continue;
        };
        let fn_signed = c.force.dot(&c.normal);
        let fn_ = fn_signed.abs();
        let cluster = cluster_of(c.i);
        let ft = (c.force - c.normal * fn_signed).norm();
        if cluster != u32::MAX && cluster == cluster_of(j) {
            s.internal.add(fn_);
            s.internal_tangential.add(ft);
            continue;
        }
        let pair = phase_pair_index(phase_of(ti) as usize, phase_of(tj) as usize);
        s.normal[pair].add(fn_);
        s.tangential[pair].add(ft);
        if let Some(k) = decade(fn_) {
            s.normal_histogram[k] += 1;
        }
        if let Some(k) = decade(ft) {
            s.tangential_histogram[k] += 1;
        }
    }
    out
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

    #[test]
    fn layers_split_contacts_by_phase_pair_with_normal_and_tangential_parts() {
        // 0, 1 mastic and 2 coarse in layer 0; 3 coarse in layer 1; 4 base in layer 3.
        let tags = [
            tag(0, Phase::Mastic),
            tag(0, Phase::Mastic),
            tag(0, Phase::Coarse),
            tag(1, Phase::Coarse),
            tag(3, Phase::Base),
        ];
        // contact(): normal part f, tangential part 0.3 f
        let contacts = vec![
            contact(0, 1, 1.0),
            contact(1, 2, 20.0),
            contact(2, 3, 5.0), // interface 0–1: counts in layer 0
            contact(3, 4, 0.5), // interface 1–3: layer 1, coarse–base
        ];
        // 2 and 5 are one aggregate: their bond is internal
        let clusters = [u32::MAX, u32::MAX, 7, u32::MAX, u32::MAX, 7];
        let tags = [
            tags[0],
            tags[1],
            tags[2],
            tags[3],
            tags[4],
            tag(0, Phase::Coarse),
        ];
        let mut contacts = contacts;
        contacts.push(contact(2, 5, 50.0));
        let s = layer_contact_stats(&contacts, |g| tags[g as usize], |g| clusters[g as usize], 2);
        assert_eq!(s[0].internal.count, 1);
        assert_eq!(s[0].internal.max, 50.0);
        assert_eq!(s.len(), 2);
        let mm = phase_pair_index(0, 0);
        let mc = phase_pair_index(1, 0);
        let cc = phase_pair_index(1, 1);
        let cb = phase_pair_index(2, 1);
        assert_eq!((mm, mc, cc, cb), (0, 1, 2, 4));
        assert_eq!(s[0].normal[mm].count, 1);
        assert_eq!(s[0].normal[mc].max, 20.0);
        assert_eq!(s[0].normal[cc].count, 1);
        assert!((s[0].tangential[mc].max - 6.0).abs() < 1e-12);
        assert!((s[0].tangential[cc].sum - 1.5).abs() < 1e-12);
        assert_eq!(s[1].normal[cb].count, 1);
        assert_eq!(s[1].normal.iter().map(|f| f.count).sum::<usize>(), 1);
        // layer 0: normal 1, 20, 5 N -> decades 4, 5, 4; tangential 0.3, 6, 1.5 N -> 3, 4, 4
        assert_eq!(s[0].normal_histogram[4], 2);
        assert_eq!(s[0].normal_histogram[5], 1);
        assert_eq!(s[0].tangential_histogram[3], 1);
        assert_eq!(s[0].tangential_histogram[4], 2);
    }
}
