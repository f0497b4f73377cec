//! The four studies of issue 12 under realistic sensing, each against ideal sensing in
//! the same invocation: station keeping in a current, Section 5.1's observers over a
//! sweep of fix noise, the schemes of Scenarios 1-3, and the fault detector.

use guidance::{PaperTrajectory, ReferenceSource};
use navigation::NavConfig;
use plant_sim::Scenario;
use plant_sim::fault::Fault;
use plant_sim::sensors::SensorsConfig;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use control::ControllerSpec;
use control::fdi::{Detector, FdiConfig, Kind};

use super::rule;
use super::rule::Calibration;
use super::run::{Figures, Sensing, Setup, run};
use crate::campaign::{HORIZON, STATION_DEPTH, STATION_RAMP, Station};

/// Fix noise of the shipped realistic suite (m).
pub const SHIPPED_SIGMA: f64 = 0.2;
/// Station keeping: figures over this long once settled (s) ...
pub const STATION_WINDOW: f64 = 120.0;
/// ... from this time on (the descent from the surface, `STATION_RAMP`, and settling).
pub const STATION_SETTLE: f64 = 20.0;
/// Losses of the fault study.
pub const LOSSES: [f64; 3] = [0.5, 0.75, 1.0];
/// Disturbance scale of the fault study's paper-frame cases (eq 32).
pub const FAULT_SCALE: f64 = 200.0;

/// Depth of the paper scenarios' origin below the surface under realistic sensing (m):
/// eq (34)'s depth reference spans [-3, 2.1] m about it, so the whole trajectory is at
/// least 2 m under water ([`super::Chain::with_datum`]).
pub const PAPER_DATUM: f64 = 5.0;

/// What the studies run on.
#[derive(Debug, Clone)]
pub struct Inputs {
    /// The paper's scenarios and schemes (the reproduction's embedded configuration).
    pub paper: crate::paper::Inputs,
    /// The station-keeping scenario: `config/scenarios/realistic_current.toml`.
    pub station: Scenario,
    /// Its sensor suite, the realistic suite of every study.
    pub suite: SensorsConfig,
    /// The fault detector's settings (`config/fdi.toml`).
    pub fdi: FdiConfig,
    /// The navigator's configuration on the station scenario's vehicle and frame.
    pub nav: NavConfig,
    /// ... on the paper's scenarios (the paper frame's 20 kN thrusters).
    pub nav_paper: NavConfig,
    /// A fused fix's correction goes to the observer as a correction of its state
    /// (`ControlLoop::correct`), as the daemon does; `false`: the ablation.
    pub correct_observer: bool,
}

/// Seeds, sweep and durations.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Evaluation seeds.
    pub seeds: Vec<u64>,
    /// Tuning seeds (the rule's constant), disjoint from `seeds`.
    pub tuning: Vec<u64>,
    /// Fix noise sweep (m).
    pub sigmas: Vec<f64>,
    /// Duration of a paper-trajectory run (s).
    pub duration: f64,
    /// Worker threads.
    pub threads: usize,
}

/// Which measurement a run gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Feed {
    /// The ideal pose at the scenario's own rate (1 kHz for the paper's scenarios).
    Ideal,
    /// The realistic suite with fix noise sigma (m), at the suite's 250 Hz tick.
    Realistic(f64),
}

/// What a run tracks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Track {
    /// Eq (34).
    Paper,
    /// The station 2 m deep, reached from the surface.
    Station,
}

/// The constant-velocity ablation's velocity random walk (m^2/s^3), station keeping
/// and paper frame: what the calibration (`super::calibrate`) picked for that model on the same tuning
/// seeds (grid 1e-3 ... 10; docs/sensing-campaign.md).
pub const CONSTANT_VELOCITY_NOISE: [f64; 2] = [0.03, 10.0];

/// `nav` with the constant-velocity horizontal model and velocity random walk `q`.
pub fn constant_velocity(nav: &NavConfig, q: f64) -> NavConfig {
    let mut c = *nav;
    c.horizontal.accel_aided = false;
    c.horizontal.velocity_noise = q;
    c
}

