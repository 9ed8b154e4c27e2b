//! The contact-field grid of `shared/DESIGN.md` and the force/moment-conserving
//! mapping of tread-point forces onto it.
//!
//! The grid has `nx × ny` nodes with spacing `dx, dy`, fixed in the tire frame and
//! centred under the wheel centre at pavement position x_w: node (ix, iy) sits at
//! x = x_w + (ix − (nx−1)/2)·dx, y = (iy − (ny−1)/2)·dy, z = q (the road base height;
//! the pavement surface z = 0 when no road profile is connected). Index
//! `iy·nx + ix` (x fastest). Values are the forces the tire applies **on the
//! pavement** (pavement frame: x rolling, y lateral, z up, so F_z ≤ 0 under load).
//!
//! # Mapping
//! A tread force F at contact point r = (x, y, q + Δz) is spread bilinearly onto the 4
//! nodes of its cell: Σ wₐ = 1 and Σ wₐ rₐ = (x, y, q) reproduce total force and the
//! moment of F about any point, except for the lever Δz (road displacement). That
//! remainder, M = Δz e_z × F = (−Δz F_y, Δz F_x, 0), is added as a self-equilibrated
//! vertical force couple on the same 4 nodes, ΔF_zₐ = α(yₐ − ȳ) + β(xₐ − x̄) with
//! α = M_x/dy², β = −M_y/dx² (Σ ΔF_z = 0, Σ yₐΔF_zₐ = M_x, −Σ xₐΔF_zₐ = M_y). Hence
//! Σ Fₐ = Σ F_k and Σ rₐ × Fₐ = Σ r_k × F_k to round-off.

use serde::{Deserialize, Serialize};

/// Geometry of the contact-field grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactGrid {
    /// Nodes along x (rolling direction).
    pub nx: usize,
    /// Nodes along y (lateral).
    pub ny: usize,
    /// Spacing along x [m].
    pub dx: f64,
    /// Spacing along y [m].
    pub dy: f64,
}

/// Location of a point in a grid cell.
#[derive(Debug, Clone, Copy)]
pub struct CellLoc {
    /// Cell index along x (node ix and ix+1).
    pub ix: usize,
    /// Cell index along y.
    pub iy: usize,
    /// Local coordinate in [0, 1] along x.
    pub sx: f64,
    /// Local coordinate in [0, 1] along y.
    pub sy: f64,
}

impl ContactGrid {
    /// Number of nodes nx·ny.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// `true` if the grid has no nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat index of node (ix, iy).
    #[inline]
    pub fn index(&self, ix: usize, iy: usize) -> usize {
        iy * self.nx + ix
    }

    /// Half-extent (half-length along x, half-width along y) [m].
    #[inline(always)]
    pub fn half_extent(&self) -> (f64, f64) {
        (
            0.5 * (self.nx as f64 - 1.0) * self.dx,
            0.5 * (self.ny as f64 - 1.0) * self.dy,
        )
    }

    /// Position of node (ix, iy) relative to the wheel centre footprint (x − x_w, y).
    pub fn node_offset(&self, ix: usize, iy: usize) -> (f64, f64) {
        (
            (ix as f64 - 0.5 * (self.nx as f64 - 1.0)) * self.dx,
            (iy as f64 - 0.5 * (self.ny as f64 - 1.0)) * self.dy,
        )
    }

    /// Cell containing (x − x_w, y), or `None` outside the grid.
    #[inline]
    pub fn locate(&self, xr: f64, y: f64) -> Option<CellLoc> {
        let gx = xr / self.dx + 0.5 * (self.nx as f64 - 1.0);
        let gy = y / self.dy + 0.5 * (self.ny as f64 - 1.0);
        if !(gx >= 0.0 && gy >= 0.0 && gx <= (self.nx - 1) as f64 && gy <= (self.ny - 1) as f64) {
            return None;
        }
        // gx, gy ≥ 0 here, so truncation is the floor (and avoids a libm call on the
        // x86-64 baseline, which has no SSE4.1 rounding instruction)
        let ix = (gx as usize).min(self.nx - 2);
        let iy = (gy as usize).min(self.ny - 2);
        Some(CellLoc {
            ix,
            iy,
            sx: gx - ix as f64,
            sy: gy - iy as f64,
        })
    }

