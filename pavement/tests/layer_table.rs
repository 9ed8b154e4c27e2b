//! User layer tables of the layered specimens (`SpecimenSpec::layers`): a custom gradation,
//! thickness, air voids and asphalt content change the specimen as the generator's rules
//! say, the seeds' tables given explicitly reproduce the default specimen, a spec without a
//! table keeps its cache key, and every bad table is refused with a message naming the
//! layer and the fault.

use pavement::specimen::{
    Kind, LayerSpec, Phase, SIEVES, Specimen, SpecimenSpec, layer_of, parse_layers, phase_of,
};

/// 15 × 15 × 12 lattice sites of 2 mm balls (0.06 × 0.06 × 0.05 m), seed 002.
fn small() -> SpecimenSpec {
    SpecimenSpec {
        kind: Kind::Seed002,
        length: 0.06,
        width: 0.06,
        thickness: 0.05,
        r_min: 0.002,
        r_max: 0.002,
        ..SpecimenSpec::default()
    }
}

fn layer(thickness: f64, passing: [f64; 7], air_voids: f64, asphalt: f64) -> LayerSpec {
    LayerSpec {
        thickness,
        passing: Some(passing),
        air_voids,
        asphalt: Some(asphalt),
    }
}

/// The seeds' table of `spec` as an explicit layer table.
fn seed_table(spec: &SpecimenSpec) -> Vec<LayerSpec> {
    spec.kind
        .layers()
        .iter()
        .map(|d| LayerSpec::from_def(d, spec.thickness))
        .collect()
}

/// Per layer (from the tags): (first plane, last plane, coarse balls, kept balls), planes
/// numbered from the top (centre depth (k + ½) · 2 r).
fn layer_census(s: &Specimen, layers: usize) -> Vec<(usize, usize, usize, usize)> {
    let a = 2.0 * s.spec.r_max;
    let mut out = vec![(usize::MAX, 0, 0, 0); layers];
    for (c, &t) in s.pos.iter().zip(&s.tag) {
        let k = ((-c.z / a) - 0.5).round() as usize;
        let e = &mut out[layer_of(t) as usize];
        e.0 = e.0.min(k);
        e.1 = e.1.max(k);
        e.2 += usize::from(phase_of(t) == Phase::Coarse as u32);
        e.3 += 1;
    }
    out
}

#[test]
fn a_custom_gradation_sets_each_layers_coarse_share_voids_and_asphalt() {
    // Only the 13.2–9.5 and 9.5–4.75 mm classes (they fit in 15–20 mm layers), coarse mass
    // shares 0.30 / 0.75 / 0.40 against the seed's 0.47 / 0.59 / 0.62.
    let table = vec![
        layer(
            0.015,
            [100.0, 100.0, 100.0, 100.0, 100.0, 85.0, 70.0],
            2.0,
            6.0,
        ),
        layer(
            0.015,
            [100.0, 100.0, 100.0, 100.0, 100.0, 55.0, 25.0],
            6.0,
            4.0,
        ),
        layer(
            0.02,
            [100.0, 100.0, 100.0, 100.0, 100.0, 80.0, 60.0],
            1.0,
            5.0,
        ),
    ];
    let spec = SpecimenSpec {
        layers: Some(table.clone()),
        ..small()
    };
    spec.validate().unwrap();
    let s = Specimen::generate(&spec).unwrap();
    assert_eq!(s, Specimen::generate(&spec).unwrap(), "reproducible");
    let default = Specimen::generate(&small()).unwrap();
    assert_ne!(s.checksum(), default.checksum());
    let census = layer_census(&s, 3);
    // planes by centre depth 2, 6, 10, 14 | 18 .. 26 | 30 .. 46 mm
    assert_eq!(
        census.iter().map(|c| (c.0, c.1)).collect::<Vec<_>>(),
        [(0, 3), (4, 6), (7, 11)]
    );
    let plane = 15 * 15;
    for (l, (t, c)) in table.iter().zip(&census).enumerate() {
        let sites = (c.1 - c.0 + 1) * plane;
        // Coarse share by mass, back from the share of the lattice sites: volume share =
        // mass share × (1 − asphalt) × 2.4/2.8 (the generator's rule).
        let vol = c.2 as f64 / sites as f64;
        let mass = vol / ((1.0 - t.asphalt.unwrap() / 100.0) * 2.4 / 2.8);
        let want = 1.0 - t.passing.unwrap()[6] / 100.0;
        // Tolerance 0.02 in mass share: the generator stops each layer's classes within
        // half an aggregate of the smallest class (≤ 9.5 mm: ≤ 8 sites of 4 mm, ≤ 1.2 % of
        // the 675-site layer, ≤ 1.7 % by mass). Measured 2026-12-20: within 0.001.
        assert!(
            (mass - want).abs() < 0.02,
            "layer {l}: coarse mass share {mass:.4}, gradation {want:.4}"
        );
        println!("layer {l}: coarse mass share {mass:.4} (gradation {want:.4})");
        let voids = 100.0 * (1.0 - c.3 as f64 / sites as f64);
        // voids are rounded to whole sites: ≤ 0.5 site in 675
        assert!(
            (voids - t.air_voids).abs() < 0.1,
            "layer {l}: voids {voids:.3} %, wanted {} %",
            t.air_voids
        );
    }
    // the asphalt content enters the volume target: more asphalt, fewer coarse balls
    let mut rich = table.clone();
    rich[1].asphalt = Some(15.0);
    let r = Specimen::generate(&SpecimenSpec {
        layers: Some(rich),
        ..small()
    })
    .unwrap();
    let coarse_rich = layer_census(&r, 3)[1].2 as f64;
    let ratio = coarse_rich / census[1].2 as f64;
    assert!(
        (ratio - 0.85 / 0.96).abs() < 0.04,
        "coarse balls 15 % / 4 % asphalt: {ratio:.3}, rule {:.3}",
        0.85 / 0.96
    );
}

