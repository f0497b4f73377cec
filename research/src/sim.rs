//! In-process closed loop: plant, noisy sensor, the control loop, metrics.
//!
//! Used by the `paper` reproduction, the fault-detection campaign and by tests. The
//! loop is `control::ControlLoop`, the one the daemon flies; one control step per
//! measurement; the plant integrates with RK4 between measurements holding the thrust
//! command.

use guidance::{Reference, ReferenceSource};
use model::{Vector4, Vector6, body_to_earth, wrap_angle};
use plant_sim::{Plant, Scenario, Sensor};

use control::control_loop::{Detection, Manual};
use control::fdi::{Diagnosis, FdiConfig, Test};
use control::{ControlLoop, ControllerSpec, StepError};

/// Weight of the yaw channel in RMSET and RMSEO, eq (33) and (40): 18/pi.
pub const W_PSI: f64 = 18.0 / std::f64::consts::PI;
/// Weight of the yaw torque in INT, eq (39): 1/0.3.
pub const W_TAU: f64 = 1.0 / 0.3;

/// Options of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunOptions {
    /// Simulated duration (s).
    pub duration: f64,
    /// Noise seed.
    pub seed: u64,
    /// Keep one sample every this many control steps (0 = keep none).
    pub record_every: usize,
    /// Run the thruster fault detector.
    pub fdi: Option<FdiConfig>,
    /// Reallocate with the detector's effectiveness estimates (with `fdi`).
    pub reallocate: bool,
}

/// What the fault detector did in a run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FdiReport {
    /// Declared changes, in order.
    pub diagnoses: Vec<Diagnosis>,
    /// Largest test statistic with a change of at least `min_change`, before the first
    /// fault of the scenario (the whole run when there is none).
    pub max_statistic_healthy: f64,
    /// The same from the first fault on.
    pub max_statistic_faulty: f64,
    /// The effectiveness believed at the end.
    pub effectiveness: Vector6,
    /// Thrusts commanded at the first fault (N).
    pub thrust_at_fault: Vector6,
    /// Each test's best explanation with the commanded thrusts, when samples are
    /// recorded.
    pub trace: Vec<(f64, Test, Vector6)>,
}

/// One recorded instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Reference `x1d` (m, rad).
    pub reference: Vector4,
    /// True pose (m, rad).
    pub truth: Vector4,
    /// True earth velocity (m/s, rad/s).
    pub truth_vel: Vector4,
    /// Estimated pose.
    pub estimate: Vector4,
    /// Estimated earth velocity.
    pub estimate_vel: Vector4,
    /// True lumped disturbance as an earth-frame force `M_eta x3` (N, N m).
    pub disturbance: Vector4,
    /// Its estimate `M_eta x3_hat` (N, N m).
    pub disturbance_hat: Vector4,
    /// External disturbance `tau_d` of eq (32), earth frame (N, N m).
    pub external: Vector4,
    /// Observer bandwidth (rad/s).
    pub bandwidth: Vector4,
    /// Filtered innovation `|e_bar_y|` (m, rad).
    pub innovation: Vector4,
    /// DSC filter bandwidth rho (1/s).
    pub rho: Vector4,
    /// Earth-frame control force achieved (N, N m).
    pub force: Vector4,
    /// Body wrench achieved (N, N m).
    pub body: Vector4,
    /// Thrust commanded (N).
    pub thrust_cmd: Vector6,
    /// Thrust produced after lag and faults (N).
    pub thrust: Vector6,
}

/// The figures of merit of one run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Metrics {
    /// Eq (40): `sqrt(int (e_x^2 + e_y^2 + e_z^2 + w_psi e_psi^2) dt)`.
    pub rmset: f64,
    /// Eq (39): `int (|tau_x| + |tau_y| + |tau_z| + w_tau |tau_psi|) dt`.
    pub int: f64,
    /// Eq (33): `sqrt(int (d~_x^2 + d~_y^2 + d~_z^2 + w_psi d~_psi^2) dt)`, d~ in N, N m.
    pub rmseo: f64,
    /// Per-channel `int e_i^2 dt` (unweighted).
    pub tracking_sq: Vector4,
    /// Per-channel `int d~_i^2 dt` (unweighted).
    pub estimation_sq: Vector4,
    /// Per-channel `int |tau_i| dt` (unweighted).
    pub effort: Vector4,
    /// Largest |e_i| after the first 10 s (m, rad).
    pub max_error_after_10s: Vector4,
    /// Per-channel `int e_i^2 dt` over t >= 10 s only (the transient from `x1(0) = 0`
    /// excluded).
    pub tracking_sq_after_10s: Vector4,
    /// Eq (39) applied to the external disturbance `tau_d` itself: the effort a
    /// controller that exactly cancels it would spend (N s).
    pub disturbance_int: f64,
    /// Simulated duration (s).
    pub duration: f64,
    /// Control steps in which the allocation saturated a thruster.
    pub saturated_steps: u64,
    /// Time-average of the observer bandwidth per channel (rad/s).
    pub mean_bandwidth: Vector4,
    /// Time-average of the DSC filter bandwidth rho per channel (1/s; 0 without DSC).
    pub mean_rho: Vector4,
}

impl Metrics {
    /// RMSET normalized by the duration: `sqrt(RMSET^2 / T)`, a true root mean square.
    pub fn rms_tracking(&self) -> f64 {
        (self.rmset * self.rmset / self.duration).sqrt()
    }

