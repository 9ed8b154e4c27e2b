//! ParaView output of the tire: legacy VTK POLYDATA frames (binary, big-endian) in a
//! folder, collected in `.pvd` time series.
//!
//! Per frame k (5-digit number) three files:
//! - `tread_k.vtk`: every tread point (vertices) at its tip in the road frame, with
//!   `pressure` [Pa] (normal force / point area), `normal_force` [N] (vertical force on
//!   the road, ≥ 0), `shear_force` [N] (horizontal force of the tread on the road, x/y,
//!   z = 0), `contact_state` (0 free, 1 sticking, 2 sliding) and `rib` (0 = leftmost,
//!   y < 0);
//! - `belt_k.vtk`: the belt nodes as a quad surface (station × row) with `velocity`
//!   [m/s] in the road frame and `radial_displacement` [m] (belt frame, > 0 outwards);
//! - `field_k.vtk`: the contact grid as a quad surface at the road height (base height
//!   plus surface displacement) with the contact `force` on the pavement per node [N]
//!   and `pressure` = −F_z/(dx dy) [Pa].
//!
//! `tread.pvd`, `belt.pvd` and `field.pvd` list the frames with their times; each frame
//! appends one line to them (O(1) per frame). Positions are written as doubles, point
//! data as floats. A frame is built in a reused buffer and written with one call per
//! file; nothing is done between frames, so a series costs nothing in the step loop
//! except at frame times. I/O errors are [`TireError::Io`] naming the file.

use std::fs::{File, OpenOptions};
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
        for name in SERIES {
            let mut s = String::from(PVD_HEAD);
            for (k, t) in self.times.iter().enumerate() {
                s.push_str(&pvd_line(name, k, *t));
            }
            s.push_str(PVD_TAIL);
            let path = self.dir.join(format!("{name}.pvd"));
            std::fs::write(&path, s).map_err(|e| io_err(&path, e))?;
        }
        Ok(())
    }

    /// Writes one frame of the committed state of `tire` at time `t` [s].
    pub fn write(&mut self, t: f64, tire: &Tire) -> Result<()> {
        let k = self.times.len();
        tire.tread_states(&mut self.tread);
        tire.belt_states(&mut self.belt);
        let mut buf = std::mem::take(&mut self.buf);
        let r = (|| {
            tread_vtk(&mut buf, t, &self.tread);
            self.write_file(&format!("tread_{k:05}.vtk"), &buf)?;
            belt_vtk(&mut buf, t, &self.belt, tire.model().nc, tire.model().nw);
            self.write_file(&format!("belt_{k:05}.vtk"), &buf)?;
            field_vtk(&mut buf, t, tire);
            self.write_file(&format!("field_{k:05}.vtk"), &buf)?;
            for name in SERIES {
                self.append_pvd(name, k, t)?;
            }
            Ok(())
        })();
        self.buf = buf;
        r?;
        self.times.push(t);
        Ok(())
    }

    fn write_file(&self, name: &str, bytes: &[u8]) -> Result<()> {
        let path = self.dir.join(name);
        File::create(&path)
            .and_then(|mut f| f.write_all(bytes))
            .map_err(|e| io_err(&path, e))
    }

    /// Appends frame k to `<name>.pvd`: the closing tags are overwritten by the new line
    /// and written again (the file is created at frame 0).
    fn append_pvd(&self, name: &str, k: usize, t: f64) -> Result<()> {
        let path = self.dir.join(format!("{name}.pvd"));
        let line = pvd_line(name, k, t);
        let r = if k == 0 {
            std::fs::write(&path, format!("{PVD_HEAD}{line}{PVD_TAIL}"))
        } else {
            OpenOptions::new()
                .write(true)
                .open(&path)
                .and_then(|mut f| {
                    f.seek(SeekFrom::End(-(PVD_TAIL.len() as i64)))?;
                    f.write_all(format!("{line}{PVD_TAIL}").as_bytes())
                })
        };
        r.map_err(|e| io_err(&path, e))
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

fn int_scalars(buf: &mut Vec<u8>, name: &str, vals: impl Iterator<Item = i32>) {
    text(
        buf,
        &format!("SCALARS {name} int 1\nLOOKUP_TABLE default\n"),
    );
    for v in vals {
        buf.extend_from_slice(&v.to_be_bytes());
    }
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
    text(buf, &format!("VERTICES {n} {}\n", 2 * n));
    for i in 0..n {
        buf.extend_from_slice(&1i32.to_be_bytes());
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
    int_scalars(
        buf,
        "contact_state",
        tread.iter().map(|p| match (p.contact, p.sliding) {
            (false, _) => 0,
            (true, false) => 1,
            (true, true) => 2,
        }),
    );
    int_scalars(buf, "rib", tread.iter().map(|p| p.rib as i32));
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
    header(buf, "contact field", t, n);
    points(
        buf,
        (0..n).map(|i| {
            let (ix, iy) = (i % nx, i / nx);
            [
                st.x_w + (ix as f64 - 0.5 * (nx - 1) as f64) * g.dx,
                (iy as f64 - 0.5 * (ny - 1) as f64) * g.dy,
                st.road_height + uz.map_or(0.0, |u| u[i]),
            ]
        }),
    );
    let mut q = Vec::with_capacity((nx - 1) * (ny - 1));
    for iy in 0..ny - 1 {
        for ix in 0..nx - 1 {
            let i = iy * nx + ix;
            q.push([i, i + 1, i + 1 + nx, i + nx]);
        }
    }
    quads(buf, &q);
    let f = &tire.outputs().field;
    text(buf, &format!("POINT_DATA {n}\n"));
    vectors(buf, "force", (0..n).map(|i| [f.fx[i], f.fy[i], f.fz[i]]));
    let cell = g.dx * g.dy;
    scalars(buf, "pressure", f.fz.iter().map(|fz| -fz / cell));
}
