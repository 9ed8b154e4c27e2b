//! Cell lists with a Verlet skin, half neighbour lists (CSR) and history transfer.
//!
//! A pair (i, j) is stored once, in the row of the particle with the *smaller permanent id*,
//! so the orientation of a pair (and of its vector history) never changes across rebuilds
//! and reorderings. The list holds every pair closer than `R_i + R_j + skin`; it is rebuilt
//! when the largest particle displacement since the last build plus the largest wall
//! displacement exceeds `skin / 2`. At every rebuild the particles are sorted by cell index
//! (Morton order of the cells) so that neighbours are close in memory.

use crate::contact::History;
use crate::particles::{NO_BODY, Particles};
use crate::wall::Wall;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Periodic box description (only the periodic axes use `lo`/`hi`).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct Domain {
    /// lower corner (m)
    pub lo: Vector3<f64>,
    /// upper corner (m)
    pub hi: Vector3<f64>,
    /// periodic flag per axis
    pub periodic: [bool; 3],
}

impl Domain {
    /// Minimum-image correction of a separation vector.
    #[inline]
    pub fn min_image(&self, d: &mut Vector3<f64>) {
        for k in 0..3 {
            if self.periodic[k] {
                let l = self.hi[k] - self.lo[k];
                d[k] -= l * (d[k] / l).round();
            }
        }
    }
    /// True if any axis is periodic.
    #[inline]
    pub fn any_periodic(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }
    /// Wrap a position into the box along periodic axes.
    #[inline]
    pub fn wrap(&self, x: &mut Vector3<f64>) {
        for k in 0..3 {
            if self.periodic[k] {
                let l = self.hi[k] - self.lo[k];
                let s = ((x[k] - self.lo[k]) / l).floor();
                x[k] -= s * l;
            }
        }
    }
}

/// One sphere–wall pair of the wall neighbour list.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct WallPair<H> {
    /// local particle index
    pub p: u32,
    /// wall index
    pub w: u32,
    /// contact history
    pub h: H,
}

/// A slice of the work given to one thread: rows `[row0, row1)` and wall pairs `[w0, w1)`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Default)]
pub struct Chunk {
    /// first row
    pub row0: usize,
    /// one past the last row
    pub row1: usize,
    /// first wall pair
    pub w0: usize,
    /// one past the last wall pair
    pub w1: usize,
}

/// Half neighbour list with per-pair history (part of the saved state).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound(
    serialize = "H: Serialize",
    deserialize = "H: serde::de::DeserializeOwned"
))]
pub struct NeighborList<H> {
    /// CSR row starts (len n+1)
    pub row_start: Vec<u32>,
    /// partner local indices
    pub partner: Vec<u32>,
    /// per-pair contact history
    pub hist: Vec<H>,
    /// sphere–wall pairs with history, sorted by particle
    pub walls: Vec<WallPair<H>>,
    /// positions at the last build
    pub x_ref: Vec<Vector3<f64>>,
    /// wall points at the last build
    pub wall_ref: Vec<Vector3<f64>>,
    /// skin used (m)
    pub skin: f64,
    /// true once built for the current particle set
    pub valid: bool,
    /// thread chunks
    pub chunks: Vec<Chunk>,
    /// one byte per pair: 1 if the pair may have been closed at the last force evaluation
    /// (its history is reset when found open); kept with the state, rebuilt as all-1 when
    /// missing (not serialised)
    #[serde(skip)]
    pub touch: Vec<u8>,
    /// row (local index i) of every pair, derived from `row_start` (not serialised; see
    /// [`NeighborList::ensure_row_of`])
    #[serde(skip)]
    pub(crate) row_of: Vec<u32>,
}

impl<H> Default for NeighborList<H> {
    fn default() -> Self {
        Self {
            row_start: vec![0],
            partner: Vec::new(),
            hist: Vec::new(),
            walls: Vec::new(),
            x_ref: Vec::new(),
            wall_ref: Vec::new(),
            skin: 0.0,
            valid: false,
            chunks: Vec::new(),
            touch: Vec::new(),
            row_of: Vec::new(),
        }
    }
}

