//! One step of the control loop (`control::ControlLoop`) flying FADSC+FAESO on four
//! channels: fuzzy bandwidth and rho, observer update with the nominal model f(x_hat),
//! control law, thruster allocation; with the fault detector too; and one test of the
//! detector alone; FADSC+RFAESO, the rate-extended observer, and FADSC+NRESO, the
//! daemon's default (issue 13's target: at most 1.5 times FADSC+FAESO's step). Target
//! (issue 2): median <= 1 us for the step without the detector.

use std::hint::black_box;
use std::path::PathBuf;

use control::alloc::{Allocator, Mode};
use control::control_loop::{Detection, Manual};
use control::fdi::{Detector, FdiConfig, Inertial};
use control::{ControlLoop, Controller, ControllersFile};
use criterion::{Criterion, criterion_group, criterion_main};
use guidance::{PaperTrajectory, ReferenceSource};
use model::{FrameConfig, Vector4, VehicleConfig, load_toml};

fn config(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../config")
        .join(rel)
}

fn bench(c: &mut Criterion) {
    let specs = load_toml::<ControllersFile>(&config("controllers.toml"))
        .unwrap()
        .validate()
        .unwrap();
    let vehicle = load_toml::<VehicleConfig>(&config("vehicle.toml"))
        .unwrap()
        .validate()
        .unwrap();
    let mut group = c.benchmark_group("control_step");
    for frame_name in ["paper", "vectored6"] {
        let frame = load_toml::<FrameConfig>(&config(&format!("frames/{frame_name}.toml")))
            .unwrap()
            .validate()
            .unwrap();
        // FADSC+RFAESO: the paper's scheme with the rate-extended observer (a fourth
        // state, `observer_rate`), issue 13's candidate (research/candidates).
        let mut rfaeso = specs
            .iter()
            .find(|s| s.name == "FADSC+FAESO")
            .unwrap()
            .clone();
        rfaeso.observer_rate = true;
        rfaeso.name = "FADSC+RFAESO".into();
        let mut all = specs.clone();
        all.push(rfaeso);
        for name in ["FADSC+FAESO", "FADSC+RFAESO", "FADSC+NRESO", "ASTSMC"] {
            let spec = all.iter().find(|s| s.name == name).unwrap();
            // No detector: observer, law and allocation.
            let mut lp = ControlLoop::new(spec, vehicle, &frame, None);
            let manual = Manual::default();
            let traj = PaperTrajectory;
            let h = 1e-3;
            let mut k = 0u64;
            lp.step(0.0, &Vector4::zeros(), &traj.sample(0.0), h, &manual)
                .unwrap();
            if frame_name == "paper" && name != "ASTSMC" {
                // Observer and law alone: no iteration, so the cost does not depend on
                // the values (the synthetic pose below does not answer the thrust, and
                // a saturated allocation iterates).
                let mut ctl = Controller::new(spec, vehicle);
                let mut k = 0u64;
                group.bench_function(format!("{name}: observer and law"), |b| {
                    b.iter(|| {
                        k += 1;
                        let t = (k % 100_000) as f64 * h;
                        let r = traj.sample(t);
                        let y = r.pos * 0.98 + Vector4::repeat(1e-3);
                        let out = ctl.step(black_box(&y), black_box(&r), h).unwrap();
                        black_box(out.force)
                    })
                });
            }
            group.bench_function(format!("{name} + allocation ({frame_name} frame)"), |b| {
                b.iter(|| {
                    k += 1;
                    let t = (k % 100_000) as f64 * h;
                    let r = traj.sample(t);
                    // The pose does not answer the thrust: how far the observer winds
                    // the command into saturation (where the allocation iterates)
                    // depends on the scheme, so schemes are compared on the observer
                    // and law alone (above).
                    let y = r.pos * 0.98 + Vector4::repeat(1e-3);
                    let step = lp
                        .step(t, black_box(&y), black_box(&r), h, &manual)
                        .unwrap();
                    black_box(step.thrust)
                })
            });
        }
    }
    // The allocation alone on the vectored frame: a wrench it can meet, and a turn
    // while translating it cannot (120 N surge, 40 N m yaw), each mode.
    let vectored = load_toml::<FrameConfig>(&config("frames/vectored6.toml"))
        .unwrap()
        .validate()
        .unwrap();
    for mode in [Mode::Redistributed, Mode::Prioritized] {
        let mut a = Allocator::new(&vectored);
        a.set_mode(mode);
        for (what, tau) in [
            ("met", Vector4::new(40.0, 10.0, -20.0, 5.0)),
            ("saturated", Vector4::new(120.0, 0.0, 0.0, 40.0)),
        ] {
            group.bench_function(format!("allocation, {what}, {}", mode.name()), |b| {
                b.iter(|| black_box(a.allocate(black_box(&tau)).thrust))
            });
        }
    }
    // The thruster fault detector beside FADSC+FAESO (paper frame): averaged over the
    // control steps (a test every 5 ms), and one step that runs a test.
    let frame = load_toml::<FrameConfig>(&config("frames/paper.toml"))
        .unwrap()
        .validate()
        .unwrap();
    let fdi: FdiConfig =
        toml::from_str(&std::fs::read_to_string(config("fdi.toml")).unwrap()).unwrap();
    let spec = specs.iter().find(|s| s.name == "FADSC+FAESO").unwrap();
    // The allocation assumes every thruster healthy: the measurement here is not the
    // vehicle's response to the thrusts, so a declaration must not change the work
    // measured.
    let detection = Detection {
        enabled: true,
        reallocate: false,
    };
    let mut lp = ControlLoop::new(spec, vehicle, &frame, Some((fdi, detection)));
    let manual = Manual::default();
    let traj = PaperTrajectory;
    let h = 1e-3;
    let mut k = 0u64;
    group.bench_function(
        "FADSC+FAESO + allocation + fault detector (paper frame)",
        |b| {
            b.iter(|| {
                k += 1;
                let t = k as f64 * h;
                let r = traj.sample(t % 100.0);
                let y = r.pos * 0.98 + Vector4::repeat(1e-3);
                let step = lp
                    .step(t, black_box(&y), black_box(&r), h, &manual)
                    .unwrap();
                black_box(step.thrust)
            })
        },
    );
    let mut det = Detector::new(fdi, &frame, vehicle);
    let mut t = 0.0;
    let thrust = model::Vector6::from_fn(|i, _| 10.0 + i as f64);
    det.applied(&thrust);
    // Past the warm-up, so that every call below tests.
    while t < fdi.warmup + 1.0 {
        t += fdi.sample_period;
        det.step(t, &Vector4::new(t.sin(), 0.0, 0.0, 0.0), fdi.sample_period);
    }
    group.bench_function("fault detector: one test (6 thrusters x 31 onsets)", |b| {
        b.iter(|| {
            t += fdi.sample_period;
            det.step(
                t,
                black_box(&Vector4::new(t.sin(), 0.0, 0.0, 0.0)),
                fdi.sample_period,
            );
            black_box(det.last_test().statistic)
        })
    });
    // The same on the inertial residual (the sensor suite): an IMU sample with each
    // step, the velocity among the background's regressors.
    let mut det = Detector::new(fdi, &frame, vehicle);
    let mut t = 0.0;
    det.applied(&thrust);
    let imu = |t: f64| Inertial {
        accel: Some([0.1 * t.sin(), 0.0, 0.0]),
        rates: Vector4::new(0.1 * (1.0 - t.cos()), 0.0, 0.0, 0.0),
    };
    while t < fdi.warmup + 1.0 {
        t += fdi.sample_period;
        det.sense(&imu(t));
        det.step(t, &Vector4::new(t.sin(), 0.0, 0.0, 0.0), fdi.sample_period);
    }
    group.bench_function(
        "fault detector on the IMU's residual: one test (6 thrusters x 31 onsets)",
        |b| {
            b.iter(|| {
                t += fdi.sample_period;
                det.sense(black_box(&imu(t)));
                det.step(
                    t,
                    black_box(&Vector4::new(t.sin(), 0.0, 0.0, 0.0)),
                    fdi.sample_period,
                );
                black_box(det.last_test().statistic)
            })
        },
    );
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