    /// Eq (40) over t >= 10 s only.
    pub fn rmset_after_10s(&self) -> f64 {
        let v = &self.tracking_sq_after_10s;
        (v[0] + v[1] + v[2] + W_PSI * v[3]).sqrt()
    }
}

/// Result of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Figures of merit.
    pub metrics: Metrics,
    /// Recorded samples.
    pub samples: Vec<Sample>,
    /// The fault detector's report, when it ran.
    pub fdi: Option<FdiReport>,
}

/// Runs `spec` against `scenario` tracking `trajectory`.
pub fn run(
    scenario: &Scenario,
    spec: &ControllerSpec,
    trajectory: &dyn ReferenceSource,
    opts: &RunOptions,
) -> Result<RunResult, StepError> {
    let mut plant = Plant::new(scenario);
    let mut sensor = Sensor::new(&scenario.noise, opts.seed);
    let detection = Detection {
        enabled: true,
        reallocate: opts.reallocate,
    };
    let mut lp = ControlLoop::new(
        spec,
        scenario.vehicle_nominal,
        &scenario.frame,
        opts.fdi.map(|c| (c, detection)),
    );
    let mut report = FdiReport::default();
    let mut a_prev = Vector6::zeros();
    let first_fault = scenario
        .faults
        .iter()
        .map(|f| f.start)
        .fold(f64::INFINITY, f64::min);
    let nominal = scenario.vehicle_nominal;
    let h = scenario.sensor_period;
    let n = (opts.duration / h).round() as usize;
    let mut m = Metrics {
        duration: n as f64 * h,
        ..Default::default()
    };
    let mut samples = Vec::with_capacity(match opts.record_every {
        0 => 0,
        e => n / e + 1,
    });
    let weigh = |v: &Vector4, w: f64| v[0] + v[1] + v[2] + w * v[3];
    for k in 0..n {
        let t = k as f64 * h;
        let truth = *plant.state();
        let y = sensor.measure(&truth.eta);
        let r: Reference = trajectory.sample(t);
        let a = lp.step(t, &y, &r, h, &Manual::default())?;
        let out = a.output;
        if let Some(d) = lp.detector() {
            let s = *d.last_test();
            if opts.record_every > 0 && report.trace.last().is_none_or(|l| l.1 != s) {
                report.trace.push((t, s, a_prev));
            }
            if s.change.abs() >= d.config().min_change {
                let m = if t < first_fault {
                    &mut report.max_statistic_healthy
                } else {
                    &mut report.max_statistic_faulty
                };
                *m = m.max(s.statistic);
            }
        }
        while let Some(e) = lp.poll_event() {
            report.diagnoses.push(e);
        }
        if t < first_fault {
            report.thrust_at_fault = a.thrust;
        }
        a_prev = a.thrust;
        if a.saturated != 0 {
            m.saturated_steps += 1;
        }

        // Tracking error of the true pose, eq (40).
        let mut e = truth.eta - r.pos;
        e[3] = wrap_angle(e[3]);
        let e2 = e.component_mul(&e);
        m.tracking_sq += e2 * h;
        if t >= 10.0 {
            m.max_error_after_10s = m.max_error_after_10s.sup(&e.abs());
            m.tracking_sq_after_10s += e2 * h;
        }
        // Control effort, eq (39), on the earth-frame force the thrusters were asked for.
        let force = body_to_earth(y[3], &a.achieved);
        m.effort += force.abs() * h;
        let tau_d = scenario.disturbance.force(t);
        m.disturbance_int += weigh(&tau_d.abs(), W_TAU) * h;
        // Lumped disturbance: what the nominal model and the applied force do not
        // explain of the true acceleration (the x3 the observer estimates, eq 9-11).
        let psi = truth.eta[3];
        let eta_dot = truth.eta_dot();
        let x3 = plant.earth_acceleration(&a.thrust)
            - nominal.earth_drift(psi, &eta_dot)
            - nominal.earth_accel_of_force(psi, &force);
        let d_true = nominal.earth_force_of_accel(psi, &x3);
        let d_hat = nominal.earth_force_of_accel(psi, &out.estimate.disturbance);
        let dd = d_true - d_hat;
        m.estimation_sq += dd.component_mul(&dd) * h;
        m.mean_bandwidth += out.estimate.bandwidth * h;
        m.mean_rho += out.rho * h;

        if opts.record_every > 0 && k % opts.record_every == 0 {
            samples.push(Sample {
                t,
                reference: r.pos,
                truth: truth.eta,
                truth_vel: eta_dot,
                estimate: out.estimate.pos,
                estimate_vel: out.estimate.vel,
                disturbance: d_true,
                disturbance_hat: d_hat,
                external: scenario.disturbance.force(t),
                bandwidth: out.estimate.bandwidth,
                innovation: out.estimate.innovation.abs(),
                rho: out.rho,
                force,
                body: a.achieved,
                thrust_cmd: a.thrust,
                thrust: plant.produced_thrust(),
            });
        }
        plant.advance(h, &a.thrust);
    }
    m.rmset = weigh(&m.tracking_sq, W_PSI).sqrt();
    m.rmseo = weigh(&m.estimation_sq, W_PSI).sqrt();
    m.int = weigh(&m.effort, W_TAU);
    m.mean_bandwidth /= m.duration;
    m.mean_rho /= m.duration;
    report.effectiveness = lp.effectiveness();
    Ok(RunResult {
        metrics: m,
        samples,
        fdi: lp.detector().map(|_| report),
    })
}