#[test]
fn custom_thicknesses_move_the_layer_planes() {
    let spec = small();
    let default = layer_census(&Specimen::generate(&spec).unwrap(), 3);
    // 4/6/8 of 5 cm: boundaries at 11.1 and 27.8 mm; plane centres at 2, 6, 10, … mm
    assert_eq!(
        default.iter().map(|c| (c.0, c.1)).collect::<Vec<_>>(),
        [(0, 2), (3, 6), (7, 11)]
    );
    let mut table = seed_table(&spec);
    for (l, t) in table.iter_mut().zip([0.008, 0.024, 0.018]) {
        l.thickness = t;
    }
    let moved = layer_census(
        &Specimen::generate(&SpecimenSpec {
            layers: Some(table),
            ..spec.clone()
        })
        .unwrap(),
        3,
    );
    // boundaries at 8 and 32 mm
    assert_eq!(
        moved.iter().map(|c| (c.0, c.1)).collect::<Vec<_>>(),
        [(0, 1), (2, 7), (8, 11)]
    );
    // seed 001 with its base: a table of four, the base without gradation, with voids
    let s1 = SpecimenSpec {
        kind: Kind::Seed001,
        thickness: 0.06,
        ..spec
    };
    let mut t1 = seed_table(&s1);
    assert!(t1[3].passing.is_none() && t1[3].asphalt.is_none());
    for (l, t) in t1.iter_mut().zip([0.01, 0.01, 0.01, 0.03]) {
        l.thickness = t;
    }
    t1[3].air_voids = 4.0;
    let b = Specimen::generate(&SpecimenSpec {
        layers: Some(t1),
        ..s1
    })
    .unwrap();
    let c = layer_census(&b, 4);
    // boundaries at 10, 20, 30 mm: planes 0–1 | 2–4 | 5–6 | 7–14
    assert_eq!(
        c.iter().map(|c| (c.0, c.1)).collect::<Vec<_>>(),
        [(0, 1), (2, 4), (5, 6), (7, 14)]
    );
    let base_sites = 8 * 15 * 15;
    assert_eq!(c[3].2, 0, "no coarse aggregate in the base");
    assert_eq!(
        c[3].3,
        base_sites - (0.04 * base_sites as f64).round() as usize,
        "4 % of the base's sites deleted"
    );
}

