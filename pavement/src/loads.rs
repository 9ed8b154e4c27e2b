//! Standalone loads: node forces on the contact grid for a uniform pressure on shapes
//! (rectangle, seed 003's twin circular patches) and a force field read from a file.
//!
//! ## Force-field file format (`tirepave force field`, text)
//!
//! ```text
//! # comments start with '#'; blank lines are ignored
//! grid <nx> <ny>            must equal the FMU's grid_nx, grid_ny
//! frame <t>                 time [s] of the frame; frames in increasing time
//! <fx> <fy> <fz>            nx·ny lines per frame, node index iy·nx + ix (x fastest),
//! ...                       force of the tire ON the pavement per node [N]
//! frame <t2>
//! ...
//! ```
//!
//! The field of the latest frame with `t ≤ time` applies (held until the next frame); before
//! the first frame no force. The grid is centred at `load_x0 + load_speed·t` like the other
//! standalone loads. A malformed file is refused at instantiation with the line and reason.

/// A uniform pressure on `shape` (a function of the node offset from the grid centre, true
/// inside) as node forces: pressure × the part of the node's cell inside the shape, by
/// `sub` × `sub` sub-samples (exact for cells entirely in or out).
pub fn pressure_field(
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    pressure: f64,
    sub: usize,
    shape: impl Fn(f64, f64) -> bool,
) -> Vec<f64> {
    let mut fz = vec![0.0; nx * ny];
    for iy in 0..ny {
        for ix in 0..nx {
            let x = (ix as f64 - (nx as f64 - 1.0) / 2.0) * dx;
            let y = (iy as f64 - (ny as f64 - 1.0) / 2.0) * dy;
            let mut inside = 0usize;
            for sy in 0..sub {
                for sx in 0..sub {
                    let px = x + ((sx as f64 + 0.5) / sub as f64 - 0.5) * dx;
                    let py = y + ((sy as f64 + 0.5) / sub as f64 - 0.5) * dy;
                    inside += shape(px, py) as usize;
                }
            }
            fz[iy * nx + ix] = -pressure * dx * dy * inside as f64 / (sub * sub) as f64;
        }
    }
    fz
}

/// Seed 003's twin circular patches: radius `radius`, centres `spacing` apart laterally
/// (y), symmetric about the grid centre.
pub fn twin_circles(radius: f64, spacing: f64) -> impl Fn(f64, f64) -> bool {
    move |x: f64, y: f64| {
        let r2 = radius * radius;
        x * x + (y - 0.5 * spacing).powi(2) < r2 || x * x + (y + 0.5 * spacing).powi(2) < r2
    }
}

/// A force field read from a file (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldFile {
    /// Nodes along x and y.
    pub nx: usize,
    /// Nodes along y.
    pub ny: usize,
    /// Frames: time [s] and (fx, fy, fz) per node [N].
    pub frames: Vec<(f64, [Vec<f64>; 3])>,
}

