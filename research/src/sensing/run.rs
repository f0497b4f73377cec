//! One closed-loop run under ideal or realistic sensing: the plant (`plant_sim::Plant`,
//! RK4 at its step), the measurement (the ideal pose of `plant_sim::Sensor`, or the
//! [`Chain`] of sensors and navigation), `control::ControlLoop` stepping on it at every
//! tick, the thrust back to the plant. The figures are taken from ground truth.

use guidance::{Reference, ReferenceSource};
use model::{Vector4, Vector6, body_to_earth, wrap_angle};
use navigation::NavConfig;
use plant_sim::sensors::SensorsConfig;
use plant_sim::{Plant, Scenario, Sensor};

use control::control_loop::{Detection, Manual};
use control::fdi::{Diagnosis, FdiConfig, Inertial};
use control::{ControlLoop, ControllerSpec};

use super::chain::{Chain, ChainStats, Spike};
use crate::sim::W_PSI;

/// What the control loop is fed.
#[derive(Debug, Clone, PartialEq)]
pub enum Sensing {
    /// The scenario's ideal pose (`[noise]`, the paper's 1e-5) at its sensor rate.
    Ideal,
    /// The suite, fused by a navigator on `nav`; the loop steps at the suite's tick.
    Realistic {
        /// The sensor suite.
        sensors: Box<SensorsConfig>,
        /// The navigator's configuration.
        nav: Box<NavConfig>,
    },
}

/// One run.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The plant (its `sensor_period` is the loop's tick).
    pub scenario: Scenario,
    /// The controller.
    pub spec: ControllerSpec,
    /// The measurement.
    pub sensing: Sensing,
    /// Simulated duration (s).
    pub duration: f64,
    /// Noise seed (the ideal pose's, or every sensor's).
    pub seed: u64,
    /// The fault detector, with reallocation.
    pub fdi: Option<FdiConfig>,
    /// Station figures from this time on (s).
    pub measure_from: f64,
    /// A fix spike injected (realistic sensing only).
    pub spike: Option<Spike>,
    /// A fused fix's correction of the estimate goes to the observer as a correction
    /// of its state (`ControlLoop::correct`, as the daemon does); `false`: it reaches
    /// the observer as a step of the measurement.
    pub correct_observer: bool,
    /// Depth of the scenario's origin below the surface (m; realistic sensing only):
    /// [`Chain::with_datum`].
    pub depth_datum: f64,
    /// What the vehicle does until the navigator is ready (realistic sensing only).
    pub settle: Settle,
}

/// What the vehicle does before it is flown, until the navigator is ready.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Settle {
    /// Held at rest at its initial state (the paper's initial condition).
    Hold,
    /// Adrift with no thrust, the plant running (its disturbance acting).
    Drift,
}

/// The figures of one run, from ground truth.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figures {
    /// Eq (40) over the whole run (m s^1/2).
    pub rmset: f64,
    /// Eq (40) over t >= 10 s.
    pub rmset_after_10s: f64,
    /// Eq (33) (N s^1/2): true lumped disturbance against the observer's.
    pub rmseo: f64,
    /// Time-average of the observer bandwidth, x channel (rad/s).
    pub mean_bandwidth_x: f64,
    /// RMS of the FAESO's filtered innovation `|e_bar_y|`, x channel (m).
    pub innovation_rms_x: f64,
    /// From `measure_from`: horizontal distance of the truth from the reference, RMS (m).
    pub horizontal_rms: f64,
    /// ... its largest (m).
    pub horizontal_max: f64,
    /// ... depth error RMS (m).
    pub depth_rms: f64,
    /// ... heading error RMS (deg).
    pub heading_rms_deg: f64,
    /// ... horizontal error of the pose the loop was fed (estimate - truth), RMS (m).
    pub feed_horizontal_rms: f64,
    /// ... depth error of the pose fed, RMS (m).
    pub feed_depth_rms: f64,
    /// ... heading error of the pose fed, RMS (deg).
    pub feed_heading_rms_deg: f64,
    /// ... the navigator's mean reported horizontal 1-sigma, larger axis (m; 0 ideal).
    pub nav_sigma_mean: f64,
    /// Control steps with a saturated thruster.
    pub saturated_steps: u64,
    /// Every declaration of the fault detector.
    pub diagnoses: Vec<Diagnosis>,
    /// What the sensing chain counted (realistic).
    pub chain: ChainStats,
    /// How long the vehicle waited, not flown, for the navigator to be ready before
    /// the run (s; realistic sensing).
    pub settle_s: f64,
    /// The plant's time at the run's `t = 0` (s): the time it drifted while the
    /// navigator settled ([`Settle::Drift`]; 0 otherwise). The scenario's faults are
    /// on the plant's clock, the declarations on the run's.
    pub plant_start: f64,
}