#[test]
fn the_seeds_tables_given_explicitly_reproduce_the_default_specimen_and_keys_stay() {
    let spec = small();
    let explicit = SpecimenSpec {
        layers: Some(seed_table(&spec)),
        ..spec.clone()
    };
    explicit.validate().unwrap();
    let (a, b) = (
        Specimen::generate(&spec).unwrap(),
        Specimen::generate(&explicit).unwrap(),
    );
    assert_eq!(
        (&a.pos, &a.tag, &a.cluster),
        (&b.pos, &b.tag, &b.cluster),
        "same particles"
    );
    let dir = std::path::Path::new("/nonexistent");
    // the table is part of the cache key when given, absent from it otherwise
    assert_ne!(
        Specimen::cache_path(&spec, dir),
        Specimen::cache_path(&explicit, dir)
    );
    // an old cache file (its spec without the field) still reads as a spec without a table
    let json = serde_json::to_string(&spec).unwrap();
    assert!(json.ends_with(",\"layers\":null}"), "{json}");
    let old: SpecimenSpec =
        serde_json::from_str(&json.replacen(",\"layers\":null", "", 1)).unwrap();
    assert_eq!(old, spec);
    // postcard (the FMU state) keeps a table with seed 001's base (no passing, no asphalt)
    let s1_table = SpecimenSpec {
        kind: Kind::Seed001,
        thickness: 0.09,
        ..spec.clone()
    };
    let with = SpecimenSpec {
        layers: Some(seed_table(&s1_table)),
        ..s1_table
    };
    let bytes = postcard::to_stdvec(&with).unwrap();
    assert_eq!(postcard::from_bytes::<SpecimenSpec>(&bytes).unwrap(), with);
    let bytes = postcard::to_stdvec(&spec).unwrap();
    assert_eq!(postcard::from_bytes::<SpecimenSpec>(&bytes).unwrap(), spec);
    // The cache keys and the particles of specs without a table, pinned to the values of
    // the generator before the layer tables (commit 37c0bf0, computed there): a change
    // here orphans every cache file users have.
    assert_eq!(
        Specimen::cache_path(&SpecimenSpec::default(), dir),
        dir.join(PINNED_DEFAULT_PATH)
    );
    assert_eq!(
        Specimen::cache_path(&spec, dir),
        dir.join(PINNED_SMALL_PATH)
    );
    assert_eq!(a.checksum(), PINNED_SMALL_CHECKSUM);
    let s1 = SpecimenSpec {
        kind: Kind::Seed001,
        thickness: 0.09,
        ..spec
    };
    assert_eq!(
        Specimen::cache_path(&s1, dir),
        dir.join(PINNED_SEED001_PATH)
    );
    assert_eq!(
        Specimen::generate(&s1).unwrap().checksum(),
        PINNED_SEED001_CHECKSUM
    );
}

const PINNED_DEFAULT_PATH: &str = "specimen-f6bc2b5e142cd4e7.json";
const PINNED_SMALL_PATH: &str = "specimen-8af236070d30adf5.json";
const PINNED_SMALL_CHECKSUM: u64 = 0x4a2b_bf37_91e6_e40e;
/// `small()` as seed 001, 9 cm thick.
const PINNED_SEED001_PATH: &str = "specimen-72901d2842b43718.json";
const PINNED_SEED001_CHECKSUM: u64 = 0xad91_119b_3a45_d8cf;

/// The error message of `spec` with its layer table changed by `edit`.
fn refusal(spec: &SpecimenSpec, edit: impl FnOnce(&mut Vec<LayerSpec>)) -> String {
    let mut table = seed_table(spec);
    edit(&mut table);
    let bad = SpecimenSpec {
        layers: Some(table),
        ..spec.clone()
    };
    let e = bad.validate().unwrap_err().to_string();
    // generation and the cache refuse it the same way
    assert_eq!(Specimen::generate(&bad).unwrap_err().to_string(), e);
    let dir = std::env::temp_dir().join(format!("pave-bad-layers-{}", std::process::id()));
    assert_eq!(
        Specimen::load_or_generate(&bad, &dir)
            .unwrap_err()
            .to_string(),
        e
    );
    assert!(!dir.exists(), "nothing written for a refused spec");
    assert!(e.starts_with("specimen parameter 'layers': "), "{e}");
    e
}

