//! Coarse aggregates as rigid clumps (`AggregateModel::RigidClump`): one dem_engine clump
//! per aggregate, no contacts inside it, the specimen's mass kept, members moving with
//! their rigid body, the loaded specimen coming to rest on its support, deterministic, a
//! cache entry of its own, and settling under gravity with damping (`Pavement::settle`).

use std::collections::HashMap;

use pavement::model::{Cohesion, Grid, Pavement, PavementParams};
use pavement::specimen::{AggregateModel, CacheOutcome, Kind, Specimen, SpecimenSpec};
use pavement::stats::PHASE_PAIRS;

/// Seed 002's three layers at a quarter thickness, 0.04 × 0.04 × 0.045 m (10 × 10 × 11
/// balls of 2 mm), settled skeleton.
fn spec(model: AggregateModel) -> SpecimenSpec {
    SpecimenSpec {
        kind: Kind::Seed002,
        length: 0.04,
        width: 0.04,
        thickness: 0.045,
        r_min: 0.002,
        r_max: 0.002,
        density: 2400.0,
        seed: 3,
        aggregate_model: model,
        ..SpecimenSpec::default()
    }
}

/// The whole top loaded at `p` (grid of one node per surface ball).
fn loaded(model: AggregateModel, p: f64) -> Pavement {
    let s = spec(model);
    let sp = Specimen::generate(&s).unwrap();
    let (a, n) = (0.004, 10);
    let grid = Grid {
        nx: n,
        ny: n,
        dx: a,
        dy: a,
        y_centre: 0.02,
    };
    let params = PavementParams {
        local_damping: 0.7,
        friction: 0.0,
        cohesion: Some(Cohesion::for_r_min(s.r_min)),
        ..PavementParams::default()
    };
    let mut pave = Pavement::new(&sp, params, grid).unwrap();
    let fz = vec![-p * a * a; n * n];
    let zero = vec![0.0; n * n];
    pave.set_field(0.02, &zero, &zero, &fz);
    pave
}

