//! The virtual confined-compression test: an intact bonded simple-cubic lattice must return
//! its affine constants (C11 = E, C12 = 0: M = E, K0 = 0); a scaled-down seed-002 specimen
//! gets a modulus per layer, softened by its air voids.

use pavement::specimen::{Kind, Packing, Specimen, SpecimenSpec};
use pavement::verify::{LATTICE_TEST_MODULUS, calibrate_layers};

#[test]
fn the_virtual_test_returns_the_lattice_affine_modulus_and_seed_002_layer_moduli() {
    let lattice = Specimen::generate(&SpecimenSpec {
        kind: Kind::Lattice,
        length: 0.04,
        width: 0.04,
        thickness: 0.04,
        r_min: 0.002,
        r_max: 0.002,
        ..SpecimenSpec::default()
    })
    .unwrap();
    let c = calibrate_layers(&lattice, 1e5, 0.35).unwrap();
    assert_eq!(c.len(), 1);
    let err = c[0].constrained / LATTICE_TEST_MODULUS - 1.0;
    assert!(
        err.abs() < 0.02,
        "lattice M {} ({err:+.4})",
        c[0].constrained
    );
    assert!(c[0].k0.abs() < 0.02, "lattice K0 {}", c[0].k0);

    // 2026-12-20, E per layer AC-13 / AC-20 / AC-25 (confined test, seeds' bonds):
    // random packing 0.54 / 0.73 / 0.87 GPa, settled skeleton 0.51 / 0.72 / 1.26 GPa
    for (packing, e_max) in [(Packing::Random, 1.0e9), (Packing::Settled, 2.0e9)] {
        let spec = SpecimenSpec {
            kind: Kind::Seed002,
            length: 0.04,
            width: 0.04,
            thickness: 0.045,
            r_min: 0.002,
            r_max: 0.002,
            packing,
            ..SpecimenSpec::default()
        };
        let s = Specimen::generate(&spec).unwrap();
        let c = calibrate_layers(&s, 1e5, 0.35).unwrap();
        assert_eq!(c.len(), 3);
        for l in &c {
            println!("{packing:?} layer {}: E = {:.3e} Pa", l.layer, l.e);
            // voids (3–5 %) cut columns of the regular mastic: softer than the 500 MPa
            // mastic bonds; aggregates (10x stiffer) floating in the mastic cannot make up
            // for it entirely; a skeleton of touching aggregates stiffens the layer more
            assert!(
                l.e > 0.05e9 && l.e < e_max,
                "{packing:?} layer {}: E = {:e}",
                l.layer,
                l.e
            );
        }
    }
}
