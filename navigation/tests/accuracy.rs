//! Accuracy on the seeded simulation of `sim`: a vehicle at ~0.5 m/s with turns and
//! depth changes, IMU 250 Hz, pressure 25 Hz (1 cm), DVL 5 Hz (1 cm/s), fixes 1 Hz
//! (0.2 m) valid 0.5 s before they arrive.

mod sim;

use navigation::{FixTiming, Kind, NavConfig, Navigator};
use sim::{Rms, Setup, Sim, feed};

/// Errors after the warm-up: horizontal (m), depth (m), heading (rad), and the mean
/// reported 1-sigma of the horizontal position (m, larger axis).
#[derive(Debug)]
struct Errors {
    horizontal: f64,
    depth: f64,
    heading: f64,
    sigma_pos: f64,
}

fn run(setup: Setup, cfg: &NavConfig, duration: f64, warmup: f64) -> (Errors, Navigator) {
    let mut sim = Sim::new(setup);
    let mut nav = Navigator::new(cfg).unwrap();
    let (mut h, mut d, mut y, mut s) = (Rms::default(), Rms::default(), Rms::default(), 0.0);
    let mut n = 0.0;
    loop {
        let tick = sim.next();
        let t = tick.truth.t;
        if t > duration {
            break;
        }
        feed(&mut nav, &tick);
        if t >= warmup {
            let est = nav.estimate(t);
            let tr = tick.truth;
            h.add((est.eta[0] - tr.n).hypot(est.eta[1] - tr.e));
            d.add(est.eta[2] - tr.z);
            y.add(model::wrap_angle(est.eta[3] - tr.psi));
            s += est.eta_sigma[0].max(est.eta_sigma[1]);
            n += 1.0;
        }
    }
    let errors = Errors {
        horizontal: h.value(),
        depth: d.value(),
        heading: y.value(),
        sigma_pos: s / n,
    };
    (errors, nav)
}

#[test]
fn nominal_accuracy() {
    let (e, nav) = run(Setup::default(), &NavConfig::default(), 300.0, 60.0);
    println!(
        "nominal, 60-300 s: horizontal RMS {:.4} m, depth RMS {:.4} m, heading RMS {:.3} deg, mean position sigma {:.4} m",
        e.horizontal,
        e.depth,
        e.heading.to_degrees(),
        e.sigma_pos
    );
    let q = nav.quality(300.0);
    let bias = Setup::default().gyro_bias;
    println!("  gyro bias {:?} (true {bias:?})", q.gyro_bias);
    for (est, truth) in q.gyro_bias.iter().zip(bias) {
        assert!((est - truth).abs() < 5e-4, "{:?}", q.gyro_bias);
    }
    for kind in Kind::ALL {
        println!("  {kind:?}: {:?}", q.counters.of(kind));
    }
    assert!(e.horizontal < 0.1, "horizontal RMS {} m", e.horizontal);
    assert!(e.depth <= 0.01, "depth RMS {} m", e.depth);
    assert!(
        e.heading.to_degrees() <= 0.5,
        "heading RMS {} deg",
        e.heading.to_degrees()
    );
    // The reported uncertainty is of the size of the error, not wildly off.
    let ratio = e.sigma_pos / (e.horizontal / 2f64.sqrt());
    assert!(
        (0.33..3.0).contains(&ratio),
        "sigma / per-axis RMS = {ratio}"
    );
    // Nothing refused in the nominal run but, at a 99.9 % gate, the odd fix.
    for kind in [Kind::Imu, Kind::Mag, Kind::Pressure, Kind::Dvl] {
        assert_eq!(q.counters.of(kind).refused_total(), 0, "{kind:?}");
    }
    assert!(q.counters.of(Kind::Fix).refused_total() <= 2);
    assert!(q.counters.of(Kind::Fix).accepted >= 297);
    let h = nav.health(300.0);
    assert!(h.attitude_ok && h.depth_ok && h.position_ok && h.velocity_ok && !h.dead_reckoning);
}

/// The same fixes fused at their time of validity and as if they were current: the
/// first is far better (the vehicle moves 0.25 m during the 0.5 s latency).
#[test]
fn delayed_fusion_beats_fusing_on_arrival() {
    let mut naive = NavConfig::default();
    naive.horizontal.fix_timing = FixTiming::AtArrival;
    let (delayed, _) = run(Setup::default(), &NavConfig::default(), 300.0, 60.0);
    let (arrival, _) = run(Setup::default(), &naive, 300.0, 60.0);
    println!(
        "horizontal RMS: fused at t_valid {:.4} m, fused at arrival {:.4} m",
        delayed.horizontal, arrival.horizontal
    );
    assert!(
        delayed.horizontal * 2.0 < arrival.horizontal,
        "{} vs {}",
        delayed.horizontal,
        arrival.horizontal
    );
}

/// From 1 s on (the first fix arrives at 0.51 s): the gyro-bias transient included.
#[test]
fn accuracy_from_the_start() {
    let (e, _) = run(Setup::default(), &NavConfig::default(), 300.0, 1.0);
    println!(
        "nominal, 1-300 s: horizontal RMS {:.4} m, depth RMS {:.4} m, heading RMS {:.3} deg",
        e.horizontal,
        e.depth,
        e.heading.to_degrees()
    );
    assert!(
        e.horizontal < 0.2 && e.depth <= 0.015 && e.heading.to_degrees() <= 1.0,
        "{e:?}"
    );
}

/// Several seeds: the accuracy is not one lucky draw.
#[test]
fn accuracy_over_seeds() {
    for seed in 2..6 {
        let setup = Setup {
            seed,
            ..Setup::default()
        };
        let (e, _) = run(setup, &NavConfig::default(), 200.0, 60.0);
        println!(
            "seed {seed}: horizontal {:.4} m, depth {:.4} m, heading {:.3} deg",
            e.horizontal,
            e.depth,
            e.heading.to_degrees()
        );
        assert!(
            e.horizontal < 0.1 && e.depth <= 0.01 && e.heading.to_degrees() <= 0.5,
            "{e:?}"
        );
    }
}