    /// Bilinear interpolation of a nodal field at (x − x_w, y); 0 outside the grid.
    #[inline]
    pub fn interpolate(&self, field: &[f64], xr: f64, y: f64) -> f64 {
        match self.locate(xr, y) {
            None => 0.0,
            Some(c) => {
                let i00 = self.index(c.ix, c.iy);
                let i10 = i00 + 1;
                let i01 = i00 + self.nx;
                let i11 = i01 + 1;
                (1.0 - c.sx) * (1.0 - c.sy) * field[i00]
                    + c.sx * (1.0 - c.sy) * field[i10]
                    + (1.0 - c.sx) * c.sy * field[i01]
                    + c.sx * c.sy * field[i11]
            }
        }
    }
}

/// Nodal forces on the pavement (N), one value per grid node and component.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactField {
    /// Grid geometry.
    pub grid: ContactGrid,
    /// F_x per node [N].
    pub fx: Vec<f64>,
    /// F_y per node [N].
    pub fy: Vec<f64>,
    /// F_z per node [N] (≤ 0 under load: pushes the pavement down).
    pub fz: Vec<f64>,
}

impl ContactField {
    /// Zero field on `grid`.
    pub fn new(grid: ContactGrid) -> Self {
        let n = grid.len();
        Self {
            grid,
            fx: vec![0.0; n],
            fy: vec![0.0; n],
            fz: vec![0.0; n],
        }
    }