/// Longest the vehicle waits, not flown, for the navigator to be ready (s).
pub const MAX_SETTLE: f64 = 60.0;

/// Runs `s` tracking `reference`. Under realistic sensing the vehicle is not flown
/// until the navigator reports attitude, depth, velocity and position good (at most
/// [`MAX_SETTLE`]; [`Settle`]), as a vehicle is armed only once its navigation is
/// ready; the run's time starts then.
pub fn run(s: &Setup, reference: &dyn ReferenceSource) -> Figures {
    let sc = &s.scenario;
    let mut plant = Plant::new(sc);
    let h = sc.sensor_period;
    let tick_us = (h * 1e6).round() as u64;
    let mut ideal = Sensor::new(&sc.noise, s.seed);
    let mut chain = match &s.sensing {
        Sensing::Ideal => None,
        Sensing::Realistic { sensors, nav } => {
            let c = Chain::new(sensors, nav, tick_us, s.seed).with_datum(s.depth_datum);
            Some(match s.spike {
                Some(sp) => c.with_spike(sp),
                None => c,
            })
        }
    };
    let detection = Detection {
        enabled: true,
        reallocate: true,
    };
    let mut lp = ControlLoop::new(
        &s.spec,
        sc.vehicle_nominal,
        &sc.frame,
        s.fdi.map(|c| (c, detection)),
    );
    let nominal = sc.vehicle_nominal;
    let n = (s.duration / h).round() as usize;
    let mut f = Figures::default();
    let (mut track, mut track10, mut est) = (Vector4::zeros(), Vector4::zeros(), Vector4::zeros());
    let (mut hz2, mut z2, mut psi2, mut fh2, mut fz2, mut fpsi2, mut sig) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut bw, mut inn2) = (0.0, 0.0);
    let mut counted = 0usize;
    let mut cmd = Vector6::zeros();
    // Until the navigator is ready the vehicle is not flown, as a vehicle is armed only
    // then: held at its start (the paper's initial condition) or drifting with no
    // thrust (the station: as the daemon's vehicle drifts in the current until armed).
    // No correction reaches the loop meanwhile.
    let settle_ticks = match chain.as_mut() {
        None => 0,
        Some(c) => {
            let max = (MAX_SETTLE / h).round() as u64;
            let mut k = 0;
            while k < max {
                let (state, accel) = match s.settle {
                    Settle::Hold => (
                        model::State {
                            nu: Vector4::zeros(),
                            ..*plant.state()
                        },
                        Vector4::zeros(),
                    ),
                    Settle::Drift => {
                        if k > 0 {
                            plant.advance(h, &Vector6::zeros());
                        }
                        (*plant.state(), plant.mean_acceleration())
                    }
                };
                let e = c.tick(k * tick_us, &state, || accel);
                k += 1;
                let ok = e.health;
                if ok.attitude_ok && ok.depth_ok && ok.position_ok && ok.velocity_ok {
                    break;
                }
            }
            let _ = c.take_correction();
            k
        }
    };
    f.settle_s = settle_ticks as f64 * h;
    f.plant_start = plant.time();
    for k in 0..n {
        let t = k as f64 * h;
        let truth = *plant.state();
        let y = match &mut chain {
            None => ideal.measure(&truth.eta),
            Some(c) => {
                let p = &plant;
                // The IMU's sample stands for the tick that ended here, as plant-sim's
                // session has it: the mean acceleration over it (at rest at the first).
                let e = c.tick((settle_ticks + k as u64) * tick_us, &truth, || {
                    if k == 0 {
                        p.earth_acceleration(&cmd)
                    } else {
                        p.mean_acceleration()
                    }
                });
                if let Some(fused) = c.take_correction() {
                    if s.correct_observer {
                        lp.correct(&fused.d_pos, &fused.d_vel);
                    }
                }
                // The fault detector's residual from the IMU, not the fused pose.
                lp.sense(&Inertial {
                    accel: e.accel,
                    rates: e.eta_dot,
                });
                if t >= s.measure_from {
                    sig += e.eta_sigma[0].max(e.eta_sigma[1]);
                }
                e.eta
            }
        };
        let r: Reference = reference.sample(t);
        let a = lp
            .step(t, &y, &r, h, &Manual::default())
            .expect("finite measurement and reference");
        while let Some(d) = lp.poll_event() {
            f.diagnoses.push(d);
        }
        if a.saturated != 0 {
            f.saturated_steps += 1;
        }
        let out = a.output;
        let mut e = truth.eta - r.pos;
        e[3] = wrap_angle(e[3]);
        let e2 = e.component_mul(&e);
        track += e2 * h;
        if t >= 10.0 {
            track10 += e2 * h;
        }
        // The true lumped disturbance, as `research::sim` computes it (eq 33).
        let force = body_to_earth(y[3], &a.achieved);
        let psi = truth.eta[3];
        let x3 = plant.earth_acceleration(&a.thrust)
            - nominal.earth_drift(psi, &truth.eta_dot())
            - nominal.earth_accel_of_force(psi, &force);
        let dd = nominal.earth_force_of_accel(psi, &x3)
            - nominal.earth_force_of_accel(psi, &out.estimate.disturbance);
        est += dd.component_mul(&dd) * h;
        bw += out.estimate.bandwidth[0] * h;
        inn2 += out.estimate.innovation[0].powi(2) * h;
        if t >= s.measure_from {
            counted += 1;
            hz2 += e[0] * e[0] + e[1] * e[1];
            f.horizontal_max = f.horizontal_max.max(e[0].hypot(e[1]));
            z2 += e[2] * e[2];
            psi2 += e[3] * e[3];
            let mut d = y - truth.eta;
            d[3] = wrap_angle(d[3]);
            fh2 += d[0] * d[0] + d[1] * d[1];
            fz2 += d[2] * d[2];
            fpsi2 += d[3] * d[3];
        }
        cmd = a.thrust;
        plant.advance(h, &cmd);
    }
    let weigh = |v: &Vector4| (v[0] + v[1] + v[2] + W_PSI * v[3]).sqrt();
    let duration = n as f64 * h;
    let m = counted.max(1) as f64;
    f.rmset = weigh(&track);
    f.rmset_after_10s = weigh(&track10);
    f.rmseo = weigh(&est);
    f.mean_bandwidth_x = bw / duration;
    f.innovation_rms_x = (inn2 / duration).sqrt();
    f.horizontal_rms = (hz2 / m).sqrt();
    f.depth_rms = (z2 / m).sqrt();
    f.heading_rms_deg = (psi2 / m).sqrt().to_degrees();
    f.feed_horizontal_rms = (fh2 / m).sqrt();
    f.feed_depth_rms = (fz2 / m).sqrt();
    f.feed_heading_rms_deg = (fpsi2 / m).sqrt().to_degrees();
    f.nav_sigma_mean = sig / m;
    f.chain = chain.map(|c| c.stats()).unwrap_or_default();
    f
}