impl<H> NeighborList<H> {
    /// Rebuild `row_of` from `row_start` when it does not match the list (after a JSON
    /// round trip or a hand-made list).
    pub(crate) fn ensure_row_of(&mut self) {
        let n = self.row_start.len().saturating_sub(1);
        let ok = self.row_of.len() == self.partner.len()
            && self
                .row_start
                .last()
                .is_some_and(|&e| e as usize == self.partner.len())
            && (n == 0
                || self.partner.is_empty()
                || self.row_of.last().is_some_and(|&r| {
                    let r = r as usize;
                    r < n && self.row_start[r + 1] as usize == self.partner.len()
                }));
        if ok {
            return;
        }
        self.row_of.clear();
        for (i, w) in self.row_start.windows(2).enumerate() {
            let cnt = (w[1].saturating_sub(w[0])) as usize;
            self.row_of.extend(std::iter::repeat_n(i as u32, cnt));
        }
        self.row_of.resize(self.partner.len(), 0);
    }
}

/// Reusable buffers of the builder.
#[derive(Debug, Default)]
pub struct BuildScratch<H> {
    cell: Vec<u32>,
    rank: Vec<u32>,
    count: Vec<u32>,
    start: Vec<u32>,
    order: Vec<u32>,
    cell_members: Vec<u32>,
    old_row_start: Vec<u32>,
    old_partner: Vec<u32>,
    old_hist: Vec<H>,
    old_walls: Vec<WallPair<H>>,
    old_gid: Vec<u32>,
    old_local_of: Vec<u32>,
    tmp_v: Vec<Vector3<f64>>,
    tmp_s: Vec<f64>,
    tmp_u: Vec<u32>,
    tmp_q: Vec<nalgebra::UnitQuaternion<f64>>,
    /// per row range of the parallel list build: (partners, row ends)
    part_bufs: Vec<(Vec<u32>, Vec<u32>)>,
    /// grid dimensions of the cached Morton ranks in `rank`
    rank_dims: [usize; 3],
}

/// Rebuild the neighbour lists; reorders `p` along the cells if `reorder`.
#[allow(clippy::too_many_arguments)]
pub fn rebuild<H: History>(
    p: &mut Particles,
    walls: &[Wall],
    nl: &mut NeighborList<H>,
    sc: &mut BuildScratch<H>,
    skin: f64,
    domain: Option<&Domain>,
    reorder: bool,
    threads: usize,
) -> Result<(), crate::DemError> {
    rebuild_with_pool(p, walls, nl, sc, skin, domain, reorder, threads, None)
}