#[test]
fn bad_layer_tables_are_refused_naming_the_layer_and_the_fault() {
    let spec = small();
    type Edit = Box<dyn FnOnce(&mut Vec<LayerSpec>)>;
    let cases: Vec<(Edit, &str)> = vec![
        (
            Box::new(|t| t[1].thickness = -0.01),
            "layer 1 (AC-20): thickness -0.01 m must be positive",
        ),
        (
            Box::new(|t| t[2].thickness = f64::NAN),
            "layer 2 (AC-25): thickness NaN m must be positive",
        ),
        (
            Box::new(|t| {
                t[0].thickness = 0.01;
                t[1].thickness = 0.015;
                t[2].thickness = 0.024;
            }),
            "the layers' thicknesses sum to 0.049 m but thickness is 0.05 m",
        ),
        (
            Box::new(|t| t[0].passing.as_mut().unwrap()[6] = 80.0),
            "layer 0 (AC-13): passing rate rises from 76.5 % at the 9.5 mm sieve to 80 % at the 4.75 mm sieve: the gradation does not sum",
        ),
        (
            Box::new(|t| t[2].passing.as_mut().unwrap()[3] = 101.0),
            "layer 2 (AC-25): passing rate 101 % at the 16 mm sieve must be within 0..100",
        ),
        (
            Box::new(|t| t[1].passing.as_mut().unwrap()[6] = -1.0),
            "layer 1 (AC-20): passing rate -1 % at the 4.75 mm sieve must be within 0..100",
        ),
        (
            Box::new(|t| t[1].passing.as_mut().unwrap()[5] = f64::INFINITY),
            "layer 1 (AC-20): passing rate inf % at the 9.5 mm sieve must be within 0..100",
        ),
        (
            Box::new(|t| t[0].passing.as_mut().unwrap()[0] = 98.0),
            "layer 0 (AC-13): passing rate 98 % at the 31.5 mm sieve must be 100",
        ),
        (
            Box::new(|t| t[0].air_voids = 30.0),
            "layer 0 (AC-13): air voids 30 % must be in [0, 30)",
        ),
        (
            Box::new(|t| t[1].air_voids = -0.5),
            "layer 1 (AC-20): air voids -0.5 % must be in [0, 30)",
        ),
        (
            Box::new(|t| t[2].asphalt = Some(15.5)),
            "layer 2 (AC-25): asphalt content 15.5 % must be in [0, 15]",
        ),
        (
            Box::new(|t| t[2].asphalt = None),
            "layer 2 (AC-25): 'asphalt' (asphalt content, %) missing",
        ),
        (
            Box::new(|t| t[0].passing = None),
            "layer 0 (AC-13): 'passing' missing",
        ),
        (
            Box::new(|t| {
                t[2].passing = Some([0.0; 7]);
                t[2].passing.as_mut().unwrap()[0] = 100.0;
                t[2].asphalt = Some(0.0);
                t[2].air_voids = 29.0;
            }),
            "layer 2 (AC-25): coarse aggregates (85.7 % of the volume) and air voids (29 %) leave no room for the mastic",
        ),
        (
            Box::new(|t| {
                t.pop();
            }),
            "2 layers given, seed 002 (specimen 2) has 3 (AC-13, AC-20, AC-25), top first",
        ),
    ];
    for (edit, want) in cases {
        let e = refusal(&spec, edit);
        assert!(e.contains(want), "{e}\n  should contain: {want}");
    }
    // seed 001: four layers; the base has no gradation and no asphalt
    let s1 = SpecimenSpec {
        kind: Kind::Seed001,
        thickness: 0.09,
        ..spec.clone()
    };
    let e = refusal(&s1, |t| t[3].passing = Some([100.0; 7]));
    assert!(
        e.contains("layer 3 (base): the base has no aggregate gradation"),
        "{e}"
    );
    let e = refusal(&s1, |t| t[3].asphalt = Some(4.0));
    assert!(e.contains("layer 3 (base): the base has no asphalt"), "{e}");
    let e = refusal(&s1, |t| {
        t.remove(3);
    });
    assert!(
        e.contains("3 layers given, seed 001 (specimen 3) has 4"),
        "{e}"
    );
    // a table for a single-layer kind
    for kind in [Kind::WearingLayer, Kind::Lattice] {
        let bad = SpecimenSpec {
            kind,
            layers: Some(seed_table(&spec)),
            ..spec.clone()
        };
        let e = bad.validate().unwrap_err().to_string();
        assert!(
            e.contains("has a single layer: a layer table is only for the layered specimens"),
            "{e}"
        );
    }
}

#[test]
fn layer_tables_are_parsed_from_json_with_the_parse_error_quoted() {
    assert_eq!(parse_layers(""), Ok(None));
    assert_eq!(parse_layers("  \n"), Ok(None));
    let text = r#"[{"thickness":0.04,"passing":[100,100,100,100,95,76.5,53],"air_voids":3,"asphalt":6},
        {"thickness":0.06,"passing":[100,100,95,85,71,61,41],"air_voids":4,"asphalt":5},
        {"thickness":0.08,"passing":[100,95,82.5,74,66.5,55,38],"air_voids":5,"asphalt":5}]"#;
    let t = parse_layers(text).unwrap().unwrap();
    let spec = SpecimenSpec {
        kind: Kind::Seed002,
        thickness: 0.18,
        ..SpecimenSpec::default()
    };
    assert_eq!(
        t,
        seed_table(&spec)
            .iter()
            .zip(&t)
            .map(|(s, u)| LayerSpec {
                thickness: u.thickness,
                ..s.clone()
            })
            .collect::<Vec<_>>()
    );
    assert_eq!(t[1].passing.unwrap()[6], 41.0);
    let base = parse_layers(r#"[{"thickness":0.18,"air_voids":0}]"#)
        .unwrap()
        .unwrap();
    assert_eq!((base[0].passing, base[0].asphalt), (None, None));
    for (bad, needle) in [
        ("[{\"thickness\":0.04}]", "missing field `air_voids`"),
        (
            "[{\"thickness\":0.04,\"air_voids\":3,\"passing\":[100,100,95]}]",
            "invalid length 3, expected an array of length 7",
        ),
        (
            "[{\"thickness\":0.04,\"air_voids\":3,\"airvoids\":3}]",
            "unknown field `airvoids`",
        ),
        ("thickness=0.04", "expected ident at line 1 column 2"),
    ] {
        let e = parse_layers(bad).unwrap_err();
        assert!(
            e.contains(needle) && e.contains("not a JSON list of layers"),
            "{e}"
        );
    }
    assert_eq!(SIEVES.len(), 7);
}
