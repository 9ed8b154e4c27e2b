//! The pavement model under a grid load: conservation of the applied force and
//! moment, static equilibrium of the bottom boundary with the load, and the surface
//! moving down under the load.

use pavement::model::{Grid, Pavement, PavementParams};
use pavement::specimen::{Kind, Specimen, SpecimenSpec};

fn lattice() -> Specimen {
    Specimen::generate(&SpecimenSpec {
        kind: Kind::Lattice,
        length: 0.08,
        width: 0.08,
        thickness: 0.03,
        r_min: 0.005,
        r_max: 0.005,
        ..SpecimenSpec::default()
    })
    .unwrap()
}

fn grid() -> Grid {
    Grid {
        nx: 9,
        ny: 9,
        dx: 0.005,
        dy: 0.005,
        y_centre: 0.04,
    }
}

#[test]
fn applied_load_equals_the_field_and_the_bottom_carries_it_at_rest() {
    let specimen = lattice();
    // Quasi-static: PFC local damping removes the elastic ringing of the sudden load.
    let params = PavementParams {
        gravity: false,
        local_damping: 0.7,
        ..PavementParams::default()
    };
    let mut pave = Pavement::new(&specimen, params, grid()).unwrap();
    let n = grid().len();
    // 200 N down, spread over the 4 x 4 cm grid (a simple-cubic lattice has no
    // shear strength of its own: shear loads belong to the packed specimens).
    let fz = vec![-200.0 / n as f64; n];
    let fx = vec![0.0; n];
    let fy = vec![0.0; n];
    pave.set_field(0.04, &fx, &fy, &fz);
    let applied = pave.applied_force();
    assert!(
        (applied.z + 200.0).abs() < 1e-9 && applied.x.abs() < 1e-12,
        "{applied:?}"
    );
    // Let the Burgers layer respond (elastic + delayed elastic; the Maxwell creep is slow).
    pave.advance(0.05).unwrap();
    // At rest the mould (bottom + side walls) carries the whole load; the bottom
    // carries most of it, the side walls the part passed on by wall shear.
    let walls: dem_engine::Vector3<f64> =
        pave.simulation().state.walls.iter().map(|w| w.force).sum();
    assert!(
        (walls - applied).norm() < 0.02 * 200.0,
        "walls {walls:?} vs applied {applied:?}"
    );
    let bottom = pave.bottom_force();
    assert!(
        bottom.z / applied.z > 0.85,
        "bottom share {}",
        bottom.z / applied.z
    );
    let (mut ux, mut uy, mut uz) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    pave.surface_displacement(&mut ux, &mut uy, &mut uz);
    assert!(
        uz.iter().all(|&u| u < 0.0),
        "the loaded surface moves down: {uz:?}"
    );
    assert!(pave.tracked_displacement().z < 0.0);
}

#[test]
fn rollback_replays_identically() {
    let specimen = lattice();
    let mut pave = Pavement::new(&specimen, PavementParams::default(), grid()).unwrap();
    let n = grid().len();
    pave.set_field(0.04, &vec![0.0; n], &vec![0.0; n], &vec![-1.0; n]);
    pave.advance(2e-3).unwrap();
    let snap = pave.save();
    pave.advance(2e-3).unwrap();
    let first = (pave.bottom_force(), pave.tracked_displacement());
    pave.restore(&snap);
    pave.advance(2e-3).unwrap();
    assert_eq!((pave.bottom_force(), pave.tracked_displacement()), first);
}

#[test]
fn a_whole_pass_of_a_moving_random_field_delivers_its_impulse_to_round_off() {
    let specimen = lattice();
    let g = grid();
    let mut pave = Pavement::new(&specimen, PavementParams::default(), g).unwrap();
    let n = g.len();
    let mut state = 12345u64;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let (h, speed): (f64, f64) = (2.5e-4, 30.0);
    let (mut field, mut delivered) = (dem_engine::Vector3::zeros(), dem_engine::Vector3::zeros());
    let mut scale = 0.0;
    let mut nodes = Vec::new();
    // from fully off the specimen (x_w = -0.03) to fully off again (0.11)
    let steps = ((0.14 / speed) / h).round() as usize;
    for k in 0..steps {
        let x_w = -0.03 + speed * k as f64 * h;
        let fx: Vec<f64> = (0..n).map(|_| 5.0 * rnd()).collect();
        let fy: Vec<f64> = (0..n).map(|_| 5.0 * rnd()).collect();
        let fz: Vec<f64> = (0..n).map(|_| -10.0 * (rnd() + 0.5)).collect();
        pave.set_field(x_w, &fx, &fy, &fz);
        g.nodes(x_w, &mut nodes);
        for (q, r) in nodes.iter().enumerate() {
            if r.x >= 0.0 && r.x <= 0.08 && r.y >= 0.0 && r.y <= 0.08 {
                let f = dem_engine::Vector3::new(fx[q], fy[q], fz[q]);
                field += f * h;
                scale += f.norm() * h;
            }
        }
        delivered += pave.applied_force() * h;
        pave.advance(h).unwrap();
    }
    assert!(scale > 0.0);
    assert!(
        (field - delivered).norm() <= 1e-12 * scale,
        "field impulse {field:?} vs delivered {delivered:?}"
    );
}