#[test]
fn a_clump_specimen_has_the_mass_of_its_balls_one_clump_per_aggregate_and_its_step_from_the_clumps()
{
    let sp = Specimen::generate(&spec(AggregateModel::RigidClump)).unwrap();
    let pave = loaded(AggregateModel::RigidClump, 0.0);
    let bonded = loaded(AggregateModel::BondedCluster, 0.0);
    let m_ball = 2400.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.002f64.powi(3);
    let balls = pave.len() as f64;
    assert!(
        (pave.mass() / (balls * m_ball) - 1.0).abs() < 1e-12,
        "mass {} kg against {} balls of {m_ball} kg",
        pave.mass(),
        balls
    );
    assert!((pave.weight() - 9.81 * pave.mass()).abs() < 1e-12 * pave.weight());
    // one clump per aggregate still in the model (pruning removes whole bodies)
    let ids = pave.initial_positions().len();
    assert_eq!(ids, pave.len());
    let st = &pave.simulation().state;
    let members: usize = st.clumps.iter().map(|c| c.members.len()).sum();
    let coarse = sp
        .tag
        .iter()
        .filter(|&&t| pavement::specimen::phase_of(t) == 1)
        .count();
    let aggregates: std::collections::HashSet<u32> = sp
        .cluster
        .iter()
        .copied()
        .filter(|&c| c != u32::MAX)
        .collect();
    println!(
        "{} balls ({} pruned), {} clumps of {members} balls ({coarse} coarse balls, {} aggregates), dt {:.3e} s (bonded clusters {:.3e} s), limits {:?}",
        pave.len(),
        pave.pruned(),
        st.clumps.len(),
        aggregates.len(),
        pave.dt(),
        bonded.dt(),
        pave.step_limits()
    );
    assert!(st.clumps.len() <= aggregates.len() && st.clumps.len() + 3 >= aggregates.len());
    assert!(members <= coarse && members + pave.pruned() >= coarse);
    for c in &st.clumps {
        let m: f64 = c.members.len() as f64 * m_ball;
        assert!(
            (c.mass / m - 1.0).abs() < 1e-12,
            "clump mass {} vs {m}",
            c.mass
        );
    }
    // the mastic bounds the free spheres' step (10x the bonded clusters' at ratio 10, whose
    // law takes the aggregate stiffness for every ball); the members bonded stone on
    // stone bound the step by the clump's point mass
    let (free, stone, _) = pave.step_limits();
    assert!(free > 3.0 * stone, "limits {free} {stone}");
    assert!(
        (pave.dt() - 0.15 * free.min(stone)).abs() < 1e-12 * pave.dt(),
        "dt {} from the limits {free}, {stone}",
        pave.dt()
    );
    // a one-ball clump opposes its ball's mass, as a free ball: the engine's stand-in mass
    // takes the lever arm at the true radius (CohesiveBurgers::lever_arm), not the radius
    // inflated by the bond reach (0.87 m and a 7 % smaller step before 2026-12-20)
    let sim = pave.simulation();
    let singles: Vec<_> = st.clumps.iter().filter(|c| c.members.len() == 1).collect();
    assert!(!singles.is_empty());
    for c in &singles {
        let m = sim.critical_mass(c.members[0]);
        assert!(
            (m / c.mass - 1.0).abs() < 1e-8,
            "stand-in {m} of {}",
            c.mass
        );
    }
    // so the one-ball aggregates bonded stone on stone set the step as in the bonded
    // clusters (where every ball is bounded by the aggregate bond)
    assert!(
        (pave.dt() / bonded.dt() - 1.0).abs() < 1e-6,
        "dt rigid {} bonded {}",
        pave.dt(),
        bonded.dt()
    );
    // the bonded clusters' model has no clumps and its mass is the same balls'
    assert_eq!(bonded.clumps(), 0);
    assert!((bonded.mass() / (bonded.len() as f64 * m_ball) - 1.0).abs() < 1e-12);
}