    /// Sets all forces to zero.
    pub fn clear(&mut self) {
        self.fx.iter_mut().for_each(|v| *v = 0.0);
        self.fy.iter_mut().for_each(|v| *v = 0.0);
        self.fz.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Sets the forces of the nodes ix0..=ix1 × iy0..=iy1 to zero (the box a mapping
    /// touched; indices clamped to the grid).
    #[inline(always)]
    pub fn clear_box(&mut self, [ix0, ix1, iy0, iy1]: [usize; 4]) {
        let g = self.grid;
        let (ix1, iy1) = (ix1.min(g.nx - 1), iy1.min(g.ny - 1));
        if ix0 > ix1 {
            return;
        }
        for iy in iy0..=iy1 {
            let r = g.index(ix0, iy)..=g.index(ix1, iy);
            self.fx[r.clone()].iter_mut().for_each(|v| *v = 0.0);
            self.fy[r.clone()].iter_mut().for_each(|v| *v = 0.0);
            self.fz[r].iter_mut().for_each(|v| *v = 0.0);
        }
    }

    /// Adds force `f` (on the pavement) acting at (x − x_w, y, Δz above the grid plane).
    /// Returns `false` if the point lies outside the grid (nothing is added).
    pub fn spread(&mut self, xr: f64, y: f64, dz: f64, f: [f64; 3]) -> bool {
        self.spread_cell(xr, y, dz, f).is_some()
    }

    /// [`ContactField::spread`], returning the cell (ix, iy) whose 4 nodes
    /// (ix..=ix+1 × iy..=iy+1) received the force, or `None` outside the grid.
    #[inline(always)]
    pub fn spread_cell(&mut self, xr: f64, y: f64, dz: f64, f: [f64; 3]) -> Option<(usize, usize)> {
        let g = self.grid;
        let c = g.locate(xr, y)?;
        let i00 = g.index(c.ix, c.iy);
        let w = [
            (1.0 - c.sx) * (1.0 - c.sy),
            c.sx * (1.0 - c.sy),
            (1.0 - c.sx) * c.sy,
            c.sx * c.sy,
        ];
        // (x_a − x̄, y_a − ȳ) of the 4 corners
        let hx = 0.5 * g.dx;
        let hy = 0.5 * g.dy;
        let off = [(-hx, -hy), (hx, -hy), (-hx, hy), (hx, hy)];
        if dz == 0.0 {
            // no lever (rigid road): the couple vanishes
            for (row, q0) in [(i00, 0), (i00 + g.nx, 2)] {
                let (fx, fy, fz) = (
                    &mut self.fx[row..row + 2],
                    &mut self.fy[row..row + 2],
                    &mut self.fz[row..row + 2],
                );
                for t in 0..2 {
                    let q = q0 + t;
                    fx[t] += w[q] * f[0];
                    fy[t] += w[q] * f[1];
                    fz[t] += w[q] * f[2];
                }
            }
            return Some((c.ix, c.iy));
        }
        // couple for the lever dz: M = dz e_z × F = (−dz F_y, dz F_x, 0)
        let mx = -dz * f[1];
        let my = dz * f[0];
        let alpha = mx / (g.dy * g.dy);
        let beta = -my / (g.dx * g.dx);
        // the 4 nodes as two pairs (ix, ix + 1) on the rows iy and iy + 1
        for (row, q0) in [(i00, 0), (i00 + g.nx, 2)] {
            let (fx, fy, fz) = (
                &mut self.fx[row..row + 2],
                &mut self.fy[row..row + 2],
                &mut self.fz[row..row + 2],
            );
            for t in 0..2 {
                let q = q0 + t;
                fx[t] += w[q] * f[0];
                fy[t] += w[q] * f[1];
                fz[t] += w[q] * f[2] + alpha * off[q].1 + beta * off[q].0;
            }
        }
        Some((c.ix, c.iy))
    }

    /// Total force and moment about the point (x_w + px, py, pz) where the grid plane
    /// is at height `z0` and the wheel footprint at `x_w`; positions relative to x_w.
    pub fn totals(&self, z0: f64, about: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let g = self.grid;
        let mut f = [0.0; 3];
        let mut m = [0.0; 3];
        for iy in 0..g.ny {
            for ix in 0..g.nx {
                let k = g.index(ix, iy);
                let (x, y) = g.node_offset(ix, iy);
                let r = [x - about[0], y - about[1], z0 - about[2]];
                let fk = [self.fx[k], self.fy[k], self.fz[k]];
                f[0] += fk[0];
                f[1] += fk[1];
                f[2] += fk[2];
                m[0] += r[1] * fk[2] - r[2] * fk[1];
                m[1] += r[2] * fk[0] - r[0] * fk[2];
                m[2] += r[0] * fk[1] - r[1] * fk[0];
            }
        }
        (f, m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_conserves_force_and_moment_with_lever() {
        let grid = ContactGrid {
            nx: 11,
            ny: 9,
            dx: 0.01,
            dy: 0.012,
        };
        let mut field = ContactField::new(grid);
        let pts = [
            (0.0123, -0.021, 0.0004, [12.0, -3.0, -150.0]),
            (-0.031, 0.017, -0.0011, [-5.0, 7.5, -90.0]),
            (0.049, 0.0479, 0.0, [0.5, 0.1, -10.0]),
        ];
        let about = [0.003, -0.004, -0.3];
        let mut f_ref = [0.0; 3];
        let mut m_ref = [0.0; 3];
        for &(x, y, dz, f) in &pts {
            assert!(field.spread(x, y, dz, f));
            let r = [x - about[0], y - about[1], dz - about[2]];
            for c in 0..3 {
                f_ref[c] += f[c];
            }
            m_ref[0] += r[1] * f[2] - r[2] * f[1];
            m_ref[1] += r[2] * f[0] - r[0] * f[2];
            m_ref[2] += r[0] * f[1] - r[1] * f[0];
        }
        let (f, m) = field.totals(0.0, about);
        for c in 0..3 {
            assert!((f[c] - f_ref[c]).abs() < 1e-12, "force {c}");
            assert!(
                (m[c] - m_ref[c]).abs() < 1e-12,
                "moment {c}: {} vs {}",
                m[c],
                m_ref[c]
            );
        }
        assert!(!field.spread(0.2, 0.0, 0.0, [1.0; 3]));
    }

    #[test]
    fn interpolation_is_exact_for_bilinear_fields() {
        let grid = ContactGrid {
            nx: 5,
            ny: 4,
            dx: 0.02,
            dy: 0.03,
        };
        let mut f = vec![0.0; grid.len()];
        for iy in 0..grid.ny {
            for ix in 0..grid.nx {
                let (x, y) = grid.node_offset(ix, iy);
                f[grid.index(ix, iy)] = 1.0 + 2.0 * x - 3.0 * y + 5.0 * x * y;
            }
        }
        let (x, y) = (0.013, -0.021);
        let v = grid.interpolate(&f, x, y);
        assert!((v - (1.0 + 2.0 * x - 3.0 * y + 5.0 * x * y)).abs() < 1e-13);
        assert_eq!(grid.interpolate(&f, 1.0, 0.0), 0.0);
    }
}