/// [`rebuild`] with the pair search and the history transfer run in parallel row ranges on
/// `pool` (the list is the same for any pool).
#[allow(clippy::too_many_arguments)]
pub fn rebuild_with_pool<H: History>(
    p: &mut Particles,
    walls: &[Wall],
    nl: &mut NeighborList<H>,
    sc: &mut BuildScratch<H>,
    skin: f64,
    domain: Option<&Domain>,
    reorder: bool,
    threads: usize,
    pool: Option<&rayon::ThreadPool>,
) -> Result<(), crate::DemError> {
    let n = p.len();
    // keep the old list for the history transfer
    let had_old = nl.valid;
    std::mem::swap(&mut sc.old_row_start, &mut nl.row_start);
    std::mem::swap(&mut sc.old_partner, &mut nl.partner);
    std::mem::swap(&mut sc.old_hist, &mut nl.hist);
    std::mem::swap(&mut sc.old_walls, &mut nl.walls);
    sc.old_gid.clear();
    sc.old_gid.extend_from_slice(&p.gid);
    sc.old_local_of.clear();
    sc.old_local_of.extend_from_slice(&p.local_of);

    if let Some(d) = domain {
        for x in p.pos.iter_mut() {
            d.wrap(x);
        }
    }
    // grid
    let rmax = p.radius.iter().cloned().fold(0.0, f64::max);
    let cs = (2.0 * rmax + skin).max(1e-12);
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for x in &p.pos {
        lo = lo.inf(x);
        hi = hi.sup(x);
    }
    if n == 0 {
        lo = Vector3::zeros();
        hi = Vector3::zeros();
    }
    let mut dims = [1usize; 3];
    let mut width = [cs; 3];
    let per = domain.map(|d| d.periodic).unwrap_or([false; 3]);
    for k in 0..3 {
        if per[k] {
            let d = domain.expect("periodic implies domain");
            lo[k] = d.lo[k];
            let l = d.hi[k] - d.lo[k];
            let c = (l / cs).floor() as usize;
            if c < 3 {
                return Err(crate::DemError::PeriodicTooSmall {
                    axis: k,
                    length: l,
                    cells: c,
                    cell: cs,
                });
            }
            dims[k] = c;
            width[k] = l / c as f64;
        } else {
            dims[k] = (((hi[k] - lo[k]) / cs).floor() as usize + 1).max(1);
        }
    }
    // cap the number of cells for sparse systems
    while dims[0] * dims[1] * dims[2] > 8 * n.max(1) + 64 {
        for k in 0..3 {
            if !per[k] && dims[k] > 1 {
                width[k] *= 2.0;
                dims[k] = (((hi[k] - lo[k]) / width[k]).floor() as usize + 1).max(1);
            }
        }
        if (0..3).all(|k| per[k] || dims[k] == 1) {
            break;
        }
    }
    let ncell = dims[0] * dims[1] * dims[2];
    // Morton (Z-order) rank of every cell: neighbouring cells are close in memory (cached
    // while the grid dimensions stay the same)
    if sc.rank_dims != dims || sc.rank.len() != ncell {
        sc.rank_dims = dims;
        sc.rank.clear();
        sc.rank.extend(0..ncell as u32);
        let key = |c: u32| -> u64 {
            let c = c as usize;
            let (x, y, z) = (
                c % dims[0],
                (c / dims[0]) % dims[1],
                c / (dims[0] * dims[1]),
            );
            morton(x as u64, y as u64, z as u64)
        };
        sc.tmp_u.clear();
        sc.tmp_u.extend(0..ncell as u32);
        sc.tmp_u.sort_unstable_by_key(|&c| key(c));
        for (r, &c) in sc.tmp_u.iter().enumerate() {
            sc.rank[c as usize] = r as u32;
        }
    }
    let cell_of = |x: &Vector3<f64>| -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let f = ((x[k] - lo[k]) / width[k]).floor();
            c[k] = if f < 0.0 {
                0
            } else {
                (f as usize).min(dims[k] - 1)
            };
        }
        c
    };
    sc.cell.clear();
    sc.cell.extend(p.pos.iter().map(|x| {
        let c = cell_of(x);
        sc.rank[c[0] + dims[0] * (c[1] + dims[1] * c[2])]
    }));
    // counting sort
    sc.count.clear();
    sc.count.resize(ncell + 1, 0);
    for &c in &sc.cell {
        sc.count[c as usize + 1] += 1;
    }
    for c in 0..ncell {
        sc.count[c + 1] += sc.count[c];
    }
    sc.start.clear();
    sc.start.extend_from_slice(&sc.count);
    sc.order.clear();
    sc.order.resize(n, 0);
    for i in 0..n {
        let c = sc.cell[i] as usize;
        sc.order[sc.count[c] as usize] = i as u32;
        sc.count[c] += 1;
    }
    if reorder {
        p.permute(
            &sc.order,
            &mut sc.tmp_v,
            &mut sc.tmp_s,
            &mut sc.tmp_u,
            &mut sc.tmp_q,
        );
        sc.cell_members.clear();
        sc.cell_members.extend(0..n as u32);
    } else {
        sc.cell_members.clear();
        sc.cell_members.extend_from_slice(&sc.order);
    }
    // build rows, in `parts` contiguous row ranges (in parallel on `pool`), each into its
    // own buffers, then concatenated in order (the list does not depend on `parts`)
    let parts = pool.map_or(1, |pl| pl.current_num_threads()).max(1);
    let mut bufs = std::mem::take(&mut sc.part_bufs);
    bufs.resize_with(parts, Default::default);
    {
        let any_per = per.iter().any(|&b| b);
        let (rank, start, members) = (&sc.rank, &sc.start, &sc.cell_members);
        let pp: &Particles = p;
        let build = |k: usize, out: &mut Vec<u32>, ends: &mut Vec<u32>| {
            out.clear();
            ends.clear();
            for i in n * k / parts..n * (k + 1) / parts {
                let cc3 = cell_of(&pp.pos[i]);
                let (cx, cy, cz) = (cc3[0], cc3[1], cc3[2]);
                let xi = pp.pos[i];
                let ri = pp.radius[i];
                let gi = pp.gid[i];
                let bi = pp.body[i];
                for dz in -1i64..=1 {
                    let Some(z) = nb(cz, dz, dims[2], per[2]) else {
                        continue;
                    };
                    for dy in -1i64..=1 {
                        let Some(y) = nb(cy, dy, dims[1], per[1]) else {
                            continue;
                        };
                        for dx in -1i64..=1 {
                            let Some(x) = nb(cx, dx, dims[0], per[0]) else {
                                continue;
                            };
                            let cc = rank[x + dims[0] * (y + dims[1] * z)] as usize;
                            for &j in &members[start[cc] as usize..start[cc + 1] as usize] {
                                let j = j as usize;
                                if pp.gid[j] <= gi || (bi != NO_BODY && pp.body[j] == bi) {
                                    continue;
                                }
                                let mut d = pp.pos[j] - xi;
                                if any_per && let Some(dm) = domain {
                                    dm.min_image(&mut d);
                                }
                                let cut = ri + pp.radius[j] + skin;
                                if d.norm_squared() < cut * cut {
                                    out.push(j as u32);
                                }
                            }
                        }
                    }
                }
                ends.push(out.len() as u32);
            }
        };
        match pool {
            Some(pl) if parts > 1 => pl.install(|| {
                bufs.par_iter_mut()
                    .enumerate()
                    .for_each(|(k, (out, ends))| build(k, out, ends))
            }),
            _ => {
                for (k, (out, ends)) in bufs.iter_mut().enumerate() {
                    build(k, out, ends);
                }
            }
        }
    }
    nl.row_start.clear();
    nl.row_start.push(0);
    nl.partner.clear();
    for (out, ends) in &bufs {
        let b0 = nl.partner.len() as u32;
        nl.row_start.extend(ends.iter().map(|e| b0 + e));
        nl.partner.extend_from_slice(out);
    }
    sc.part_bufs = bufs;
    // history transfer (same row ranges, each writing its own slice of the histories)
    nl.hist.clear();
    nl.hist.resize(nl.partner.len(), H::default());
    if had_old && !sc.old_hist.is_empty() {
        let mut slices: Vec<(usize, usize, &mut [H])> = Vec::with_capacity(parts);
        let mut rest = &mut nl.hist[..];
        for k in 0..parts {
            let (r0, r1) = (n * k / parts, n * (k + 1) / parts);
            let cut = (nl.row_start[r1] - nl.row_start[r0]) as usize;
            let (h, tail) = rest.split_at_mut(cut);
            slices.push((r0, r1, h));
            rest = tail;
        }
        let (row_start, partner) = (&nl.row_start, &nl.partner);
        let (old_rs, old_part, old_gid, old_hist, old_local) = (
            &sc.old_row_start,
            &sc.old_partner,
            &sc.old_gid,
            &sc.old_hist,
            &sc.old_local_of,
        );
        let gid = &p.gid;
        let transfer = |(r0, r1, h): (usize, usize, &mut [H])| {
            let base = row_start[r0] as usize;
            for i in r0..r1 {
                let oi = old_local[gid[i] as usize] as usize;
                let (o0, o1) = (old_rs[oi] as usize, old_rs[oi + 1] as usize);
                if o0 == o1 {
                    continue;
                }
                for k in row_start[i] as usize..row_start[i + 1] as usize {
                    let gj = gid[partner[k] as usize];
                    for ok in o0..o1 {
                        if old_gid[old_part[ok] as usize] == gj {
                            h[k - base] = old_hist[ok];
                            break;
                        }
                    }
                }
            }
        };
        match pool {
            Some(pl) if parts > 1 => pl.install(|| slices.into_par_iter().for_each(transfer)),
            _ => slices.into_iter().for_each(transfer),
        }
    }
    // wall pairs
    nl.walls.clear();
    for i in 0..n {
        for (w, wall) in walls.iter().enumerate() {
            if wall.distance(&p.pos[i]) < p.radius[i] + skin {
                let mut h = H::default();
                if had_old {
                    let oi = sc.old_local_of[p.gid[i] as usize];
                    if let Ok(pos) = sc
                        .old_walls
                        .binary_search_by(|wp| (wp.p, wp.w).cmp(&(oi, w as u32)))
                    {
                        h = sc.old_walls[pos].h;
                    }
                }
                nl.walls.push(WallPair {
                    p: i as u32,
                    w: w as u32,
                    h,
                });
            }
        }
    }
    nl.x_ref.clear();
    nl.x_ref.extend_from_slice(&p.pos);
    nl.wall_ref.clear();
    nl.wall_ref.extend(walls.iter().map(|w| w.point));
    nl.touch.clear();
    nl.touch.resize(nl.partner.len(), 1);
    nl.row_of.clear();
    nl.ensure_row_of();
    nl.skin = skin;
    nl.valid = true;
    make_chunks(nl, threads);
    Ok(())
}