#[test]
fn rigid_clumps_have_no_contacts_inside_their_members_move_rigidly_and_the_load_reaches_the_base() {
    let p = 0.7e6;
    let mut pave = loaded(AggregateModel::RigidClump, p);
    let x0: Vec<_> = pave.initial_positions().to_vec();
    let load = -pave.applied_force().z;
    assert!((load - p * 0.04 * 0.04).abs() < 1e-9 * load, "load {load}");
    let mut history = Vec::new();
    for _ in 0..6 {
        pave.advance(0.5e-3).unwrap();
        history.push(-pave.bottom_force().z);
    }
    let st = &pave.simulation().state;
    let parts = &st.particles;
    // no contact (bond or touch) between two members of one clump, none counted internal
    let body: HashMap<u32, u32> = (0..parts.len())
        .map(|i| (parts.gid[i], parts.body[i]))
        .collect();
    let contacts = pave.simulation().contact_forces();
    let (mut clump_pairs, mut stone) = (0, 0);
    for c in &contacts {
        let Some(j) = c.j else { continue };
        let (bi, bj) = (body[&c.i], body[&j]);
        assert!(
            bi == dem_engine::NO_BODY || bi != bj,
            "contact {} - {j} inside clump {bi}",
            c.i
        );
        if bi != dem_engine::NO_BODY && bj != dem_engine::NO_BODY {
            clump_pairs += 1;
            if c.force.norm() > 0.0 {
                stone += 1;
            }
        }
    }
    assert!(
        clump_pairs > 0 && stone > 0,
        "stone-on-stone contacts {clump_pairs}"
    );
    let (_, layers) = pave.all_contact_stats(3);
    for (l, s) in layers.iter().enumerate() {
        assert_eq!(s.internal.count, 0, "layer {l}");
        let cc = PHASE_PAIRS.iter().position(|&q| q == (1, 1)).unwrap();
        assert!(
            s.normal[cc].count > 0,
            "layer {l}: no coarse-coarse contacts"
        );
    }
    // members follow their clump: distances kept, v = V + w x r
    let mut worst_d: f64 = 0.0;
    let mut worst_v: f64 = 0.0;
    let mut moved: f64 = 0.0;
    for c in &st.clumps {
        let w = c.omega();
        for (a, &ga) in c.members.iter().enumerate() {
            let ia = parts.idx(ga);
            let v = c.vel + w.cross(&(parts.pos[ia] - c.pos));
            worst_v = worst_v.max((parts.vel[ia] - v).norm());
            moved = moved.max((parts.pos[ia] - x0[ga as usize]).norm());
            for &gb in &c.members[a + 1..] {
                let ib = parts.idx(gb);
                let now = (parts.pos[ia] - parts.pos[ib]).norm();
                let then = (x0[ga as usize] - x0[gb as usize]).norm();
                worst_d = worst_d.max((now - then).abs());
            }
        }
    }
    println!(
        "largest member move {moved:.3e} m, distance change {worst_d:.3e} m, velocity defect {worst_v:.3e} m/s"
    );
    assert!(moved > 1e-6, "the clumps moved under the load: {moved}");
    assert!(
        worst_d < 1e-12,
        "distances inside a clump changed by {worst_d} m"
    );
    assert!(
        worst_v < 1e-12,
        "member velocities off the rigid motion by {worst_v}"
    );
    // equilibrium: the bottom carries the plate and the weight, and stays put
    let target = load + pave.weight();
    println!(
        "bottom reaction every 0.5 ms: {history:?} N against {target:.2} N (load {load:.1} N + weight {:.2} N)",
        pave.weight()
    );
    // measured 2026-12-20: 1120.8245 N against 1120.8245 N at 3 ms (2e-8), 1121.45 N at 0.5 ms
    let last = *history.last().unwrap();
    assert!(
        (last / target - 1.0).abs() < 1e-3,
        "bottom {last} N against {target} N"
    );
    assert!(
        (history[4] / last - 1.0).abs() < 1e-4,
        "still moving: {history:?}"
    );
}

#[test]
fn a_rigid_clump_run_is_deterministic() {
    let run = || {
        let mut pave = loaded(AggregateModel::RigidClump, 0.7e6);
        pave.advance(2e-4).unwrap();
        let p = &pave.simulation().state.particles;
        let mut out: Vec<(u32, [u64; 3])> = (0..p.len())
            .map(|i| {
                let x = p.pos[i];
                (p.gid[i], [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()])
            })
            .collect();
        out.sort();
        (out, pave.bottom_force().z.to_bits())
    };
    assert!(run() == run(), "two runs differ");
}

