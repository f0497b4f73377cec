//! The realistic sensor suite over a real loopback socket: HIL_SENSOR at every tick
//! with the plant's specific force, rates, field and pressure; VISION_SPEED_ESTIMATE
//! and GPS_INPUT late by their latency and stamped with their time of validity;
//! HIL_SENSOR as the lockstep message without the ideal pose; the ideal pose and the
//! truth untouched by the suite; the same bytes for the same seed.

mod common;

use common::*;
use mavlink::dialects::common::{
    GPS_INPUT_DATA, GpsFixType, HIL_SENSOR_DATA, MavMessage, VISION_SPEED_ESTIMATE_DATA,
};
use model::{State, Vector4, Vector6};
use plant_sim::{Plant, Scenario};

/// 8 s at 250 Hz, open loop; noisy IMU, magnetometer and pressure, exact DVL and
/// fixes (so that their stamps and values can be checked to the bit).
const SUITE: &str = "duration = 8.0\nsensor_rate_hz = 250.0\n\
    [initial]\neta = [0.5, -0.2, 1.0, 0.3]\n[noise]\nenabled = false\n\
    [sensors]\n\
    [sensors.accel]\nsigma = 0.02\nbias = [0.05, -0.03, 0.02]\n\
    [sensors.gyro]\nsigma = 0.001\n\
    [sensors.mag]\nrate_hz = 50.0\nsigma = 0.002\n\
    [sensors.pressure]\nrate_hz = 50.0\nsigma = 0.01\n\
    [sensors.dvl]\nsigma = 0.0\nlatency = 0.02\n\
    [sensors.fix]\nsigma = 0.0\nlatency = 0.5\n";

const TICK: u64 = 4000;

#[derive(Default)]
struct Run {
    /// The ideal pose's stamps, one per tick.
    odometry: Vec<u64>,
    /// Each HIL_SENSOR with the tick it arrived in.
    hil: Vec<(u64, HIL_SENSOR_DATA)>,
    dvl: Vec<(u64, VISION_SPEED_ESTIMATE_DATA)>,
    fix: Vec<(u64, GPS_INPUT_DATA)>,
    /// The in-process plant at each tick: state and earth acceleration.
    truth: Vec<(State, Vector4)>,
}

/// Runs `body` open loop against the in-process model (the same thrusts).
fn run_open_loop(body: &str) -> Run {
    let path = scenario("sensor_suite", body);
    let sim = Sim::spawn(&path, &[]);
    let mut plant = Plant::new(&Scenario::load(&path).unwrap());
    let frame = plant.frame().clone();
    let mut held = Vector6::zeros();
    let mut c = sim.connect();
    c.heartbeat();
    let mut r = Run::default();
    while let Some(msg) = c.message() {
        let tick = r.odometry.len() as u64;
        match msg {
            MavMessage::HIL_SENSOR(h) => r.hil.push((tick, h)),
            MavMessage::VISION_SPEED_ESTIMATE(v) => r.dvl.push((tick, v)),
            MavMessage::GPS_INPUT(g) => r.fix.push((tick, g)),
            MavMessage::ODOMETRY(o) => {
                // The session's IMU: the mean acceleration over the tick that ended
                // here (at the first tick, the acceleration at rest).
                let accel = if tick == 0 {
                    plant.earth_acceleration(&held)
                } else {
                    plant.mean_acceleration()
                };
                r.truth.push((*plant.state(), accel));
                r.odometry.push(o.time_usec);
                let u = command(o.time_usec as f64 * 1e-6);
                c.controls(o.time_usec, u, true);
                held = Vector6::from_fn(|k, _| frame.thrust_of_command(k, f64::from(u[k])));
                plant.advance(TICK as f64 * 1e-6, &held);
            }
            _ => {}
        }
    }
    let (status, err) = sim.wait();
    assert!(status.success(), "{err}");
    r
}

fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (
        m,
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt(),
    )
}