/// The inputs with the constant-velocity ablation's navigators.
pub fn ablation(inp: &Inputs) -> Inputs {
    let mut i = inp.clone();
    i.nav = constant_velocity(&inp.nav, CONSTANT_VELOCITY_NOISE[0]);
    i.nav_paper = constant_velocity(&inp.nav_paper, CONSTANT_VELOCITY_NOISE[1]);
    i
}

/// One run of a study.
#[derive(Debug, Clone)]
pub struct Job {
    /// Row label (observer or scheme), scenario, feed, seed.
    pub label: String,
    /// Scenario name.
    pub scenario: String,
    /// Measurement.
    pub feed: Feed,
    /// Seed.
    pub seed: u64,
    /// The run.
    pub setup: Setup,
    /// Its reference.
    pub track: Track,
    /// Injected thruster loss (thruster, loss, time), if any.
    pub fault: Option<(usize, f64, f64)>,
}

impl Inputs {
    /// The suite with fix noise `sigma` (m).
    pub fn suite_at(&self, sigma: f64) -> SensorsConfig {
        let mut s = self.suite.clone();
        if let Some(f) = &mut s.fix {
            f.sigma = Some(sigma);
        }
        s
    }

    /// The setup of `scenario` under `feed`: the realistic suite sets the loop's tick to
    /// the suite's (the station scenario's `sensor_rate_hz`, 250 Hz).
    pub fn setup(
        &self,
        scenario: &Scenario,
        spec: &ControllerSpec,
        feed: Feed,
        seed: u64,
        duration: f64,
    ) -> Setup {
        let mut sc = scenario.clone();
        let paper = sc.name.starts_with("paper");
        let sensing = match feed {
            Feed::Ideal => Sensing::Ideal,
            Feed::Realistic(sigma) => {
                sc.sensor_period = self.station.sensor_period;
                Sensing::Realistic {
                    sensors: Box::new(self.suite_at(sigma)),
                    nav: Box::new(if paper { self.nav_paper } else { self.nav }),
                }
            }
        };
        Setup {
            scenario: sc,
            spec: spec.clone(),
            sensing,
            duration,
            seed,
            fdi: None,
            measure_from: 10.0,
            spike: None,
            correct_observer: self.correct_observer,
            depth_datum: if paper { PAPER_DATUM } else { 0.0 },
            settle: if paper {
                super::Settle::Hold
            } else {
                super::Settle::Drift
            },
        }
    }
}

/// Runs every job on the plan's threads with a progress bar, in the jobs' order.
pub fn run_jobs(jobs: &[Job], threads: usize, label: &str) -> Vec<Figures> {
    crate::pool::map_with_bar(jobs, threads, label, &|j: &Job| {
        let station = Station {
            depth: STATION_DEPTH,
            ramp: STATION_RAMP,
        };
        let reference: &dyn ReferenceSource = match j.track {
            Track::Paper => &PaperTrajectory,
            Track::Station => &station,
        };
        run(&j.setup, reference)
    })
}

/// Row label of the constant-velocity ablation (station keeping).
pub const CV_STATION: &str = "FADSC+FAESO, constant velocity";
/// Row label of the per-sample tilt ablation (station keeping): `ahrs.velocity_aided`
/// off.
pub const TILT_STATION: &str = "FADSC+FAESO, per-sample tilt";
/// Row label of the constant-velocity ablation (Section 5.1).
pub const CV_OBSERVER: &str = "FAESO, constant velocity";

