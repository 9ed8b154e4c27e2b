//! The virtual confined-compression test: an intact bonded simple-cubic lattice must return
//! its affine constants (C11 = E, C12 = 0: M = E, K0 = 0); a scaled-down seed-002 specimen
//! gets a modulus per layer, softened by its air voids.

use pavement::specimen::{Kind, Specimen, SpecimenSpec};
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

    let spec = SpecimenSpec {
        kind: Kind::Seed002,
        length: 0.04,
        width: 0.04,
        thickness: 0.045,
        r_min: 0.002,
        r_max: 0.002,
        ..SpecimenSpec::default()
    };
    let s = Specimen::generate(&spec).unwrap();
    let c = calibrate_layers(&s, 1e5, 0.35).unwrap();
    assert_eq!(c.len(), 3);
    for l in &c {
        // voids (3–5 %) cut columns of the regular mastic: softer than the 500 MPa
        // mastic bonds; aggregates (10x stiffer) cannot make up for it entirely
        assert!(
            l.e > 0.05e9 && l.e < 1.0e9,
            "layer {}: E = {:e}",
            l.layer,
            l.e
        );
    }
}