#[test]
fn hil_sensor_goes_out_at_every_tick_with_the_plants_motion() {
    let r = run_open_loop(SUITE);
    assert_eq!(r.odometry.len(), 2000);
    assert_eq!(r.hil.len(), 2000, "one HIL_SENSOR per 4 ms tick: 250 Hz");
    // The expected values from the definitions (docs/sensors.md), not from the crate.
    let (bh, bz) = (
        0.5 * 60f64.to_radians().cos(),
        0.5 * 60f64.to_radians().sin(),
    );
    let (mut acc, mut gyro, mut mag, mut depth) =
        ([vec![], vec![], vec![]], vec![], vec![], vec![]);
    for (k, (tick, h)) in r.hil.iter().enumerate() {
        let k = k as u64;
        assert_eq!((*tick, h.time_usec, h.id), (k, r.odometry[k as usize], 0));
        assert_eq!(
            h.time_usec,
            k * TICK,
            "the tick's stamp, before its ODOMETRY"
        );
        let slow = if k % 5 == 0 { 0b1_1011_1100_0000 } else { 0 };
        assert_eq!(h.fields_updated.bits(), 0b11_1111 | slow, "tick {k}");
        let (s, a) = r.truth[k as usize];
        let (sn, cs) = s.eta[3].sin_cos();
        // R_z(psi)^T (a - (0, 0, g)): at rest (0, 0, -g).
        let f = [
            cs * a[0] + sn * a[1],
            -sn * a[0] + cs * a[1],
            a[2] - 9.80665,
        ];
        for (i, v) in [h.xacc, h.yacc, h.zacc].into_iter().enumerate() {
            acc[i].push(f64::from(v) - f[i]);
        }
        gyro.push(f64::from(h.zgyro) - s.nu[3]);
        assert!(h.xgyro.abs() < 0.006 && h.ygyro.abs() < 0.006);
        if slow != 0 {
            let m = [bh * cs, -bh * sn, bz];
            mag.extend(
                [h.xmag, h.ymag, h.zmag]
                    .iter()
                    .zip(m)
                    .map(|(v, t)| f64::from(*v) - t),
            );
            let p = (101_325.0 + 1025.0 * 9.80665 * s.eta[2]) / 100.0;
            // 6 sigma: 1 cm of depth is 1.005 hPa.
            assert!((f64::from(h.abs_pressure) - p).abs() < 6.0 * 1.005, "{p}");
            depth.push(-f64::from(h.pressure_alt) - s.eta[2]);
            assert_eq!(h.temperature, 15.0);
        }
    }
    for (i, bias) in [0.05, -0.03, 0.02].into_iter().enumerate() {
        let (m, sd) = mean_sd(&acc[i]);
        println!("accel {i}: error mean {m:.5} (bias {bias}), sd {sd:.5} (0.02)");
        assert!((m - bias).abs() < 2.5e-3 && (sd / 0.02 - 1.0).abs() < 0.08);
    }
    for (name, x, sigma) in [
        ("gyro z", &gyro, 0.001),
        ("mag", &mag, 0.002),
        ("depth", &depth, 0.01),
    ] {
        let (m, sd) = mean_sd(x);
        println!(
            "{name}: error mean {m:.6}, sd {sd:.6} ({sigma}), {} samples",
            x.len()
        );
        assert!(m.abs() < 5.0 * sigma / (x.len() as f64).sqrt() && (sd / sigma - 1.0).abs() < 0.15);
    }
}

