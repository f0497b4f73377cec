//! The fault detector in the in-process loop (the `faults` binary runs the whole
//! campaign): a few cases of its grid, each with what it must show.

use autopilot::campaign::{Case, run_case};
use autopilot::fdi::FdiConfig;
use autopilot::paper::Inputs;

fn setup() -> (
    plant_sim::Scenario,
    autopilot::control::ControllerSpec,
    FdiConfig,
) {
    let inputs = Inputs::embedded().unwrap();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/fdi.toml");
    let cfg: FdiConfig = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    cfg.check().unwrap();
    (
        inputs.scenario("paper_s1").unwrap(),
        inputs.controller("FADSC+FAESO").unwrap(),
        cfg,
    )
}

fn case(thruster: usize, loss: f64, scale: f64, uncertainty: f64, fault_time: f64) -> Case {
    Case {
        thruster: Some(thruster - 1),
        loss,
        fault_time,
        scale,
        uncertainty,
        seed: 1,
        disturbance_start: 0.0,
    }
}

#[test]
fn loaded_faults_are_declared_fast_and_isolated() {
    let (base, spec, cfg) = setup();
    for c in [
        case(1, 0.5, 200.0, 0.0, 10.0),
        case(3, 1.0, 300.0, -0.3, 23.4),
        case(4, 0.75, 50.0, 0.0, 20.0),
    ] {
        let o = run_case(&base, &spec, &cfg, &c, true);
        assert!(o.step >= 10.0, "{c:?} is a loaded case: {} N lost", o.step);
        assert_eq!(o.false_alarms, 0, "{c:?}");
        let delay = o
            .delay
            .unwrap_or_else(|| panic!("{c:?} missed: {:?}", o.diagnoses));
        assert!(delay <= 1.0, "{c:?}: {delay} s");
        assert!(o.correct(), "{c:?}: {:?}", o.diagnoses);
        assert!(
            (o.estimate - (1.0 - c.loss)).abs() <= 0.2,
            "{c:?}: estimate {}",
            o.estimate
        );
    }
}

#[test]
fn heave_thrusters_are_reported_as_the_pair_they_are() {
    let (base, spec, cfg) = setup();
    let o = run_case(&base, &spec, &cfg, &case(5, 1.0, 200.0, 0.0, 14.0), true);
    assert_eq!(o.group, 0b11_0000, "5 and 6 share their column in 4 DOF");
    assert_eq!(o.isolated, Some(0b11_0000), "{:?}", o.diagnoses);
}

/// The settings with the null-space probe on (N peak).
fn probing(cfg: &FdiConfig, amplitude: f64) -> FdiConfig {
    let mut c = *cfg;
    c.probe_amplitude = amplitude;
    c
}

#[test]
fn the_probe_finds_a_fault_of_an_idle_thruster() {
    // Thruster 4 carries 1.1 N when it loses 75 %: passively invisible.
    let (base, spec, cfg) = setup();
    let c = case(4, 0.75, 50.0, 0.0, 26.0);
    let passive = run_case(&base, &spec, &cfg, &c, true);
    assert!(passive.step < 1.0, "idle: {} N lost", passive.step);
    assert_eq!(passive.delay, None, "{:?}", passive.diagnoses);
    let o = run_case(&base, &spec, &probing(&cfg, 10.0), &c, true);
    println!("{:?}", o.diagnoses);
    let delay = o
        .delay
        .unwrap_or_else(|| panic!("missed: {:?}", o.diagnoses));
    assert!(delay <= 1.0, "{delay} s");
    assert!(o.exact() || o.ambiguous_reported, "{:?}", o.diagnoses);
    assert_eq!(o.resolved().map(|_| ()), Some(()), "{:?}", o.diagnoses);
    assert!(o.estimate < 0.8, "estimate {}", o.estimate);
}

#[test]
fn the_probe_tells_the_heave_pair_apart() {
    let (base, spec, cfg) = setup();
    let cfg = probing(&cfg, 10.0);
    for k in [5, 6] {
        let c = case(k, 1.0, 200.0, 0.0, 14.0);
        let o = run_case(&base, &spec, &cfg, &c, true);
        println!("thruster {k}: {:?}", o.diagnoses);
        assert!(o.correct(), "the pair first: {:?}", o.diagnoses);
        let at = o
            .resolved()
            .unwrap_or_else(|| panic!("thruster {k} not told apart: {:?}", o.diagnoses));
        assert!(at <= 1.0, "thruster {k} named {at} s after the fault");
        assert_eq!(o.estimate, 0.0, "thruster {k} switched off");
        assert_eq!(o.false_alarms, 0);
    }
}

#[test]
fn the_probe_raises_no_false_alarm_and_leaves_tracking_alone() {
    let (base, spec, cfg) = setup();
    for (scale, uncertainty) in [(300.0, 0.0), (50.0, -0.3)] {
        let c = Case::healthy(scale, uncertainty, 8);
        let quiet = run_case(&base, &spec, &cfg, &c, true);
        let o = run_case(&base, &spec, &probing(&cfg, 10.0), &c, true);
        assert!(o.diagnoses.is_empty(), "{c:?}: {:?}", o.diagnoses);
        let (a, b) = (quiet.metrics.rmset, o.metrics.rmset);
        assert!(
            (a - b).abs() <= 1e-3 * a,
            "{c:?}: RMSET {a} without, {b} with"
        );
    }
}

#[test]
fn no_false_alarm_in_fault_free_storms() {
    let (base, spec, cfg) = setup();
    for (scale, uncertainty) in [(300.0, 0.0), (300.0, -0.3), (50.0, -0.3)] {
        let c = Case::healthy(scale, uncertainty, 7);
        let o = run_case(&base, &spec, &cfg, &c, true);
        assert!(o.diagnoses.is_empty(), "{c:?}: {:?}", o.diagnoses);
        assert!(
            o.max_statistic_healthy < cfg.threshold / 2.0,
            "{c:?}: statistic {} against threshold {}",
            o.max_statistic_healthy,
            cfg.threshold
        );
    }
}

#[test]
fn a_disturbance_switched_on_abruptly_is_not_a_thruster_fault() {
    // Eq (32) switched on at its start is a step of s (0.52, 0.52, 0.15, 0) N (earth
    // frame): along no thruster's column. Without the consistency test it is declared
    // (in 97 of 102 campaign runs); with it, nothing is.
    let (base, spec, cfg) = setup();
    let mut unchecked = cfg;
    unchecked.consistency = 0.0;
    for (scale, uncertainty, start) in [(200.0, 0.0, 15.0), (300.0, -0.3, 27.6), (50.0, -0.3, 6.3)]
    {
        let mut c = Case::healthy(scale, uncertainty, 106);
        c.disturbance_start = start;
        let o = run_case(&base, &spec, &cfg, &c, true);
        assert!(o.diagnoses.is_empty(), "{c:?}: {:?}", o.diagnoses);
        if scale >= 200.0 {
            let u = run_case(&base, &spec, &unchecked, &c, true);
            assert!(!u.diagnoses.is_empty(), "{c:?}: the test would not fail");
        }
    }
}