impl FieldFile {
    /// Parses the text of a field file.
    pub fn parse(text: &str) -> Result<FieldFile, String> {
        let mut grid: Option<(usize, usize)> = None;
        let mut frames: Vec<(f64, [Vec<f64>; 3])> = Vec::new();
        let close =
            |frames: &[(f64, [Vec<f64>; 3])], n: usize, line: usize| -> Result<(), String> {
                match frames.last() {
                    Some((t, f)) if f[0].len() != n => Err(format!(
                        "line {line}: frame at t = {t} s has {} node lines, expected nx·ny = {n}",
                        f[0].len()
                    )),
                    _ => Ok(()),
                }
            };
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let s = raw.split('#').next().unwrap_or("").trim();
            if s.is_empty() {
                continue;
            }
            let words: Vec<&str> = s.split_whitespace().collect();
            match words[0] {
                "grid" => {
                    if grid.is_some() {
                        return Err(format!("line {line}: a second 'grid' line"));
                    }
                    let parse = |w: Option<&&str>| {
                        w.and_then(|w| w.parse::<usize>().ok()).filter(|&v| v > 0)
                    };
                    match (parse(words.get(1)), parse(words.get(2)), words.len()) {
                        (Some(nx), Some(ny), 3) => grid = Some((nx, ny)),
                        _ => {
                            return Err(format!(
                                "line {line}: expected 'grid <nx> <ny>' with positive integers, found '{s}'"
                            ));
                        }
                    }
                }
                "frame" => {
                    let Some((nx, ny)) = grid else {
                        return Err(format!("line {line}: 'frame' before the 'grid' line"));
                    };
                    close(&frames, nx * ny, line)?;
                    let t = match (
                        words.get(1).and_then(|w| w.parse::<f64>().ok()),
                        words.len(),
                    ) {
                        (Some(t), 2) if t.is_finite() => t,
                        _ => {
                            return Err(format!(
                                "line {line}: expected 'frame <time in s>', found '{s}'"
                            ));
                        }
                    };
                    if let Some((t0, _)) = frames.last()
                        && t <= *t0
                    {
                        return Err(format!(
                            "line {line}: frame time {t} s is not after the previous {t0} s"
                        ));
                    }
                    frames.push((t, [Vec::new(), Vec::new(), Vec::new()]));
                }
                _ => {
                    let Some((nx, ny)) = grid else {
                        return Err(format!("line {line}: node forces before the 'grid' line"));
                    };
                    let Some((_, f)) = frames.last_mut() else {
                        return Err(format!(
                            "line {line}: node forces before the first 'frame' line"
                        ));
                    };
                    if f[0].len() == nx * ny {
                        return Err(format!(
                            "line {line}: more than nx·ny = {} node lines in a frame",
                            nx * ny
                        ));
                    }
                    let v: Vec<f64> = words.iter().filter_map(|w| w.parse::<f64>().ok()).collect();
                    if words.len() != 3 || v.len() != 3 {
                        return Err(format!(
                            "line {line}: expected three numbers 'fx fy fz', found '{s}'"
                        ));
                    }
                    if !v.iter().all(|x| x.is_finite() && x.abs() <= 1e7) {
                        return Err(format!(
                            "line {line}: node forces must be finite and at most 1e7 N, found '{s}'"
                        ));
                    }
                    for c in 0..3 {
                        f[c].push(v[c]);
                    }
                }
            }
        }
        let Some((nx, ny)) = grid else {
            return Err("no 'grid <nx> <ny>' line".into());
        };
        if frames.is_empty() {
            return Err("no 'frame <t>' in the file".into());
        }
        close(&frames, nx * ny, text.lines().count())?;
        Ok(FieldFile { nx, ny, frames })
    }

    /// Reads and parses a field file.
    pub fn read(path: &std::path::Path) -> Result<FieldFile, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("force-field file {}: {e}", path.display()))?;
        Self::parse(&text).map_err(|e| format!("force-field file {}: {e}", path.display()))
    }

    /// The field at `time` (latest frame with t ≤ time), or `None` before the first frame.
    pub fn at(&self, time: f64) -> Option<&[Vec<f64>; 3]> {
        let k = self.frames.partition_point(|(t, _)| *t <= time + 1e-12);
        (k > 0).then(|| &self.frames[k - 1].1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twin_circles_carry_their_force_and_a_field_file_round_trips() {
        // Seed 003: 30 kN per patch at 0.8 MPa (R = 0.109 m), centres 0.318 m apart.
        let r = (30e3 / (std::f64::consts::PI * 0.8e6)).sqrt();
        let fz = pressure_field(
            121,
            161,
            0.005,
            0.005,
            0.8e6,
            16,
            twin_circles(r, 2.0 * r + 0.10),
        );
        let total: f64 = fz.iter().sum();
        assert!((total + 60e3).abs() < 0.002 * 60e3, "total {total} N");
        // File: 2 x 2 grid, two frames.
        let text = "# test\ngrid 2 2\nframe 0\n0 0 -1\n0 0 -2\n0 0 -3\n0 0 -4\nframe 1e-3\n1 0 0\n0 1 0\n0 0 1\n0 0 0\n";
        let f = FieldFile::parse(text).unwrap();
        assert_eq!((f.nx, f.ny, f.frames.len()), (2, 2, 2));
        assert!(f.at(-1e-3).is_none());
        assert_eq!(f.at(5e-4).unwrap()[2], vec![-1.0, -2.0, -3.0, -4.0]);
        assert_eq!(f.at(2e-3).unwrap()[0], vec![1.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn malformed_field_files_are_refused_with_the_line() {
        for (text, needle) in [
            ("frame 0\n", "before the 'grid'"),
            ("grid 2 x\n", "line 1"),
            ("grid 1 1\nframe 0\n1 2\n", "three numbers"),
            ("grid 1 1\nframe 0\n1 2 nan\n", "line 3"),
            ("grid 2 1\nframe 0\n1 2 3\n", "expected nx·ny = 2"),
            ("grid 1 1\nframe 1\n0 0 0\nframe 0.5\n0 0 0\n", "not after"),
            ("grid 1 1\nframe 0\n0 0 0\n0 0 0\n", "more than"),
            ("grid 1 1\n", "no 'frame"),
            ("", "no 'grid"),
        ] {
            let e = FieldFile::parse(text).unwrap_err();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }
}