#[test]
fn dvl_and_fixes_carry_their_time_of_validity_and_arrive_late() {
    let r = run_open_loop(SUITE);
    // 5 Hz, 20 ms (5 ticks) late: the samples of 0 to 7.8 s.
    assert_eq!(r.dvl.len(), 40);
    for (k, (tick, v)) in r.dvl.iter().enumerate() {
        assert_eq!(v.usec, k as u64 * 200_000);
        assert_eq!(tick * TICK, v.usec + 20_000, "arrival = validity + latency");
        let nu = r.truth[(v.usec / TICK) as usize].0.nu;
        assert_eq!((v.x, v.y, v.z), (nu[0] as f32, nu[1] as f32, nu[2] as f32));
        assert_eq!(v.covariance, [0.0; 9]);
    }
    // 1 Hz, 0.5 s late: the fixes of 0 to 7 s, each in the tick 125 ticks after it.
    assert_eq!(r.fix.len(), 8);
    let origin = [43.295, 5.37];
    for (k, (tick, g)) in r.fix.iter().enumerate() {
        assert_eq!(g.time_usec, k as u64 * 1_000_000, "time of validity");
        assert_eq!(tick * TICK, g.time_usec + 500_000, "arrival");
        assert_eq!((g.time_week, g.time_week_ms), (2400, k as u32 * 1000));
        assert_eq!(g.fix_type, GpsFixType::GPS_FIX_TYPE_3D_FIX);
        let eta = r.truth[(g.time_usec / TICK) as usize].0.eta;
        // The daemon's flat earth (mission::items::check::Origin::to_local).
        let r = 6_378_137.0;
        let n = (f64::from(g.lat) * 1e-7 - origin[0]).to_radians() * r;
        let e =
            (f64::from(g.lon) * 1e-7 - origin[1]).to_radians() * r * origin[0].to_radians().cos();
        // degE7 quantization: 5.6 mm north, 4.1 mm east at most.
        assert!(
            (n - eta[0]).abs() < 6e-3 && (e - eta[1]).abs() < 5e-3,
            "{n} {e} {eta}"
        );
    }
    // The vehicle moved between validity and arrival: the stamp matters.
    let (_, g) = &r.fix[7];
    let moved = r.truth[1875].0.eta - r.truth[1750].0.eta;
    assert!(
        moved[0].hypot(moved[1]) > 0.02,
        "{moved} for fix {}",
        g.time_usec
    );
}

#[test]
fn without_the_ideal_pose_hil_sensor_drives_lockstep() {
    let body = "duration = 2.0\nsensor_rate_hz = 250.0\n[sensors]\nideal_pose = false\n\
        [sensors.accel]\n[sensors.fix]\n";
    let path = scenario("no_ideal_pose", body);
    let json = tmp("no_ideal_pose.json");
    let sim = Sim::spawn(&path, &["--summary", json.to_str().unwrap()]);
    let mut c = sim.connect();
    c.heartbeat();
    let (mut hil, mut fixes) = (0u64, 0u64);
    while let Some(msg) = c.message() {
        match msg {
            MavMessage::HIL_SENSOR(h) => {
                assert_eq!(h.time_usec, hil * TICK);
                c.controls(h.time_usec, [0.2; 6], true);
                hil += 1;
            }
            MavMessage::GPS_INPUT(_) => fixes += 1,
            MavMessage::ODOMETRY(_) => panic!("ODOMETRY without the ideal pose"),
            _ => {}
        }
    }
    let (status, err) = sim.wait();
    assert!(status.success(), "{err}");
    // 2 s at 250 Hz; the fixes of 0 and 1 s arrive at 0.5 and 1.5 s.
    assert_eq!((hil, fixes), (500, 2));
    let s = summary(&json);
    assert_eq!(s["steps"], 500);
    assert_eq!(s["stats"]["controls_applied"], 500);
    assert_eq!(s["sensors"]["hil_sensor_sent"], 500);
    assert_eq!(s["sensors"]["accel"]["samples"], 501);
}

/// Every ODOMETRY (its Debug text, NaN fields included) and the truth CSV of an open
/// loop run of `body`.
fn ideal_pose_and_truth(name: &str, body: &str) -> (Vec<String>, String) {
    let path = scenario(name, body);
    let truth = tmp(&format!("{name}_truth.csv"));
    let sim = Sim::spawn(&path, &["--truth", truth.to_str().unwrap()]);
    let mut c = sim.connect();
    c.heartbeat();
    let mut odometry = vec![];
    while let Some(o) = c.odometry() {
        c.controls(o.time_usec, command(o.time_usec as f64 * 1e-6), true);
        odometry.push(format!("{o:?}"));
    }
    assert!(sim.wait().0.success());
    (odometry, std::fs::read_to_string(truth).unwrap())
}