/// Station keeping in the current, FADSC+FAESO (the daemon's scheme, the paper's
/// range, as the daemon flies it), ideal and realistic at 0.2 m, every seed; and the
/// ablations of the constant-velocity navigator (label [`CV_STATION`]) and of the
/// per-sample tilt correction (label [`TILT_STATION`]).
pub fn station_jobs(inp: &Inputs, plan: &Plan) -> Result<Vec<Job>, crate::Error> {
    let spec = inp.paper.controller("FADSC+FAESO")?;
    let mut jobs = Vec::new();
    let cv = ablation(inp);
    let mut tilt = inp.clone();
    tilt.nav.ahrs.velocity_aided = false;
    let realistic = Feed::Realistic(SHIPPED_SIGMA);
    for (label, feed, inp) in [
        ("FADSC+FAESO", Feed::Ideal, inp),
        ("FADSC+FAESO", realistic, inp),
        (CV_STATION, realistic, &cv),
        (TILT_STATION, realistic, &tilt),
    ] {
        for &seed in &plan.seeds {
            let mut setup = inp.setup(
                &inp.station,
                &spec,
                feed,
                seed,
                STATION_SETTLE + STATION_WINDOW,
            );
            setup.measure_from = STATION_SETTLE;
            jobs.push(Job {
                label: label.into(),
                scenario: inp.station.name.clone(),
                feed,
                seed,
                setup,
                track: Track::Station,
                fault: None,
            });
        }
    }
    Ok(jobs)
}

/// Section 5.1: FxLESO, FxHESO, the FAESO with the paper's range and with the rule's,
/// at s = 50 and 300, ideal and at every fix noise, every seed; and the FAESO on the
/// constant-velocity navigator (label [`CV_OBSERVER`]).
pub fn observer_jobs(
    inp: &Inputs,
    plan: &Plan,
    cal: &Calibration,
) -> Result<Vec<Job>, crate::Error> {
    let mut jobs = Vec::new();
    let mut feeds = vec![Feed::Ideal];
    feeds.extend(plan.sigmas.iter().map(|&s| Feed::Realistic(s)));
    let cv = ablation(inp);
    for scale in crate::paper::OBSERVER_SCALES {
        let name = format!("paper_observers_s{scale}");
        let sc = inp.paper.scenario(&name)?;
        for &feed in &feeds {
            let mut specs = Vec::new();
            for (label, scheme) in crate::paper::OBSERVERS {
                specs.push((label.to_string(), inp.paper.controller(scheme)?, inp));
            }
            if let Feed::Realistic(s) = feed {
                let faeso = inp.paper.controller("FADSC+FAESO")?;
                specs.push((
                    "FAESO (rule)".into(),
                    rule::with_range(&faeso, cal.range(s)),
                    inp,
                ));
                specs.push((CV_OBSERVER.into(), faeso, &cv));
            }
            for (label, spec, inp) in &specs {
                for &seed in &plan.seeds {
                    jobs.push(Job {
                        label: label.clone(),
                        scenario: name.clone(),
                        feed,
                        seed,
                        setup: inp.setup(&sc, spec, feed, seed, plan.duration),
                        track: Track::Paper,
                        fault: None,
                    });
                }
            }
        }
    }
    Ok(jobs)
}

/// Section 5.2's schemes in Scenarios 1-3, ideal (the reproduction's own runs) and
/// realistic at 0.2 m with the rule's range in every FAESO (DSC+ESO keeps its LESO).
pub fn scheme_jobs(inp: &Inputs, plan: &Plan, cal: &Calibration) -> Result<Vec<Job>, crate::Error> {
    let mut jobs = Vec::new();
    for n in 1..=3 {
        let name = format!("paper_s{n}");
        let sc = inp.paper.scenario(&name)?;
        for feed in [Feed::Ideal, Feed::Realistic(SHIPPED_SIGMA)] {
            for scheme in crate::paper::SCHEMES {
                let mut spec = inp.paper.controller(scheme)?;
                if let Feed::Realistic(s) = feed {
                    spec = rule::with_range(&spec, cal.range(s));
                }
                for &seed in &plan.seeds {
                    jobs.push(Job {
                        label: scheme.into(),
                        scenario: name.clone(),
                        feed,
                        seed,
                        setup: inp.setup(&sc, &spec, feed, seed, plan.duration),
                        track: Track::Paper,
                        fault: None,
                    });
                }
            }
        }
    }
    Ok(jobs)
}

