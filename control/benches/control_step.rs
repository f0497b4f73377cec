//! One control step of FADSC+FAESO on four channels: fuzzy bandwidth and rho, observer
//! update with the nominal model f(x_hat), control law, thruster allocation.
//! Target (issue 2): median <= 1 us.

use std::hint::black_box;
use std::path::PathBuf;

use control::alloc::Allocator;
use control::fdi::{Detector, FdiConfig};
use control::{Controller, ControllersFile};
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
        let alloc = Allocator::new(&frame);
        for name in ["FADSC+FAESO", "ASTSMC"] {
            let spec = specs.iter().find(|s| s.name == name).unwrap();
            let mut ctrl = Controller::new(spec, vehicle);
            let traj = PaperTrajectory;
            let h = 1e-3;
            let mut k = 0u64;
            ctrl.step(&Vector4::zeros(), &traj.sample(0.0), h).unwrap();
            group.bench_function(format!("{name} + allocation ({frame_name} frame)"), |b| {
                b.iter(|| {
                    k += 1;
                    let t = (k % 100_000) as f64 * h;
                    let r = traj.sample(t);
                    let y = r.pos * 0.98 + Vector4::repeat(1e-3);
                    let out = ctrl.step(black_box(&y), black_box(&r), h).unwrap();
                    let a = alloc.allocate(&out.body);
                    ctrl.applied(&a.achieved);
                    black_box(a.thrust)
                })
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
    let alloc = Allocator::new(&frame);
    let spec = specs.iter().find(|s| s.name == "FADSC+FAESO").unwrap();
    let mut ctrl = Controller::new(spec, vehicle);
    let mut det = Detector::new(fdi, &frame, vehicle);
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
                let out = ctrl.step(black_box(&y), black_box(&r), h).unwrap();
                det.step(t, &y, h);
                let a = alloc.allocate(&out.body);
                ctrl.applied(&a.achieved);
                det.applied(&a.thrust);
                black_box(a.thrust)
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
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
