//! Probe: is the undamped Burgers packing passive? A small wearing layer, no gravity,
//! no damping, a 1 ms vertical pulse on the surface, then free: the total mechanical
//! energy (kinetic + stored elastic) must not grow after the pulse.

use pavement::model::{Grid, Pavement, PavementParams};
use pavement::specimen::{Specimen, SpecimenSpec};

fn main() {
    let spec = SpecimenSpec {
        length: 0.06,
        width: 0.06,
        thickness: 0.02,
        r_min: 0.002,
        r_max: 0.003,
        ..SpecimenSpec::default()
    };
    let specimen = Specimen::generate(&spec).expect("specimen");
    let cohesive = std::env::args().nth(2).is_some_and(|a| a == "cohesive");
    let params = PavementParams {
        gravity: false,
        local_damping: 0.0,
        cohesion: cohesive.then(|| pavement::model::Cohesion::for_r_min(spec.r_min)),
        ..PavementParams::default()
    };
    let grid = Grid {
        nx: 7,
        ny: 7,
        dx: 0.005,
        dy: 0.005,
        y_centre: 0.03,
    };
    let mut pave = Pavement::new(&specimen, params, grid).expect("model");
    let n = grid.len();
    let pressure = std::env::args()
        .nth(1)
        .and_then(|a| a.parse::<f64>().ok())
        .unwrap_or(0.7e6);
    let f = -pressure * 0.035 * 0.035 / n as f64;
    pave.set_field(0.03, &vec![0.0; n], &vec![0.0; n], &vec![f; n]);
    println!(
        "{} particles, dt {:.3e} s, load {:.0} N",
        pave.len(),
        pave.dt(),
        f * n as f64
    );
    for k in 0..40 {
        if k == 10 {
            pave.set_field(0.03, &vec![0.0; n], &vec![0.0; n], &vec![0.0; n]);
            println!("-- load removed");
        }
        pave.advance(1e-4).expect("advance");
        let e = pave.simulation().energy();
        let ke = e.translational + e.rotational;
        println!(
            "t = {:.1} ms  kinetic {:.3e} J  elastic {:.3e} J  total {:.3e} J",
            (k + 1) as f64 * 0.1,
            ke,
            e.elastic,
            ke + e.elastic
        );
    }
}
