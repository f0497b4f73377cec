//! The controller interface: every scheme of the paper runs through one type, refuses
//! bad input without losing state, and the control loop around it (observer, law,
//! fault detector, probe, allocation) allocates nothing per step.
#![allow(unsafe_code)] // only for the counting allocator below

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::PathBuf;

use control::control_loop::{Detection, Manual};
use control::fdi::FdiConfig;
use control::{ControlLoop, Controller, ControllersFile, StepError};
use guidance::{PaperTrajectory, Reference, ReferenceSource};
use model::{FrameConfig, Vector4, VehicleConfig, load_toml};

struct Counting;

thread_local! {
    /// Allocations made by this thread (tests run on parallel threads).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

// SAFETY: forwards to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn config(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../config")
        .join(rel)
}

fn controllers() -> Vec<control::ControllerSpec> {
    load_toml::<ControllersFile>(&config("controllers.toml"))
        .unwrap()
        .validate()
        .unwrap()
}

fn vehicle() -> model::Vehicle {
    load_toml::<VehicleConfig>(&config("vehicle.toml"))
        .unwrap()
        .validate()
        .unwrap()
}

#[test]
fn controllers_file_holds_every_scheme_of_the_paper() {
    let names: Vec<String> = controllers().into_iter().map(|c| c.name).collect();
    for n in [
        "FADSC+FAESO",
        "DSC+ESO",
        "STSMC",
        "ASTSMC",
        "PD",
        "FADSC+FxLESO",
        "FADSC+FxHESO",
    ] {
        assert!(names.iter().any(|x| x == n), "{n} missing from {names:?}");
    }
}

fn fdi() -> FdiConfig {
    toml::from_str(&std::fs::read_to_string(config("fdi.toml")).unwrap()).unwrap()
}

/// No scheme allocates on the heap in a step of the control loop: observer, law, the
/// fault detector's tests (the run lasts past its warm-up), the allocation following
/// its estimates.
#[test]
fn no_heap_allocation_in_a_step() {
    // The counter sees allocations at all (so this test can fail).
    let probe = allocations();
    drop(std::hint::black_box(Box::new(1u8)));
    assert!(allocations() > probe);
    let frame = load_toml::<FrameConfig>(&config("frames/vectored6.toml"))
        .unwrap()
        .validate()
        .unwrap();
    let fdi = fdi();
    let detection = Detection {
        enabled: true,
        reallocate: true,
    };
    let manual = Manual::default();
    for spec in controllers() {
        let mut lp = ControlLoop::new(&spec, vehicle(), &frame, Some((fdi, detection)));
        let traj = PaperTrajectory;
        let h = 1e-3;
        // Warm up (first step initializes the observer).
        lp.step(0.0, &Vector4::zeros(), &traj.sample(0.0), h, &manual)
            .unwrap();
        let before = allocations();
        let steps = ((fdi.warmup + 2.0 * fdi.window) / h) as usize + 500;
        for k in 1..steps {
            let t = k as f64 * h;
            let y = traj.sample(t).pos * 0.9;
            lp.step(t, &y, &traj.sample(t), h, &manual).unwrap();
        }
        let after = allocations();
        assert!(
            lp.detector().unwrap().last_test().statistic > 0.0,
            "{}: the detector never tested",
            spec.name
        );
        assert_eq!(
            after,
            before,
            "{} allocated {} times",
            spec.name,
            after - before
        );
    }
}

#[test]
fn bad_input_is_refused_and_loses_nothing() {
    let spec = controllers()
        .into_iter()
        .find(|c| c.name == "FADSC+FAESO")
        .unwrap();
    let mut c = Controller::new(&spec, vehicle());
    let r = PaperTrajectory.sample(0.0);
    c.step(&Vector4::new(0.0, 0.9, 1.9, 0.1), &r, 1e-3).unwrap();
    c.step(&Vector4::new(0.0, 0.9, 1.9, 0.1), &r, 1e-3).unwrap();
    let before = *c.estimate();
    let nan = Vector4::new(f64::NAN, 0.0, 0.0, 0.0);
    assert_eq!(c.step(&nan, &r, 1e-3), Err(StepError::Measurement));
    let mut bad = r;
    bad.acc[1] = f64::INFINITY;
    assert_eq!(
        c.step(&Vector4::zeros(), &bad, 1e-3),
        Err(StepError::Reference)
    );
    assert_eq!(c.step(&Vector4::zeros(), &r, 0.0), Err(StepError::TimeStep));
    assert_eq!(
        c.step(&Vector4::zeros(), &r, f64::NAN),
        Err(StepError::TimeStep)
    );
    assert_eq!(*c.estimate(), before, "a refused step changed the state");
}

/// The output force is `M_eta u`, the body wrench its rotation by the measured yaw.
#[test]
fn output_frames_are_consistent() {
    let spec = controllers()
        .into_iter()
        .find(|c| c.name == "DSC+ESO")
        .unwrap();
    let v = vehicle();
    let mut c = Controller::new(&spec, v);
    let psi = 0.7;
    let y = Vector4::new(0.3, -0.2, 1.0, psi);
    let r = Reference::hold(Vector4::new(0.0, 0.0, 1.0, 0.5));
    c.step(&y, &r, 1e-3).unwrap();
    let out = c.step(&y, &r, 1e-3).unwrap();
    assert!((model::body_to_earth(psi, &out.body) - out.force).norm() < 1e-9);
    // Holding position with x too far north: push south in the earth frame.
    assert!(out.force[0] < 0.0 && out.force[1] > 0.0 && out.force[3] < 0.0);
}

/// While the probe runs, the noise-scheduled observer stays below the probe's band
/// (`control_loop`, "The probe's band"); with the probe off it goes back to its own
/// range, which at the paper's noise reaches above it.
#[test]
fn the_noise_scheduled_observer_stays_below_the_probe() {
    let frame = load_toml::<FrameConfig>(&config("frames/vectored6.toml"))
        .unwrap()
        .validate()
        .unwrap();
    let spec = controllers()
        .into_iter()
        .find(|c| c.name == "FADSC+NRESO")
        .unwrap();
    let mut fdi = fdi();
    fdi.probe_amplitude = 8.0;
    let detection = Detection {
        enabled: true,
        reallocate: true,
    };
    let ceiling = control::control_loop::probe_ceiling(fdi.probe_frequency);
    let mut lp = ControlLoop::new(&spec, vehicle(), &frame, Some((fdi, detection)));
    let traj = PaperTrajectory;
    let manual = Manual::default();
    let h = 1e-3;
    // A deterministic 1e-5 m jitter: the noise estimate's input.
    let jitter = |k: usize| 1e-5 * (((k * 7919) % 13) as f64 / 6.0 - 1.0);
    let fly = |lp: &mut ControlLoop, from: usize, to: usize| {
        for k in from..to {
            let t = k as f64 * h;
            let y = traj.sample(t).pos + Vector4::repeat(jitter(k));
            lp.step(t, &y, &traj.sample(t), h, &manual).unwrap();
        }
        lp.estimate().bandwidth
    };
    let with_probe = fly(&mut lp, 0, 3000);
    assert!(
        with_probe.iter().all(|w| *w <= ceiling + 1e-9),
        "{with_probe:?} above {ceiling}"
    );
    lp.set_detection(detection, fdi.threshold, 0.0);
    let without = fly(&mut lp, 3000, 6000);
    assert!(without.iter().all(|w| *w > ceiling), "{without:?}");
}
