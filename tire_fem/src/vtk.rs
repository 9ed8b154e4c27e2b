//! ParaView output of the tire: legacy VTK POLYDATA frames (binary, big-endian) in a
//! folder, collected in `.pvd` time series.
//!
//! Per frame k (5-digit number) three files:
//! - `tread_k.vtk`: every tread point (one poly-vertex cell) at its tip in the road frame, with
//!   `pressure` [Pa] (normal force / point area), `normal_force` [N] (vertical force on
//!   the road, ≥ 0), `shear_force` [N] (horizontal force of the tread on the road, x/y,
//!   z = 0), `contact_state` (0 free, 1 sticking, 2 sliding) and `rib` (0 = leftmost,
//!   y < 0), both unsigned char;
//! - `belt_k.vtk`: the belt nodes as a quad surface (station × row) with `velocity`
//!   [m/s] in the road frame and `radial_displacement` [m] (belt frame, > 0 outwards);
//! - `field_k.vtk`: the contact grid (STRUCTURED_POINTS at the road base height q, x
//!   fastest, as the `Fx/Fy/Fz` outputs) with the contact `force` on the pavement per
//!   node [N], the nodal `pressure` = −F_z/(dx dy) [Pa] (tributary cell; with the tread
//!   columns 10.5 mm apart on the 5 mm grid it peaks at ≈ 2× the tread pressure) and
//!   the pavement `surface_uz` [m] (apply
//!   "Warp By Scalar" to see the displaced surface).
//!
//! `tread.pvd`, `belt.pvd` and `field.pvd` list the frames with their times; they are
//! kept open and brought up to date at the first frame, every 16 frames, on
//! [`VtkSeries::flush`] and when the series is dropped (appending: O(1) per frame). Positions are written as doubles, point
//! data as floats. A frame is built in a reused buffer and written with one call per
//! file; nothing is done between frames, so a series costs nothing in the step loop
//! except at frame times. I/O errors are [`TireError::Io`] naming the file.

use std::fs::File;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use crate::error::{Result, TireError};
use crate::tire::{BeltNodeState, Tire, TreadPointState};

/// The three series of a frame.
const SERIES: [&str; 3] = ["tread", "belt", "field"];

const PVD_HEAD: &str =
    "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
const PVD_TAIL: &str = "</Collection>\n</VTKFile>\n";

