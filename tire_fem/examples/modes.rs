//! In-plane belt modes of the default mesh (rim fixed, laterally uniform) and the
//! standing-wave critical speed. `cargo run --release -p tire_fem --example modes`
use tire_fem::Params;
use tire_fem::model::Model;

fn main() {
    // in-plane ring modes: the lateral–radial sidewall coupling is switched off (with it
    // the laterally uniform modes couple to lateral motion and the 2×2 Fourier
    // projection is only a Rayleigh–Ritz estimate)
    let p = Params {
        found_lateral_coupling: 0.0,
        ..Params::default()
    };
    let fine = Model::new(&Params {
        n_circ: 800,
        n_lat: 3,
        ..p.clone()
    });
    let model = Model::new(&p);
    println!(
        "{:>3} {:>12} {:>14} {:>9}",
        "n", "f_mesh_Hz", "f_N800_Hz", "err_%"
    );
    for n in [0usize, 1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 20, 25] {
        let f = model.ring_frequencies(n)[0] / std::f64::consts::TAU;
        let g = fine.ring_frequencies(n)[0] / std::f64::consts::TAU;
        println!("{n:>3} {f:>12.1} {g:>14.1} {:>9.2}", 100.0 * (f - g) / g);
    }
    let (v, n) = model.critical_speed();
    let (vr, nr) = model.critical_speed_upto(model.nc / 4);
    println!("critical speed: {v:.1} m/s (n = {n}); resolved modes only: {vr:.1} m/s (n = {nr})");
    println!(
        "belt mass {:.2} kg, DOFs {}, envelope nnz {}",
        model.belt_mass,
        model.ndof,
        model.k.nnz()
    );
}
