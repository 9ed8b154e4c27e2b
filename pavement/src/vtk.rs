//! ParaView output: legacy VTK files of the particles (radius, velocity, displacement,
//! phase, layer) and of the contacts (lines between centres with the normal force), one
//! pair per frame, collected in `particles.pvd` / `contacts.pvd` time series.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use dem_engine::{ContactForce, Particles, Vector3};

use crate::specimen::{layer_of, phase_of};

/// Writes numbered frames into a folder and keeps the `.pvd` collections current.
#[derive(Debug, Clone)]
pub struct VtkSeries {
    dir: PathBuf,
    frames: Vec<(f64, String, String)>,
}

fn io_err(path: &Path, e: std::io::Error) -> String {
    format!("writing {}: {e}", path.display())
}

impl VtkSeries {
    /// A series in `dir` (created if missing).
    pub fn new(dir: &Path) -> Result<Self, String> {
        std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
        Ok(VtkSeries {
            dir: dir.to_path_buf(),
            frames: Vec::new(),
        })
    }

    /// Number of frames written.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// True before the first frame.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// Writes one frame at time `t`: particles (with displacement from `initial`, by
    /// permanent id) and contacts. `reach` is subtracted from the engine's radii (the
    /// cohesion inflation, see [`crate::cohesive`]).
    pub fn write(
        &mut self,
        t: f64,
        p: &Particles,
        reach: f64,
        initial: &[Vector3<f64>],
        contacts: &[ContactForce],
    ) -> Result<(), String> {
        let k = self.frames.len();
        let pname = format!("particles_{k:05}.vtk");
        let cname = format!("contacts_{k:05}.vtk");
        self.write_file(&pname, &particles_vtk(t, p, reach, initial))?;
        self.write_file(&cname, &contacts_vtk(t, p, contacts))?;
        self.frames.push((t, pname, cname));
        self.write_file("particles.pvd", &self.pvd(1))?;
        self.write_file("contacts.pvd", &self.pvd(2))
    }

    fn write_file(&self, name: &str, text: &str) -> Result<(), String> {
        let path = self.dir.join(name);
        let mut f =
            std::io::BufWriter::new(std::fs::File::create(&path).map_err(|e| io_err(&path, e))?);
        f.write_all(text.as_bytes())
            .and_then(|_| f.flush())
            .map_err(|e| io_err(&path, e))
    }

    fn pvd(&self, which: usize) -> String {
        let mut s = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
        );
        for (t, p, c) in &self.frames {
            let file = if which == 1 { p } else { c };
            let _ = writeln!(
                s,
                "<DataSet timestep=\"{t:e}\" part=\"0\" file=\"{file}\"/>"
            );
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        s
    }
}

/// The particles of one frame as legacy VTK polydata (ASCII).
pub fn particles_vtk(t: f64, p: &Particles, reach: f64, initial: &[Vector3<f64>]) -> String {
    let n = p.len();
    let mut s = format!(
        "# vtk DataFile Version 3.0\ntirepave particles t = {t:e} s\nASCII\nDATASET POLYDATA\nPOINTS {n} double\n"
    );
    for x in &p.pos {
        let _ = writeln!(s, "{:e} {:e} {:e}", x.x, x.y, x.z);
    }
    let _ = writeln!(s, "VERTICES {n} {}", 2 * n);
    for i in 0..n {
        let _ = writeln!(s, "1 {i}");
    }
    let _ = writeln!(
        s,
        "POINT_DATA {n}\nSCALARS radius double 1\nLOOKUP_TABLE default"
    );
    for r in &p.radius {
        let _ = writeln!(s, "{:e}", r - reach);
    }
    s.push_str("VECTORS velocity double\n");
    for v in &p.vel {
        let _ = writeln!(s, "{:e} {:e} {:e}", v.x, v.y, v.z);
    }
    s.push_str("VECTORS displacement double\n");
    for i in 0..n {
        let d = initial
            .get(p.gid[i] as usize)
            .map_or(Vector3::zeros(), |x0| p.pos[i] - x0);
        let _ = writeln!(s, "{:e} {:e} {:e}", d.x, d.y, d.z);
    }
    for (name, f) in [("phase", phase_of as fn(u32) -> u32), ("layer", layer_of)] {
        let _ = writeln!(s, "SCALARS {name} int 1\nLOOKUP_TABLE default");
        for &tag in &p.tag {
            let _ = writeln!(s, "{}", f(tag));
        }
    }
    s
}

/// The particle–particle contacts of one frame as lines with the normal force (ASCII).
pub fn contacts_vtk(t: f64, p: &Particles, contacts: &[ContactForce]) -> String {
    let pairs: Vec<(&ContactForce, u32)> = contacts
        .iter()
        .filter_map(|c| c.j.map(|j| (c, j)))
        .collect();
    let m = pairs.len();
    let mut s = format!(
        "# vtk DataFile Version 3.0\ntirepave contacts t = {t:e} s\nASCII\nDATASET POLYDATA\nPOINTS {} double\n",
        2 * m
    );
    for (c, j) in &pairs {
        for x in [p.position(c.i), p.position(*j)] {
            let _ = writeln!(s, "{:e} {:e} {:e}", x.x, x.y, x.z);
        }
    }
    let _ = writeln!(s, "LINES {m} {}", 3 * m);
    for k in 0..m {
        let _ = writeln!(s, "2 {} {}", 2 * k, 2 * k + 1);
    }
    let _ = writeln!(
        s,
        "CELL_DATA {m}\nSCALARS normal_force double 1\nLOOKUP_TABLE default"
    );
    for (c, _) in &pairs {
        let _ = writeln!(s, "{:e}", c.force.dot(&c.normal).abs());
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_and_collections_are_written_with_consistent_counts() {
        let mut p = Particles::default();
        p.add_sphere(Vector3::new(0.0, 0.0, -0.01), 0.01, 2400.0);
        p.add_sphere(Vector3::new(0.019, 0.0, -0.01), 0.01, 2400.0);
        let initial = p.pos.clone();
        let contact = ContactForce {
            i: 0,
            j: Some(1),
            wall: None,
            point: Vector3::new(0.0095, 0.0, -0.01),
            normal: Vector3::x(),
            overlap: 1e-3,
            force: Vector3::new(-5.0, 0.0, 0.0),
        };
        let dir = std::env::temp_dir().join(format!("pavement-vtk-test-{}", std::process::id()));
        let mut series = VtkSeries::new(&dir).unwrap();
        series.write(0.0, &p, 0.0, &initial, &[contact]).unwrap();
        series.write(1e-3, &p, 0.0, &initial, &[]).unwrap();
        let first = std::fs::read_to_string(dir.join("particles_00000.vtk")).unwrap();
        assert!(first.contains("POINTS 2 double") && first.contains("POINT_DATA 2"));
        let lines = std::fs::read_to_string(dir.join("contacts_00000.vtk")).unwrap();
        assert!(lines.contains("LINES 1 3") && lines.contains("5e0"));
        let pvd = std::fs::read_to_string(dir.join("particles.pvd")).unwrap();
        assert_eq!(pvd.matches("<DataSet").count(), 2);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