fn io_err(path: &Path, e: std::io::Error) -> TireError {
    TireError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Writes numbered ParaView frames of a [`Tire`] into a folder and keeps the `.pvd`
/// collections current.
#[derive(Debug)]
pub struct VtkSeries {
    dir: PathBuf,
    times: Vec<f64>,
    buf: Vec<u8>,
    tread: Vec<TreadPointState>,
    belt: Vec<BeltNodeState>,
    /// Open `.pvd` files (order of `SERIES`); empty = to be rewritten from `times`.
    pvd: Vec<File>,
    /// Frames listed in the `.pvd` files on disk (the rest is pending).
    listed: usize,
}

/// Pending frames after which the collections are brought up to date.
const FLUSH_EVERY: usize = 16;

impl Drop for VtkSeries {
    fn drop(&mut self) {
        if !self.times.is_empty() {
            let _ = self.flush();
        }
    }
}

impl VtkSeries {
    /// A series in `dir` (created with its parents if missing; an error names the
    /// folder). No file is written before the first frame.
    pub fn new(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
        if !dir.is_dir() {
            return Err(TireError::Io {
                path: dir.display().to_string(),
                message: "not a folder".into(),
            });
        }
        Ok(VtkSeries {
            dir: dir.to_path_buf(),
            times: Vec::new(),
            buf: Vec::new(),
            tread: Vec::new(),
            belt: Vec::new(),
            pvd: Vec::new(),
            listed: 0,
        })
    }

    /// The folder of the series.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Number of frames written (and still listed).
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True before the first frame.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Time of the last listed frame.
    pub fn last_time(&self) -> Option<f64> {
        self.times.last().copied()
    }

    /// Drops the frames later than `t` from the collections (after a rollback of the
    /// simulation); the next frame reuses their numbers and overwrites their files.
    pub fn discard_after(&mut self, t: f64) -> Result<()> {
        let keep = self.times.iter().take_while(|&&s| s <= t).count();
        if keep == self.times.len() {
            return Ok(());
        }
        self.times.truncate(keep);
        if keep < self.listed {
            self.rewrite_pvds()
        } else {
            Ok(())
        }
    }

    /// Writes the three collections from `times` and keeps them open for appending.
    fn rewrite_pvds(&mut self) -> Result<()> {
        self.pvd.clear();
        let mut open = Vec::with_capacity(SERIES.len());
        for name in SERIES {
            let mut s = String::from(PVD_HEAD);
            for (k, t) in self.times.iter().enumerate() {
                s.push_str(&pvd_line(name, k, *t));
            }
            s.push_str(PVD_TAIL);
            let path = self.dir.join(format!("{name}.pvd"));
            let f = File::create(&path)
                .and_then(|mut f| f.write_all(s.as_bytes()).map(|_| f))
                .map_err(|e| io_err(&path, e))?;
            open.push(f);
        }
        self.pvd = open;
        self.listed = self.times.len();
        Ok(())
    }

    /// Writes one frame of the committed state of `tire` at time `t` [s].
    pub fn write(&mut self, t: f64, tire: &Tire) -> Result<()> {
        let k = self.times.len();
        tire.tread_states(&mut self.tread);
        tire.belt_states(&mut self.belt);
        let mut buf = std::mem::take(&mut self.buf);
        tread_vtk(&mut buf, t, &self.tread);
        let mut r = self.write_file(&format!("tread_{k:05}.vtk"), &buf);
        if r.is_ok() {
            belt_vtk(&mut buf, t, &self.belt, tire.model().nc, tire.model().nw);
            r = self.write_file(&format!("belt_{k:05}.vtk"), &buf);
        }
        if r.is_ok() {
            field_vtk(&mut buf, t, tire);
            r = self.write_file(&format!("field_{k:05}.vtk"), &buf);
        }
        self.buf = buf;
        r?;
        self.times.push(t);
        if k == 0 || self.times.len() - self.listed >= FLUSH_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    fn write_file(&self, name: &str, bytes: &[u8]) -> Result<()> {
        let path = self.dir.join(name);
        File::create(&path)
            .and_then(|mut f| f.write_all(bytes))
            .map_err(|e| io_err(&path, e))
    }

    /// Brings the `.pvd` collections up to date with the frames written (they are
    /// updated at the first frame, then every 16 frames, and when the series is
    /// dropped): the closing tags are overwritten by the new lines and written again.
    pub fn flush(&mut self) -> Result<()> {
        if self.listed == self.times.len() && !self.pvd.is_empty() {
            return Ok(());
        }
        if self.pvd.len() != SERIES.len() {
            return self.rewrite_pvds();
        }
        for (name, f) in SERIES.iter().zip(&mut self.pvd) {
            let mut text = String::new();
            for (k, t) in self.times.iter().enumerate().skip(self.listed) {
                text.push_str(&pvd_line(name, k, *t));
            }
            text.push_str(PVD_TAIL);
            let r = f
                .seek(SeekFrom::End(-(PVD_TAIL.len() as i64)))
                .and_then(|_| f.write_all(text.as_bytes()));
            if let Err(e) = r {
                // rewritten from `times` at the next attempt
                self.pvd.clear();
                return Err(io_err(&self.dir.join(format!("{name}.pvd")), e));
            }
        }
        self.listed = self.times.len();
        Ok(())
    }
}

fn pvd_line(name: &str, k: usize, t: f64) -> String {
    format!("<DataSet timestep=\"{t:e}\" part=\"0\" file=\"{name}_{k:05}.vtk\"/>\n")
}

fn header(buf: &mut Vec<u8>, what: &str, t: f64, n: usize) {
    buf.clear();
    buf.extend_from_slice(
        format!(
            "# vtk DataFile Version 3.0\ntirepave tire {what} t = {t:e} s\nBINARY\nDATASET POLYDATA\nPOINTS {n} double\n"
        )
        .as_bytes(),
    );
}

fn points(buf: &mut Vec<u8>, pts: impl Iterator<Item = [f64; 3]>) {
    for p in pts {
        for x in p {
            buf.extend_from_slice(&x.to_be_bytes());
        }
    }
    buf.push(b'\n');
}

fn text(buf: &mut Vec<u8>, s: &str) {
    buf.extend_from_slice(s.as_bytes());
}

fn scalars(buf: &mut Vec<u8>, name: &str, vals: impl Iterator<Item = f64>) {
    text(
        buf,
        &format!("SCALARS {name} float 1\nLOOKUP_TABLE default\n"),
    );
    for v in vals {
        buf.extend_from_slice(&(v as f32).to_be_bytes());
    }
    buf.push(b'\n');
}

fn byte_scalars(buf: &mut Vec<u8>, name: &str, vals: impl Iterator<Item = u8>) {
    text(
        buf,
        &format!("SCALARS {name} unsigned_char 1\nLOOKUP_TABLE default\n"),
    );
    buf.extend(vals);
    buf.push(b'\n');
}

fn vectors(buf: &mut Vec<u8>, name: &str, vals: impl Iterator<Item = [f64; 3]>) {
    text(buf, &format!("VECTORS {name} float\n"));
    for v in vals {
        for x in v {
            buf.extend_from_slice(&(x as f32).to_be_bytes());
        }
    }
    buf.push(b'\n');
}

/// Quads as POLYGONS (4 point indices each).
fn quads(buf: &mut Vec<u8>, q: &[[usize; 4]]) {
    text(buf, &format!("POLYGONS {} {}\n", q.len(), 5 * q.len()));
    for c in q {
        buf.extend_from_slice(&4i32.to_be_bytes());
        for &i in c {
            buf.extend_from_slice(&(i as i32).to_be_bytes());
        }
    }
    buf.push(b'\n');
}

fn tread_vtk(buf: &mut Vec<u8>, t: f64, tread: &[TreadPointState]) {
    let n = tread.len();
    header(buf, "tread points", t, n);
    points(buf, tread.iter().map(|p| p.position));
    // one poly-vertex cell with all points (half the size of n single vertices)
    text(buf, &format!("VERTICES 1 {}\n", n + 1));
    buf.extend_from_slice(&(n as i32).to_be_bytes());
    for i in 0..n {
        buf.extend_from_slice(&(i as i32).to_be_bytes());
    }
    buf.push(b'\n');
    text(buf, &format!("POINT_DATA {n}\n"));
    scalars(
        buf,
        "pressure",
        tread.iter().map(|p| -p.force_on_road[2] / p.area),
    );
    scalars(
        buf,
        "normal_force",
        tread.iter().map(|p| -p.force_on_road[2]),
    );
    vectors(
        buf,
        "shear_force",
        tread
            .iter()
            .map(|p| [p.force_on_road[0], p.force_on_road[1], 0.0]),
    );
    byte_scalars(
        buf,
        "contact_state",
        tread.iter().map(|p| match (p.contact, p.sliding) {
            (false, _) => 0,
            (true, false) => 1,
            (true, true) => 2,
        }),
    );
    byte_scalars(buf, "rib", tread.iter().map(|p| p.rib.min(255) as u8));
}

fn belt_vtk(buf: &mut Vec<u8>, t: f64, belt: &[BeltNodeState], nc: usize, nw: usize) {
    header(buf, "belt nodes", t, belt.len());
    points(buf, belt.iter().map(|b| b.position));
    let mut q = Vec::with_capacity(nc * nw.saturating_sub(1));
    for i in 0..nc {
        let i1 = (i + 1) % nc;
        for j in 0..nw.saturating_sub(1) {
            q.push([i * nw + j, i1 * nw + j, i1 * nw + j + 1, i * nw + j + 1]);
        }
    }
    quads(buf, &q);
    text(buf, &format!("POINT_DATA {}\n", belt.len()));
    vectors(buf, "velocity", belt.iter().map(|b| b.velocity));
    scalars(
        buf,
        "radial_displacement",
        belt.iter().map(|b| b.radial_displacement),
    );
}

fn field_vtk(buf: &mut Vec<u8>, t: f64, tire: &Tire) {
    let g = tire.grid();
    let st = tire.state();
    let uz = tire.surface_uz();
    let (nx, ny) = (g.nx, g.ny);
    let n = nx * ny;
    buf.clear();
    let (x0, y0) = (
        st.x_w - 0.5 * (nx - 1) as f64 * g.dx,
        -0.5 * (ny - 1) as f64 * g.dy,
    );
    text(
        buf,
        &format!(
            "# vtk DataFile Version 3.0\ntirepave tire contact field t = {t:e} s\nBINARY\n\
             DATASET STRUCTURED_POINTS\nDIMENSIONS {nx} {ny} 1\nORIGIN {x0:e} {y0:e} {:e}\n\
             SPACING {:e} {:e} 1\nPOINT_DATA {n}\n",
            st.road_height, g.dx, g.dy
        ),
    );
    let f = &tire.outputs().field;
    vectors(buf, "force", (0..n).map(|i| [f.fx[i], f.fy[i], f.fz[i]]));
    let cell = g.dx * g.dy;
    scalars(buf, "pressure", f.fz.iter().map(|fz| -fz / cell));
    scalars(buf, "surface_uz", (0..n).map(|i| uz.map_or(0.0, |u| u[i])));
}
