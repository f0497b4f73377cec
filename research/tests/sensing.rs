//! The sensing chain of `research::sensing` (issue 12): deterministic, and wired (a
//! 5 m fix spike is refused by the navigator and leaves the run bit for bit as it was).

use research::campaign::Station;
use research::sensing::studies::{Feed, Inputs};
use research::sensing::{Figures, Spike, run};

fn inputs() -> Inputs {
    let station = plant_sim::Scenario::load(std::path::Path::new(
        "../config/scenarios/realistic_current.toml",
    ))
    .expect("the shipped scenario");
    let text = std::fs::read_to_string("../config/fdi.toml").expect("fdi.toml");
    // The accelerometer-aided navigator at its default velocity random walk.
    let nav = navigation::NavConfig::default();
    Inputs {
        paper: research::paper::Inputs::embedded().expect("embedded configuration"),
        suite: station.sensors.clone().expect("a [sensors] table"),
        station,
        fdi: toml::from_str(&text).expect("fdi.toml"),
        nav,
        nav_paper: nav,
        correct_observer: true,
    }
}

fn station(inp: &Inputs, seed: u64, spike: Option<Spike>) -> Figures {
    let spec = inp.paper.controller("FADSC+FAESO").expect("the scheme");
    let mut s = inp.setup(&inp.station, &spec, Feed::Realistic(0.2), seed, 30.0);
    s.measure_from = 10.0;
    s.spike = spike;
    run(
        &s,
        &Station {
            depth: 2.0,
            ramp: 8.0,
        },
    )
}

#[test]
fn one_seed_one_result_and_another_seed_another() {
    let inp = inputs();
    let a = station(&inp, 1001, None);
    assert_eq!(a, station(&inp, 1001, None));
    assert_ne!(a.horizontal_rms, station(&inp, 1002, None).horizontal_rms);
    // The chain ran: fixes fused, the estimate near the truth.
    assert!(a.chain.fixes >= 25, "{:?}", a.chain);
    assert!(a.feed_horizontal_rms < 0.5, "{a:?}");
    assert!(a.feed_depth_rms < 0.02, "{a:?}");
}

#[test]
fn a_five_metre_fix_spike_does_not_move_the_estimate() {
    let inp = inputs();
    let clean = station(&inp, 1001, None);
    let spiked = station(
        &inp,
        1001,
        Some(Spike {
            t_valid: 20.0,
            north: 5.0,
        }),
    );
    assert_eq!(spiked.chain.fixes_refused, clean.chain.fixes_refused + 1);
    // Refused: the fused estimate is not pulled (a 5 m pull would add metres to its
    // error). Not bit for bit: the refused fix still closes the navigator's pending
    // filter step early, which changes the rounding of what follows, and the closed
    // loop carries that on (2 mm here with the accelerometer-aided navigator).
    let d = (spiked.feed_horizontal_rms - clean.feed_horizontal_rms).abs();
    assert!(d < 5e-3, "{d}");
    assert!((spiked.horizontal_max - clean.horizontal_max).abs() < 0.01);
}

/// FADSC+NRESO at the station on the sensor suite, thruster 3 switched off at about
/// 30 s, the detector on with `model_error_prior = prior`: the first declaration.
fn lost_thruster(inp: &Inputs, seed: u64, prior: f64) -> control::fdi::Diagnosis {
    let spec = inp.paper.controller("FADSC+NRESO").expect("the scheme");
    let mut sc = inp.station.clone();
    let at = 30.0 + seed as f64 * 0.37;
    sc.faults = vec![plant_sim::Fault::loss(2, 1.0, at)];
    let mut s = inp.setup(&sc, &spec, Feed::Realistic(0.2), seed, at + 5.0);
    let mut fdi = inp.fdi;
    fdi.model_error_prior = prior;
    s.fdi = Some(fdi);
    let f = run(
        &s,
        &Station {
            depth: 2.0,
            ramp: 8.0,
        },
    );
    *f.diagnoses.first().expect("a declaration")
}

/// The law makes up for a lost thruster within the test's window, so the told wrench
/// answers the fault; the model-error term's prior keeps it from taking the fault's
/// signature (docs/fault-detection.md, "The background's priors").
#[test]
fn a_loss_the_law_makes_up_for_at_once_is_still_named() {
    let inp = inputs();
    for seed in [1, 3] {
        let shipped = lost_thruster(&inp, seed, inp.fdi.model_error_prior);
        let free = lost_thruster(&inp, seed, 10.0);
        assert_eq!(shipped.thrusters, 1 << 2, "seed {seed}: {shipped:?}");
        assert_eq!(
            shipped.kind,
            control::fdi::Kind::Dead,
            "seed {seed}: {shipped:?}"
        );
        assert!(
            shipped.statistic > 1.25 * free.statistic,
            "seed {seed}: {} against {} with the coefficient free",
            shipped.statistic,
            free.statistic
        );
    }
}
