//! The export layer through the C ABI of its example FMU `field_echo` (arrays sized
//! by a structural parameter, a panic hook): array round trips after reconfiguration,
//! and a panic caught, logged and poisoning only its own instance.

use fmi_export::testing::{ERROR, Fmi3, OK};

const TOKEN: &str = "{field-echo-test-fmu-1}";
const N: u32 = 1;
const U: u32 = 3;
const Y: u32 = 4;
const SUM_Y: u32 = 5;
const PANIC: u32 = 6;

fn lib() -> Fmi3 {
    // `cargo test --workspace` builds the examples into target/<profile>/examples.
    let exe = std::env::current_exe().unwrap();
    Fmi3::load(
        &exe.parent()
            .unwrap()
            .parent()
            .unwrap()
            .join("examples/libfield_echo.so"),
    )
}

#[test]
fn field_of_5000_values_round_trips_after_reconfiguration() {
    let f = lib();
    let i = f.instantiate("echo", TOKEN);
    assert_eq!(i.configure(&[(N, 5000)]), OK);
    assert_eq!(i.init(), OK);
    let u: Vec<f64> = (0..5000).map(|k| k as f64 * 0.5).collect();
    assert_eq!(i.set_f64(&[U], &u), OK);
    assert_eq!(i.step(0.0, 0.1), OK);
    let (status, y) = i.get_f64(&[Y], 5000);
    assert_eq!(status, OK);
    for (k, v) in y.iter().enumerate() {
        assert_eq!(*v, 2.0 * u[k]);
    }
    // The default size is refused now.
    assert_eq!(i.get_f64(&[Y], 3000).0, ERROR);
    assert!(i.logged(&["nValues = 3000"]));
}

#[test]
fn a_panic_is_caught_logged_and_poisons_only_its_instance() {
    let f = lib();
    let victim = f.instantiate("victim", TOKEN);
    let bystander = f.instantiate("bystander", TOKEN);
    assert_eq!(victim.init(), OK);
    assert_eq!(bystander.init(), OK);
    assert_eq!(victim.set_bool(&[PANIC], &[true]), OK);
    assert_eq!(
        victim.step(0.0, 0.1),
        ERROR,
        "a panic must come back as Error"
    );
    assert!(victim.logged(&["panic_in_step requested", "poisoned"]));
    // Every later call on the victim is refused, with a message...
    assert_eq!(victim.get_f64(&[SUM_Y], 1).0, ERROR);
    assert!(victim.logged(&["unusable after an internal error"]));
    // ...while the other instance goes on, and a new one works.
    assert_eq!(bystander.step(0.0, 0.1), OK);
    let fresh = f.instantiate("fresh", TOKEN);
    assert_eq!(fresh.init(), OK);
    assert_eq!(fresh.step(0.0, 0.1), OK);
}