/// The fault detector, fed what the loop is fed (reallocation on), FADSC+FAESO with
/// the paper's range: station keeping in the current (vectored frame) fault free for
/// the whole window, and each thruster losing 50, 75 and 100 % at a time drawn in
/// [15, 40] s; Scenario 1 on the paper frame at s = 200 (eq 32) fault free for 100 s
/// and with the same losses at a time drawn in [5, 40] s. Ideal and realistic (0.2 m),
/// every seed; a fault run lasts `HORIZON` s after the fault.
pub fn fault_jobs(inp: &Inputs, plan: &Plan) -> Result<Vec<Job>, crate::Error> {
    let spec = inp.paper.controller("FADSC+FAESO")?;
    let mut s1 = inp.paper.scenario("paper_s1")?;
    s1.disturbance = plant_sim::Disturbance::Paper {
        scale: FAULT_SCALE,
        start: 0.0,
    };
    let mut jobs = Vec::new();
    for (sc, track, window, healthy) in [
        (
            &inp.station,
            Track::Station,
            (15.0, 40.0),
            STATION_SETTLE + STATION_WINDOW,
        ),
        (&s1, Track::Paper, (5.0, 40.0), 100.0),
    ] {
        for feed in [Feed::Ideal, Feed::Realistic(SHIPPED_SIGMA)] {
            for &seed in &plan.seeds {
                let mut rng = ChaCha8Rng::seed_from_u64(seed * 1_000_003 + 12);
                let mut cases = vec![None];
                for k in 0..model::THRUSTERS {
                    for loss in LOSSES {
                        cases.push(Some((k, loss, rng.random_range(window.0..window.1))));
                    }
                }
                for fault in cases {
                    let mut sc = sc.clone();
                    sc.faults = fault
                        .map(|(k, loss, at)| Fault::loss(k, loss, at))
                        .into_iter()
                        .collect();
                    let d = fault.map_or(healthy, |f| f.2 + HORIZON);
                    let mut setup = inp.setup(&sc, &spec, feed, seed, d);
                    setup.fdi = Some(inp.fdi);
                    jobs.push(Job {
                        label: "FADSC+FAESO".into(),
                        scenario: sc.name.clone(),
                        feed,
                        seed,
                        setup,
                        track,
                        fault,
                    });
                }
            }
        }
    }
    Ok(jobs)
}

/// What the detector did in one fault-study run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Declarations before the fault (the whole run when fault free).
    pub false_alarms: usize,
    /// Delay of the first declaration after the fault (not the cascade guard's), s.
    pub delay: Option<f64>,
    /// The first declaration that changed the estimate named the faulty thruster or
    /// its group only.
    pub correct: bool,
    /// ... named thrusters without the faulty one.
    pub wrong: bool,
}

/// Reads a fault-study run.
pub fn detection(job: &Job, f: &Figures) -> Detection {
    // The fault on the run's clock (the scenario's is the plant's).
    let at = job.fault.map_or(f64::INFINITY, |x| x.2 - f.plant_start);
    let after: Vec<_> = f.diagnoses.iter().filter(|d| d.at >= at).collect();
    let isolated = after
        .iter()
        .find(|d| !matches!(d.kind, Kind::Ambiguous | Kind::Inconsistent))
        .map(|d| d.thrusters);
    let (correct, wrong) = match (job.fault, isolated) {
        (Some((k, _, _)), Some(m)) => {
            let sc = &job.setup.scenario;
            let group =
                Detector::new(job.setup.fdi.expect("fdi"), &sc.frame, sc.vehicle_nominal).group(k);
            (m & (1 << k) != 0 && m & !group == 0, m & (1 << k) == 0)
        }
        _ => (false, false),
    };
    Detection {
        false_alarms: f.diagnoses.iter().filter(|d| d.at < at).count(),
        delay: after
            .iter()
            .find(|d| d.kind != Kind::Inconsistent)
            .map(|d| d.at - at),
        correct,
        wrong,
    }
}