#[test]
fn the_specimen_cache_is_rebuilt_when_the_aggregate_model_changes() {
    let dir = std::env::temp_dir().join(format!("pavement-clump-cache-{}", std::process::id()));
    let (bonded, clump) = (
        spec(AggregateModel::BondedCluster),
        spec(AggregateModel::RigidClump),
    );
    assert_ne!(
        Specimen::cache_path(&bonded, &dir),
        Specimen::cache_path(&clump, &dir)
    );
    let (a, first) = Specimen::load_or_generate(&bonded, &dir).unwrap();
    let (_, again) = Specimen::load_or_generate(&bonded, &dir).unwrap();
    let (b, other) = Specimen::load_or_generate(&clump, &dir).unwrap();
    let (_, other_again) = Specimen::load_or_generate(&clump, &dir).unwrap();
    assert_eq!(
        (first, again, other, other_again),
        (
            CacheOutcome::Generated,
            CacheOutcome::Loaded,
            CacheOutcome::Generated,
            CacheOutcome::Loaded
        )
    );
    // the same balls and aggregates; the spec (and so the model built on it) differs
    assert_eq!((&a.pos, &a.cluster), (&b.pos, &b.cluster));
    assert_eq!(b.spec.aggregate_model, AggregateModel::RigidClump);
    // a file written before the model was part of the spec (format 2, no field) is rebuilt
    let path = Specimen::cache_path(&bonded, &dir);
    let text = std::fs::read_to_string(&path).unwrap();
    let old = text
        .replacen(
            &format!("\"format\":{}", pavement::specimen::CACHE_FORMAT),
            "\"format\":2",
            1,
        )
        .replace(",\"aggregate_model\":\"BondedCluster\"", "");
    assert_ne!(old, text);
    std::fs::write(&path, old).unwrap();
    let (_, rebuilt) = Specimen::load_or_generate(&bonded, &dir).unwrap();
    assert_eq!(rebuilt, CacheOutcome::Generated);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_rigid_clump_specimen_settled_under_gravity_with_damping_stays_at_rest_undamped() {
    // the model undamped (as the FMU's cohesive default), gravity on, no load
    let build = || {
        let s = spec(AggregateModel::RigidClump);
        let sp = Specimen::generate(&s).unwrap();
        let grid = Grid {
            nx: 2,
            ny: 2,
            dx: 0.004,
            dy: 0.004,
            y_centre: 0.02,
        };
        let params = PavementParams {
            local_damping: 0.0,
            friction: 0.0,
            cohesion: Some(Cohesion::for_r_min(s.r_min)),
            ..PavementParams::default()
        };
        Pavement::new(&sp, params, grid).unwrap()
    };
    let vmax = |pave: &Pavement| {
        let p = &pave.simulation().state.particles;
        p.vel.iter().map(|v| v.norm()).fold(0.0, f64::max)
    };
    let sag = |pave: &Pavement| {
        let p = &pave.simulation().state.particles;
        let x0 = pave.initial_positions();
        (0..p.len())
            .map(|i| (p.pos[i] - x0[p.gid[i] as usize]).norm())
            .fold(0.0, f64::max)
    };
    // bonded in place at zero force, the undamped specimen rings under its own weight
    let mut raw = build();
    raw.advance(1e-3).unwrap();
    let (v_raw, d_raw) = (vmax(&raw), sag(&raw));
    // settled with local damping 0.7 for 3 ms, then undamped for 1 ms
    let mut pave = build();
    let (v_end, bottom) = pave.settle(3e-3, 0.7).unwrap();
    let w = pave.weight();
    assert_eq!(pave.simulation().state.time, 0.0);
    assert_eq!(pave.simulation().params().local_damping, 0.0);
    pave.advance(1e-3).unwrap();
    let (v_after, d_after) = (vmax(&pave), sag(&pave));
    println!(
        "unsettled: max speed {v_raw:.3e} m/s, max move {d_raw:.3e} m; settled: speed at the end of settling {v_end:.3e} m/s, bottom {:.4} N against the weight {w:.4} N; 1 ms undamped after: max speed {v_after:.3e} m/s, max move {d_after:.3e} m, bottom {:.4} N",
        -bottom.z,
        -pave.bottom_force().z
    );
    // measured 2026-12-20: unsettled 5.95e-4 m/s and 3.8e-8 m; settled 9.9e-14 m/s at the end
    // of settling, then 2.6e-13 m/s and 3.6e-18 m; bottom = weight to 1e-4
    assert!(
        (-bottom.z / w - 1.0).abs() < 1e-3,
        "bottom {bottom:?} against {w}"
    );
    assert!(
        (-pave.bottom_force().z / w - 1.0).abs() < 1e-3,
        "bottom after {:?} against {w}",
        pave.bottom_force()
    );
    assert!(v_after < 1e-6 * v_raw, "{v_after} against {v_raw}");
    assert!(d_after < 1e-6 * d_raw, "{d_after} against {d_raw}");
}
