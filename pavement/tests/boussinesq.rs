//! The simple-cubic lattice (k_t = k_n: isotropic, E = Km, ν = 0) under a uniform 0.7 MPa
//! pressure on a circle of radius 3 spacings, 21 × 21 × 12 spheres on a rigid bonded base:
//! axial stress and top deflection against the layered-elastic solution of the same layer
//! (the finite depth included) and the stress near the surface against Boussinesq.
//! A bigger run: `cargo run --release -p pavement --example boussinesq -- 41 30 3`.

use pavement::verify::lattice_circular_load;

#[test]
fn lattice_under_a_circular_load_matches_elasticity_within_5_percent() {
    let r = lattice_circular_load(21, 12, 0.002, 3.0, 0.7e6).unwrap();
    assert!(r.settled.1 < 1e-3, "not settled: {:?}", r.settled);
    let (w, layered, boussinesq) = r.deflection;
    let err = w / layered.uz - 1.0;
    assert!(
        err.abs() < 0.05,
        "deflection {w} vs layered {} ({err:+.3})",
        layered.uz
    );
    // The half-space is softer than the 4a-deep layer on a rigid base, so Boussinesq's
    // deflection is larger: the lattice must sit between the two, nearer the layer.
    assert!(w < boussinesq.uz, "{w} vs Boussinesq {}", boussinesq.uz);
    assert!(!r.stress.is_empty());
    for &(z, s, l, b) in &r.stress {
        assert!(
            (s - l).abs() < 0.05 * r.pressure,
            "z = {z}: lattice {s} vs layered {l}"
        );
        if z <= r.radius {
            assert!(
                (s - b).abs() < 0.05 * r.pressure,
                "z = {z}: lattice {s} vs Boussinesq {b}"
            );
        }
    }
}

/// The same lattice three times deeper (H = 12a, 41 × 41 × 36 = 60516 spheres, ~3 min in
/// release on a quiet machine): the top deflection is within 5 % of Boussinesq itself, and
/// its error against Boussinesq is the finite depth (the layered solution of the same
/// depth) plus the lattice's own +1.4 %.
/// `cargo test --release -p pavement --test boussinesq -- --ignored`
#[test]
#[ignore = "~3 min: the deep lattice of README's depth series"]
fn a_lattice_twelve_radii_deep_matches_boussinesq_within_5_percent() {
    let r = lattice_circular_load(41, 36, 0.002, 3.0, 0.7e6).unwrap();
    assert!(r.settled.1 < 1e-3, "not settled: {:?}", r.settled);
    let (w, layered, boussinesq) = r.deflection;
    let err = w / boussinesq.uz - 1.0;
    assert!(
        err.abs() < 0.05,
        "deflection {w} vs Boussinesq {}",
        boussinesq.uz
    );
    let depth = layered.uz / boussinesq.uz - 1.0;
    assert!(
        (err - depth).abs() < 0.03,
        "lattice {err:+.4} vs the finite-depth share {depth:+.4}"
    );
    for &(z, s, _, b) in &r.stress {
        assert!(
            (s - b).abs() < 0.02 * r.pressure,
            "z = {z}: lattice {s} vs Boussinesq {b}"
        );
    }
}