#[test]
fn the_suite_changes_neither_the_ideal_pose_nor_the_truth() {
    let base = "duration = 2.0\nsensor_rate_hz = 250.0\n\
        [disturbance]\nkind = \"paper\"\nscale = 20.0\n[noise]\nsigma_position = 0.01\n";
    let suite = "[sensors]\n[sensors.accel]\n[sensors.gyro]\n[sensors.mag]\n[sensors.pressure]\n\
        [sensors.dvl]\nlock_loss_probability = 0.5\n[sensors.fix]\noutlier_probability = 0.5\n";
    let (pose, truth) = ideal_pose_and_truth("without_suite", base);
    let (pose_s, truth_s) = ideal_pose_and_truth("with_suite", &format!("{base}{suite}"));
    assert_eq!(pose.len(), 500);
    assert_eq!(pose, pose_s, "the same ODOMETRY, noise included");
    assert_eq!(truth, truth_s, "the same truth CSV, byte for byte");
}

/// Every byte plant-sim sends in a closed-loop run of the realistic scenario (its
/// ideal pose and sensors, the controls a function of the ODOMETRY) under `seed`.
fn bytes(seed: &str) -> Vec<u8> {
    let text = std::fs::read_to_string(config("scenarios/realistic.toml"))
        .unwrap()
        .replace("\"../", &format!("\"{}/", config("").display()))
        .replace(
            "sensor_rate_hz = 250.0",
            "sensor_rate_hz = 250.0\nduration = 3.0",
        );
    let path = tmp(&format!("realistic_{seed}.toml"));
    std::fs::write(&path, text).unwrap();
    let sim = Sim::spawn(&path, &["--seed", seed]);
    let mut c = sim.connect();
    c.heartbeat();
    let mut out = vec![];
    while let Some((frame, msg)) = c.frame() {
        out.extend(frame);
        if let MavMessage::ODOMETRY(o) = msg {
            let u = (-2.0 * (o.z - 1.0)).clamp(-1.0, 1.0);
            c.controls(o.time_usec, [0.1, -0.1, 0.1, -0.1, u, u], true);
        }
    }
    assert!(sim.wait().0.success());
    out
}

#[test]
fn the_same_seed_gives_the_same_bytes() {
    let a = bytes("5");
    assert!(a.len() > 750 * 70, "{} bytes", a.len());
    assert!(a == bytes("5"), "two runs with seed 5 differ");
    assert!(a != bytes("6"), "the seed must change the sensors");
}

#[test]
fn a_bad_sensors_table_is_refused_field_by_field() {
    let body = "sensor_rate_hz = 250.0\n[sensors]\nideal_pose = false\n\
        [sensors.dvl]\nrate_hz = 7.0\nbias = [0.1, 0.2]\nlock_losses = [[5.0, 2.0]]\n\
        [sensors.fix]\nlatency = 0.501\norigin = [95.0, 0.0]\n";
    let err = Scenario::load(&scenario("bad_sensors", body))
        .unwrap_err()
        .to_string();
    println!("{err}");
    for field in [
        "sensors.dvl.rate_hz: the period 1/7 s must be a whole number of lockstep ticks",
        "sensors.dvl.bias: needs one number or an array of 3",
        "sensors.dvl.lock_losses[0]",
        "sensors.fix.latency: 0.501 s must be a whole number of lockstep ticks of 0.004 s",
        "sensors.fix.origin[0]: 95 is out of range",
        "sensors.ideal_pose: false needs HIL_SENSOR",
    ] {
        assert!(err.contains(field), "{field} missing from:\n{err}");
    }
    let typo = scenario("typo_sensors", "[sensors.gyro]\nsigmaa = 0.1\n");
    let err = Scenario::load(&typo).unwrap_err().to_string();
    assert!(err.contains("unknown field `sigmaa`"), "{err}");
}
