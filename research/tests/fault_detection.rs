//! The fault detector in the in-process loop (the `faults` binary runs the whole
//! campaign): a few cases of its grid, each with what it must show.

use control::fdi::{FdiConfig, Kind};
use research::campaign::{Case, Outcome, run_case, run_station};
use research::paper::Inputs;

fn setup() -> (plant_sim::Scenario, control::ControllerSpec, FdiConfig) {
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

/// A loaded case (10 N or more lost at once), declared within 1 s and isolated right.
fn declared_within_a_second(c: &Case, o: &Outcome) {
    assert!(o.step >= 10.0, "{c:?} is a loaded case: {} N lost", o.step);
    let delay = o
        .delay
        .unwrap_or_else(|| panic!("{c:?} missed: {:?}", o.diagnoses));
    assert!(delay <= 1.0, "{c:?}: {delay} s");
    assert!(o.correct(), "{c:?}: {:?}", o.diagnoses);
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
        declared_within_a_second(&c, &o);
        assert_eq!(o.false_alarms, 0, "{c:?}");
        assert!(
            (o.estimate - (1.0 - c.loss)).abs() <= 0.2,
            "{c:?}: estimate {}",
            o.estimate
        );
    }
}

/// Under 30 % parameter uncertainty the observer reads a total loss as an effectiveness
/// of about -0.43 (`fdi`'s `glr`, `PLAUSIBLE`). Under FADSC+NRESO, the daemon's
/// default, the fit of this loss passes -0.25 before its onset is confirmed: a test
/// that judged only -0.25..1.25 never declared it.
#[test]
fn a_total_loss_read_through_the_inertia_error_is_declared_under_the_default() {
    let (base, _, cfg) = setup();
    let spec = Inputs::embedded()
        .unwrap()
        .controller("FADSC+NRESO")
        .unwrap();
    let c = case(1, 1.0, 200.0, -0.3, 6.77);
    let o = run_case(&base, &spec, &cfg, &c, true);
    declared_within_a_second(&c, &o);
    assert!(
        o.diagnoses
            .iter()
            .any(|d| d.kind == Kind::Dead && d.thrusters == 1),
        "{:?}",
        o.diagnoses
    );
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

/// The station-keeping plant of the noise tests: the vectored frame in a 0.3 m/s
/// current, noise 1e-3 m and 1e-3 rad (`config/scenarios/noisy_current.toml`), the
/// current from `heading` (rad from north).
fn noisy_current(heading: f64) -> plant_sim::Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../config/scenarios/noisy_current.toml");
    let mut s = plant_sim::Scenario::load(&path).unwrap();
    assert_eq!(s.noise.sigma_position, 1e-3);
    assert_eq!(s.noise.sigma_yaw, 1e-3);
    s.disturbance = plant_sim::Disturbance::Current {
        velocity: model::Vector4::new(0.3 * heading.cos(), 0.3 * heading.sin(), 0.0, 0.0),
    };
    s
}

#[test]
fn noise_in_a_current_switches_no_thruster_off() {
    // 100 times the paper's noise: the detector calibrated at the paper's declared
    // thrusters 5 and 6 lost (seed 2, current from the north) and cascades at 1e-4.
    let (_, spec, cfg) = setup();
    for heading in [0.0, std::f64::consts::FRAC_PI_2] {
        let base = noisy_current(heading);
        for seed in [1, 2] {
            let o = run_station(&base, &spec, &cfg, seed, None, 40.0);
            println!(
                "current from {heading} rad, seed {seed}: {:?}, excursion {:.3} m",
                o.diagnoses, o.excursion
            );
            assert!(
                o.diagnoses.is_empty(),
                "{heading} rad, seed {seed}: {:?}",
                o.diagnoses
            );
            assert_eq!(o.effectiveness, model::Vector6::repeat(1.0));
            assert!(
                o.excursion < 0.1,
                "{heading} rad, seed {seed}: {:.3} m",
                o.excursion
            );
        }
    }
}

#[test]
fn a_loaded_75_percent_loss_is_still_declared_in_that_noise() {
    // At 1e-3 m the noise floor is about 17 N per channel: only large steps show (the
    // campaign at 1e-3: 8 of 278 losses of 10 N or more declared). This one loses
    // 81 N (campaign grid case, thruster 4, s = 300, delta = -0.3, seed 3).
    let (mut base, spec, cfg) = setup();
    base.noise.sigma_position = 1e-3;
    base.noise.sigma_yaw = 1e-3;
    let mut c = case(4, 0.75, 300.0, -0.3, 39.56017866129284);
    c.seed = 3;
    let o = run_case(&base, &spec, &cfg, &c, true);
    println!("{:?}", o.diagnoses);
    assert!(o.step >= 50.0, "{} N lost", o.step);
    assert_eq!(o.false_alarms, 0, "{:?}", o.diagnoses);
    let delay = o
        .delay
        .unwrap_or_else(|| panic!("missed: {:?}", o.diagnoses));
    assert!(delay <= 1.0, "{delay} s");
    assert!(o.correct(), "{:?}", o.diagnoses);
}

#[test]
fn a_second_thruster_lost_within_seconds_is_the_detectors_fault() {
    // Thruster 2 losing 75 % (declared), then thruster 3 dying 1.5 s later, while
    // holding station at the paper's noise: the second loss is reported as the
    // detector's fault and at most one thruster is switched off.
    let (_, spec, cfg) = setup();
    let mut base = noisy_current(0.0);
    base.noise.sigma_position = 1e-5;
    base.noise.sigma_yaw = 1e-5;
    let faults = [(1, 0.75, 20.0), (2, 1.0, 21.5)];
    let o = research::campaign::run_station_with(&base, &spec, &cfg, 1, &faults, 30.0);
    println!("{:?}", o.diagnoses);
    assert!(
        o.diagnoses.iter().any(|d| d.kind == Kind::Inconsistent),
        "{:?}",
        o.diagnoses
    );
    let off = (0..6).filter(|&k| o.effectiveness[k] == 0.0).count();
    assert!(off <= 1, "{off} switched off: {:?}", o.diagnoses);
    let (_, t) = autopilot::daemon::faults::text(&o.diagnoses[o.diagnoses.len() - 1]);
    assert!(t.len() <= 50 && !t.starts_with("Thruster"), "{t}");
}