/// Interleave the low 21 bits of x, y, z (Morton / Z-order key).
fn morton(x: u64, y: u64, z: u64) -> u64 {
    fn spread(mut v: u64) -> u64 {
        v &= 0x1f_ffff;
        v = (v | (v << 32)) & 0x1f00000000ffff;
        v = (v | (v << 16)) & 0x1f0000ff0000ff;
        v = (v | (v << 8)) & 0x100f00f00f00f00f;
        v = (v | (v << 4)) & 0x10c30c30c30c30c3;
        v = (v | (v << 2)) & 0x1249249249249249;
        v
    }
    spread(x) | (spread(y) << 1) | (spread(z) << 2)
}

#[inline]
fn nb(c: usize, d: i64, dim: usize, periodic: bool) -> Option<usize> {
    let v = c as i64 + d;
    if periodic {
        Some(v.rem_euclid(dim as i64) as usize)
    } else if v < 0 || v >= dim as i64 {
        None
    } else {
        Some(v as usize)
    }
}

/// Split rows (balanced by pair count + row count) among `threads` chunks; each chunk also
/// gets the wall pairs of its own spheres.
pub fn make_chunks<H>(nl: &mut NeighborList<H>, threads: usize) {
    let t = threads.max(1);
    let n = nl.row_start.len() - 1;
    let total = nl.partner.len() + 2 * n;
    nl.chunks.clear();
    let mut row = 0usize;
    for c in 0..t {
        let target = total * (c + 1) / t;
        let row0 = row;
        while row < n && (nl.row_start[row + 1] as usize + 2 * (row + 1)) <= target {
            row += 1;
        }
        if c == t - 1 {
            row = n;
        }
        // wall pairs (sorted by particle) go with the chunk that owns their sphere
        let w0 = nl.walls.partition_point(|wp| (wp.p as usize) < row0);
        let w1 = if c == t - 1 {
            nl.walls.len()
        } else {
            nl.walls.partition_point(|wp| (wp.p as usize) < row)
        };
        nl.chunks.push(Chunk {
            row0,
            row1: row,
            w0,
            w1,
        });
    }
}
