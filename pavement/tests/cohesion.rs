//! Mastic bonds: a bonded layer holds tension (an upward pull is carried by the bonds and
//! the bonded bottom) where the cohesionless one comes apart; a small wearing layer under
//! an undamped moving 0.7 MPa patch at 30 m/s stays intact.

use pavement::model::{Cohesion, Grid, Pavement, PavementParams};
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

fn grid(y: f64) -> Grid {
    Grid {
        nx: 9,
        ny: 9,
        dx: 0.005,
        dy: 0.005,
        y_centre: y,
    }
}

/// Largest particle displacement [m], bottom force [N] and intact bonds after pulling the
/// surface up with `total` N for `time` s.
fn pull(cohesion: Option<Cohesion>, total: f64, time: f64) -> (f64, f64, usize) {
    let params = PavementParams {
        gravity: false,
        local_damping: 0.0,
        cohesion,
        ..PavementParams::default()
    };
    let mut pave = Pavement::new(&lattice(), params, grid(0.04)).unwrap();
    let n = grid(0.04).len();
    pave.set_field(
        0.04,
        &vec![0.0; n],
        &vec![0.0; n],
        &vec![total / n as f64; n],
    );
    pave.advance(time).unwrap();
    let p = &pave.simulation().state.particles;
    let moved = (0..pave.len() as u32)
        .map(|g| (p.position(g) - pave.initial_positions()[g as usize]).norm())
        .fold(0.0, f64::max);
    (moved, pave.bottom_force().z, pave.bonds())
}

#[test]
fn bonded_layer_holds_an_upward_pull_the_cohesionless_one_does_not() {
    let bonded = Cohesion {
        strength: None,
        ..Cohesion::for_r_min(0.005)
    };
    let (moved, bottom, bonds) = pull(Some(bonded), 100.0, 5e-3);
    // 100 N up on a 4 x 4 cm patch of a 3-layer lattice: elastic, well below a millimetre.
    assert!(moved < 2e-4, "bonded layer moved {moved} m");
    assert!(bonds > 400, "{bonds} bonds");
    // The bonded bottom holds the layer down: the particles pull the wall up.
    assert!(bottom > 10.0, "bottom force {bottom} N");
    let (loose, bottom_loose, none) = pull(None, 100.0, 5e-3);
    assert_eq!(none, 0);
    assert!(loose > 10.0 * moved, "cohesionless layer moved {loose} m");
    assert!(
        bottom_loose.abs() < 1e-9,
        "nothing holds the cohesionless layer down"
    );
}

#[test]
fn a_bond_breaks_when_the_pull_exceeds_its_strength() {
    // 5 MPa on a 5 mm bond: 393 N per bond; the 16 surface particles under the grid hang
    // on 16 vertical bonds (6.3 kN): 10 kN up tears them off, 100 N does not.
    let c = Cohesion::for_r_min(0.005);
    let (_, _, intact) = pull(Some(c), 100.0, 1e-3);
    let (torn, _, left) = pull(Some(c), 1e4, 1e-3);
    assert!(left < intact, "{left} of {intact} bonds left");
    assert!(torn > 1e-3, "torn surface moved {torn} m");
}

#[test]
fn small_wearing_layer_stays_intact_under_an_undamped_moving_patch_at_30_m_s() {
    let spec = SpecimenSpec {
        length: 0.12,
        width: 0.1,
        ..SpecimenSpec::default()
    };
    let dir = std::env::temp_dir().join("pavement-test-specimens");
    let (specimen, _) = Specimen::load_or_generate(&spec, &dir).unwrap();
    let params = PavementParams {
        local_damping: 0.0,
        cohesion: Some(Cohesion::for_r_min(spec.r_min)),
        ..PavementParams::default()
    };
    let g = Grid {
        nx: 31,
        ny: 21,
        dx: 0.005,
        dy: 0.005,
        y_centre: 0.05,
    };
    let mut pave = Pavement::new(&specimen, params, g).unwrap();
    let bonds = pave.bonds();
    // 0.7 MPa on 8 x 6 cm, node forces by tributary area, moving at 30 m/s.
    let n = g.len();
    let mut fz = vec![0.0; n];
    for iy in 0..g.ny {
        for ix in 0..g.nx {
            let x = (ix as f64 - 15.0) * g.dx;
            let y = (iy as f64 - 10.0) * g.dy;
            if x.abs() < 0.04 && y.abs() < 0.03 {
                fz[iy * g.nx + ix] = -0.7e6 * g.dx * g.dy;
            }
        }
    }
    let zero = vec![0.0; n];
    let h = 2.5e-4;
    let (speed, x0) = (30.0, -0.04);
    let pass = (0.12 + 0.08) / speed;
    let mut vmax: f64 = 0.0;
    let mut t = 0.0;
    while t < pass {
        pave.set_field(x0 + speed * t, &zero, &zero, &fz);
        pave.advance(h).unwrap();
        let p = &pave.simulation().state.particles;
        vmax = vmax.max(p.vel.iter().map(|v| v.norm()).fold(0.0, f64::max));
        t += h;
    }
    let broken = bonds - pave.bonds();
    assert!(broken * 1000 < bonds, "{broken} of {bonds} bonds broke");
    // The cohesionless layer threw particles at tens of m/s; the bonded one moves slowly.
    assert!(vmax < 5.0, "fastest particle {vmax} m/s");
    let e = pave.simulation().energy();
    assert!(e.translational + e.rotational < 0.5, "kinetic energy {e:?}");
}
