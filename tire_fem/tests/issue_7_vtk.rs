//! ParaView frames of the tire (issue 7): the files of a braking, rolling tire parse
//! back (own legacy-VTK reader below) with the right counts and the same forces as the
//! outputs; the collections list the frames; a bad folder is a named error.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use tire_fem::{DriveMode, Inputs, Params, Tire, TireError, VtkSeries};

/// A parsed legacy-VTK POLYDATA file (binary, big-endian).
#[derive(Debug, Default)]
struct Vtk {
    title: String,
    points: Vec<[f64; 3]>,
    /// Cell section name → (cells, index list).
    cells: HashMap<String, (usize, Vec<i32>)>,
    /// Point-data arrays (vectors flattened, 3 per point).
    data: HashMap<String, Vec<f64>>,
    /// STRUCTURED_POINTS geometry.
    dims: [usize; 3],
    origin: [f64; 3],
    spacing: [f64; 3],
}

fn parse(path: &Path) -> Vtk {
    let b = std::fs::read(path).unwrap();
    let mut pos = 0usize;
    let line = |pos: &mut usize| -> String {
        let end = b[*pos..].iter().position(|&c| c == b'\n').unwrap() + *pos;
        let s = String::from_utf8(b[*pos..end].to_vec()).unwrap();
        *pos = end + 1;
        s
    };
    assert_eq!(line(&mut pos), "# vtk DataFile Version 3.0");
    let mut v = Vtk {
        title: line(&mut pos),
        ..Vtk::default()
    };
    assert_eq!(line(&mut pos), "BINARY");
    let dataset = line(&mut pos);
    assert!(
        dataset == "DATASET POLYDATA" || dataset == "DATASET STRUCTURED_POINTS",
        "{dataset}"
    );
    let mut n = 0usize;
    let f32s = |b: &[u8], at: usize, k: usize| -> Vec<f64> {
        (0..k)
            .map(|i| f32::from_be_bytes(b[at + 4 * i..at + 4 * i + 4].try_into().unwrap()) as f64)
            .collect()
    };
    while pos < b.len() {
        let l = line(&mut pos);
        let w: Vec<&str> = l.split_whitespace().collect();
        match w[0] {
            "POINTS" => {
                n = w[1].parse().unwrap();
                assert_eq!(w[2], "double");
                v.points = (0..n)
                    .map(|i| {
                        std::array::from_fn(|c| {
                            let at = pos + 8 * (3 * i + c);
                            f64::from_be_bytes(b[at..at + 8].try_into().unwrap())
                        })
                    })
                    .collect();
                pos += 24 * n;
            }
            "VERTICES" | "POLYGONS" => {
                let (cells, size): (usize, usize) = (w[1].parse().unwrap(), w[2].parse().unwrap());
                let idx = (0..size)
                    .map(|i| {
                        i32::from_be_bytes(b[pos + 4 * i..pos + 4 * i + 4].try_into().unwrap())
                    })
                    .collect();
                pos += 4 * size;
                v.cells.insert(w[0].to_string(), (cells, idx));
            }
            "DIMENSIONS" => {
                n = w[1..].iter().map(|d| d.parse::<usize>().unwrap()).product();
                v.dims = [1, 2, 3].map(|i| w[i].parse().unwrap());
            }
            "ORIGIN" => v.origin = [1, 2, 3].map(|i| w[i].parse().unwrap()),
            "SPACING" => v.spacing = [1, 2, 3].map(|i| w[i].parse().unwrap()),
            "POINT_DATA" => assert_eq!(w[1].parse::<usize>().unwrap(), n),
            "SCALARS" => {
                assert_eq!(line(&mut pos), "LOOKUP_TABLE default");
                let vals = match w[2] {
                    "float" => f32s(&b, pos, n),
                    "unsigned_char" => b[pos..pos + n].iter().map(|&c| c as f64).collect(),
                    t => panic!("type {t}"),
                };
                pos += if w[2] == "float" { 4 * n } else { n };
                v.data.insert(w[1].to_string(), vals);
            }
            "VECTORS" => {
                assert_eq!(w[2], "float");
                v.data.insert(w[1].to_string(), f32s(&b, pos, 3 * n));
                pos += 12 * n;
            }
            "" => {}
            k => panic!("unexpected section {k} in {}", path.display()),
        }
        // every binary block ends with a newline
        if pos < b.len() && b[pos] == b'\n' {
            pos += 1;
        }
    }
    v
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tire-vtk-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn rolling(mode: DriveMode, slip: f64) -> (Tire, Inputs<'static>) {
    let p = Params::default();
    let inp = Inputs {
        hub_z: p.radius - 0.0319,
        speed: 10.0,
        drive_mode: mode,
        slip,
        ..Inputs::default()
    };
    let mut tire = Tire::new(p).unwrap();
    tire.initialize(&inp).unwrap();
    (tire, inp)
}

#[test]
fn braking_frames_parse_back_with_the_outputs_forces() {
    let (mut tire, inp) = rolling(DriveMode::Slip, -0.02);
    let dir = temp_dir("brake");
    let mut series = VtkSeries::new(&dir).unwrap();
    for _ in 0..20 {
        tire.advance(1e-4, &inp).unwrap();
    }
    series.write(2e-3, &tire).unwrap();
    let m = tire.model();
    let (nc, nw, ntread) = (m.nc, m.nw, m.tread.len());
    let out = tire.outputs().clone();

    let tread = parse(&dir.join("tread_00000.vtk"));
    assert!(tread.title.contains("t = 2e-3"), "{}", tread.title);
    assert_eq!(tread.points.len(), ntread);
    assert_eq!(tread.cells["VERTICES"].0, 1);
    let verts = &tread.cells["VERTICES"].1;
    assert_eq!(verts[0] as usize, ntread);
    assert!(verts[1..].iter().enumerate().all(|(i, &v)| v as usize == i));
    let state = &tread.data["contact_state"];
    let in_contact = state.iter().filter(|&&s| s > 0.0).count();
    assert_eq!(in_contact, out.contact_points);
    let sliding = state.iter().filter(|&&s| s == 2.0).count();
    assert!(
        sliding > 0 && sliding < in_contact,
        "k = -0.02: a sticking front and a sliding rear ({sliding} of {in_contact})"
    );
    let nf = &tread.data["normal_force"];
    let total: f64 = nf.iter().sum();
    assert!(
        (total + out.contact_force[2]).abs() < 1e-5 * out.contact_force[2].abs(),
        "Σ normal force {total} vs contact_fz {}",
        out.contact_force[2]
    );
    let shear = &tread.data["shear_force"];
    let fx: f64 = (0..ntread).map(|i| shear[3 * i]).sum();
    assert!(
        (fx - out.contact_force[0]).abs() < 1e-4 * out.contact_force[2].abs(),
        "Σ shear x {fx} vs contact_fx {}",
        out.contact_force[0]
    );
    assert!(fx > 0.05 * total, "braking pulls the road forward: {fx} N");
    let mut cone = 0.0f64;
    for i in 0..ntread {
        let p = tread.points[i];
        if state[i] > 0.0 {
            // in contact: on the flat road, under the wheel
            assert!(p[2].abs() < 1e-12 && (p[0] - out.x_w).abs() < 0.15, "{p:?}");
            let pr = tread.data["pressure"][i];
            assert!(pr > 0.0 && pr < 2e6, "pressure {pr}");
            let fh = shear[3 * i].hypot(shear[3 * i + 1]);
            cone = cone.max(fh / (0.8 * nf[i]));
        } else {
            assert!(p[2] > -1e-12, "a free tip is above the road: {p:?}");
            assert_eq!(nf[i], 0.0);
        }
        let rib = tread.data["rib"][i];
        assert!((0.0..5.0).contains(&rib));
        // rib 0 is on the left (y < 0), rib 4 on the right
        assert!((rib - 2.0) * p[1] >= 0.0, "rib {rib} at y = {}", p[1]);
    }
    // sliding points lie on the Coulomb cone |F_h| = μN (exact return mapping; the
    // file holds floats)
    assert!((cone - 1.0).abs() < 1e-6, "max |F_h|/μN = {cone}");
    let belt = parse(&dir.join("belt_00000.vtk"));
    // free tips lie on the tread surface: the top tip is a tread depth above the top
    // belt node, which is pushed out by the flattening below (ring theory) by w_top
    let top = tread.points.iter().map(|p| p[2]).fold(f64::MIN, f64::max);
    let (itop, btop) = belt
        .points
        .iter()
        .enumerate()
        .max_by(|a, b| a.1[2].total_cmp(&b.1[2]))
        .unwrap();
    assert!(
        (top - btop[2] - 0.009).abs() < 5e-4,
        "top tip {top}, belt {btop:?}"
    );
    let w_top = belt.data["radial_displacement"][itop];
    assert!(
        (btop[2] - (inp.hub_z + 0.302 + w_top)).abs() < 1e-4 && w_top > 0.0,
        "top belt node {btop:?}, w = {w_top}"
    );
    assert_eq!(belt.points.len(), nc * nw);
    assert_eq!(belt.cells["POLYGONS"].0, nc * (nw - 1));
    assert_eq!(belt.cells["POLYGONS"].1.len(), 5 * nc * (nw - 1));
    assert_eq!(belt.data["velocity"].len(), 3 * nc * nw);

    let field = parse(&dir.join("field_00000.vtk"));
    let g = tire.grid();
    assert_eq!(field.dims, [g.nx, g.ny, 1]);
    assert!((field.origin[0] - (out.x_w - 0.2)).abs() < 1e-12 && field.origin[2] == 0.0);
    assert!((field.origin[1] + 0.1).abs() < 1e-12, "{:?}", field.origin);
    assert_eq!(field.spacing[..2], [g.dx, g.dy]);
    assert!(field.data["surface_uz"].iter().all(|&u| u == 0.0));
    // nodal pressure on the tributary cell dx·dy integrates to the load
    let load: f64 = field.data["pressure"].iter().sum::<f64>() * g.dx * g.dy;
    assert!(
        (load + out.contact_force[2]).abs() < 1e-5 * load,
        "{load} vs {:?}",
        out.contact_force
    );
    let fz: f64 = (0..g.nx * g.ny)
        .map(|i| field.data["force"][3 * i + 2])
        .sum();
    let want: f64 = out.field.fz.iter().sum();
    assert!((fz - want).abs() < 1e-5 * want.abs(), "{fz} vs {want}");
    let pvd = std::fs::read_to_string(dir.join("tread.pvd")).unwrap();
    assert!(pvd.contains("file=\"tread_00000.vtk\"") && pvd.ends_with("</VTKFile>\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn belt_velocity_is_in_the_road_frame() {
    let (mut tire, inp) = rolling(DriveMode::Torque, 0.0);
    for _ in 0..10 {
        tire.advance(1e-4, &inp).unwrap();
    }
    let mut belt = Vec::new();
    tire.belt_states(&mut belt);
    let top = belt
        .iter()
        .max_by(|a, b| a.position[2].total_cmp(&b.position[2]))
        .unwrap();
    let bottom = belt
        .iter()
        .min_by(|a, b| a.position[2].total_cmp(&b.position[2]))
        .unwrap();
    // rolling without slip: the top moves at ≈ v (1 + R_b/r_w) ≈ 2v, the flattened
    // bottom (under the patch) nearly stands still
    assert!(
        (top.velocity[0] / inp.speed - 1.99).abs() < 0.03,
        "top {:?}",
        top.velocity
    );
    assert!(
        bottom.velocity[0].abs() < 0.05 * inp.speed,
        "bottom {:?}",
        bottom.velocity
    );
    assert!(bottom.radial_displacement < -0.01, "{bottom:?}");
}

#[test]
fn collections_list_the_frames_and_drop_them_after_a_rollback() {
    let (mut tire, inp) = rolling(DriveMode::Torque, 0.0);
    let dir = temp_dir("pvd");
    let mut series = VtkSeries::new(&dir.join("a/b")).unwrap();
    for k in 0..4 {
        tire.advance(1e-4, &inp).unwrap();
        series.write(1e-4 * (k + 1) as f64, &tire).unwrap();
    }
    let count = |name: &str| {
        std::fs::read_to_string(dir.join("a/b").join(name))
            .unwrap()
            .matches("<DataSet")
            .count()
    };
    // listed at the first frame, the rest on flush
    assert_eq!(count("belt.pvd"), 1);
    series.flush().unwrap();
    assert_eq!(
        (count("tread.pvd"), count("belt.pvd"), count("field.pvd")),
        (4, 4, 4)
    );
    assert!(dir.join("a/b/field_00003.vtk").exists());
    series.discard_after(2.5e-4).unwrap();
    assert_eq!(series.len(), 2);
    assert_eq!(count("belt.pvd"), 2);
    series.write(3e-4, &tire).unwrap();
    drop(series);
    let pvd = std::fs::read_to_string(dir.join("a/b/belt.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 3);
    assert!(pvd.contains("timestep=\"3e-4\" part=\"0\" file=\"belt_00002.vtk\""));
    assert!(pvd.ends_with("</Collection>\n</VTKFile>\n"), "{pvd}");
    // 40 frames: listed at 1, 17, 33; the rest on drop
    let dir2 = dir.join("c");
    let mut series = VtkSeries::new(&dir2).unwrap();
    for k in 0..40 {
        series.write(k as f64, &tire).unwrap();
    }
    let n = |d: &Path| {
        std::fs::read_to_string(d.join("field.pvd"))
            .unwrap()
            .matches("<DataSet")
            .count()
    };
    assert_eq!(n(&dir2), 33);
    series.discard_after(35.0).unwrap();
    drop(series);
    assert_eq!(n(&dir2), 36);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_folder_is_a_named_error() {
    let dir = temp_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("plain_file");
    std::fs::write(&file, "x").unwrap();
    // a folder below a regular file cannot be created
    let e = VtkSeries::new(&file.join("frames")).unwrap_err();
    assert!(matches!(e, TireError::Io { .. }) && !e.is_discard());
    assert!(e.to_string().contains("plain_file/frames"), "{e}");
    // the folder disappears after creation: the first frame names the file
    let gone = dir.join("gone");
    let mut series = VtkSeries::new(&gone).unwrap();
    std::fs::remove_dir_all(&gone).unwrap();
    let (tire, _) = rolling(DriveMode::Torque, 0.0);
    let e = series.write(0.0, &tire).unwrap_err();
    assert!(e.to_string().contains("gone/tread_00000.vtk"), "{e}");
    assert!(series.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}
