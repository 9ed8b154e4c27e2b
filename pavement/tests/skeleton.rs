//! The settled aggregate skeleton carries the plate load: on a quarter-footprint seed-002
//! specimen (0.05 × 0.04 × 0.18 m, all three layers at full thickness, ~5 200 balls) under
//! the scene's plate (11.2 N on each loaded 4 mm ball, local damping 0.7, frictionless walls)
//! the coarse aggregates' share of the normal force is at least twice the random
//! generator's in every layer, and a tenth of the contacts are between two aggregates
//! (seed 002 Fig. 6: ≈ 10 %). Measured 2026-12-20 (README "Seed 002's contact statistics"):
//! shares 25.3 / 33.4 / 44.1 % settled against 9.4 / 14.3 / 10.6 % random; coarse–coarse
//! contacts 11.7 / 13.7 / 15.8 % against 4.3 / 4.6 / 3.3 %.

use pavement::model::{Cohesion, Grid, Pavement, PavementParams};
use pavement::specimen::{Kind, Packing, Specimen, SpecimenSpec};

/// Per layer: (coarse–coarse share of the contacts, coarse share of the normal-force sum).
fn plate(packing: Packing) -> Vec<(f64, f64)> {
    let spec = SpecimenSpec {
        kind: Kind::Seed002,
        length: 0.05,
        width: 0.04,
        thickness: 0.18,
        r_min: 0.002,
        r_max: 0.002,
        density: 2400.0,
        seed: 1,
        packing,
        ..SpecimenSpec::default()
    };
    let sp = Specimen::generate(&spec).unwrap();
    let (a, n) = (0.004, 6);
    let grid = Grid {
        nx: n,
        ny: n,
        dx: a,
        dy: a,
        y_centre: 0.5 * n as f64 * a,
    };
    let params = PavementParams {
        local_damping: 0.7,
        friction: 0.0,
        cohesion: Some(Cohesion::for_r_min(spec.r_min)),
        ..PavementParams::default()
    };
    let mut pave = Pavement::new(&sp, params, grid).unwrap();
    let fz = vec![-0.7e6 * a * a; n * n];
    let zero = vec![0.0; n * n];
    pave.set_field(0.5 * n as f64 * a, &zero, &zero, &fz);
    pave.advance(2e-3).unwrap();
    // nearly static: the bottom carries the plate and the weight (measured within 4.4 %)
    let load = -pave.applied_force().z + pave.weight();
    let bottom = -pave.bottom_force().z;
    assert!(
        (bottom / load - 1.0).abs() < 0.1,
        "{packing:?}: bottom {bottom} N against {load} N"
    );
    let (_, layers) = pave.all_contact_stats(3);
    layers
        .iter()
        .map(|s| {
            let (mm, mc, cc) = (s.normal[0], s.normal[1], s.normal[2]);
            let count = (mm.count + mc.count + cc.count) as f64;
            (cc.count as f64 / count, cc.sum / (mm.sum + mc.sum + cc.sum))
        })
        .collect()
}

#[test]
fn the_settled_skeleton_carries_more_of_the_plate_load_than_random_aggregates() {
    let (settled, random) = (plate(Packing::Settled), plate(Packing::Random));
    for (l, ((c_s, f_s), (c_r, f_r))) in settled.iter().zip(&random).enumerate() {
        println!(
            "layer {l}: coarse-coarse contacts {:.1} / {:.1} %, coarse force share {:.1} / {:.1} % (settled / random)",
            100.0 * c_s,
            100.0 * c_r,
            100.0 * f_s,
            100.0 * f_r
        );
        assert!(
            *c_s > 0.09 && *c_r < 0.06,
            "layer {l}: coarse-coarse contacts settled {c_s}, random {c_r}"
        );
        assert!(
            *f_s > 2.0 * f_r,
            "layer {l}: coarse force share settled {f_s}, random {f_r}"
        );
    }
}
