//! One case for one scheme: the case's scenario built from the paper's Scenario 1
//! (`config/scenarios/paper_s1.toml`), flown by `research::sim::run` (the daemon's
//! `control::ControlLoop`) along eq (34), and its row of figures.
//!
//! The disturbance's direction is realized by rotating the path, its heading and the
//! initial heading by `-direction` about the vertical: the plant (eq 1-4, gravity on
//! z only) and the noise are invariant under that rotation, so the vehicle meets the
//! disturbance's horizontal axes at `direction` from the path's, with the same
//! initial errors as the paper's `x1(0) = 0`. The controllers' earth axes turn with
//! the disturbance's, and INT (eq 39, `|tau_x| + |tau_y|`) is taken in those axes.

use std::path::{Path, PathBuf};

use guidance::{PaperTrajectory, Reference, ReferenceSource};
use model::Vector4;
use plant_sim::fault::Fault;
use plant_sim::{Disturbance, Scenario};

use super::cases::{Case, FrameKind, noise_bucket};
use crate::Error;
use crate::sim::{RunOptions, RunResult, run};
use control::fdi::FdiConfig;
use control::{ControllerSpec, StepError};

/// What the campaign reads besides the controllers: embedded at build time.
const EMBEDDED: model::embedded::Embedded = model::embed_config!(
    "frames/vectored6.toml",
    "fdi.toml",
    "autopilot.toml",
    "controllers.toml"
);

/// The text of the controllers file `file` (None: the embedded
/// `config/controllers.toml`) and the path its errors name.
pub fn controllers_text(file: Option<&Path>) -> Result<(PathBuf, String), Error> {
    Ok(match file {
        Some(p) => (
            p.to_path_buf(),
            std::fs::read_to_string(p).map_err(|error| model::Error::Io {
                path: p.to_path_buf(),
                error,
            })?,
        ),
        None => (
            Path::new("config/controllers.toml").to_path_buf(),
            EMBEDDED
                .get(Path::new("controllers.toml"))
                .expect("embedded")
                .to_string(),
        ),
    })
}

/// Every scheme of the controllers file `file` (None: the embedded
/// `config/controllers.toml`), in the file's order.
pub fn schemes(file: Option<&Path>) -> Result<Vec<ControllerSpec>, Error> {
    let (path, text) = controllers_text(file)?;
    parse_schemes(&path, &text)
}

/// Every scheme of the controllers file's text `text` (its errors naming `path`).
pub fn parse_schemes(path: &Path, text: &str) -> Result<Vec<ControllerSpec>, Error> {
    let f: control::ControllersFile = model::config::parse_toml(text, path)?;
    Ok(f.validate().map_err(|e| e.in_file(path))?)
}

/// The default scheme: the daemon's `[vehicle] controller` of
/// `config/autopilot.toml` (FADSC+FAESO when it names none).
pub fn daemon_default() -> String {
    EMBEDDED
        .get(Path::new("autopilot.toml"))
        .and_then(|t| toml::from_str::<toml::Value>(t).ok())
        .and_then(|v| {
            v.get("vehicle")?
                .get("controller")?
                .as_str()
                .map(String::from)
        })
        .unwrap_or_else(|| "FADSC+FAESO".to_string())
}

/// The fixed inputs of every run.
#[derive(Debug, Clone)]
pub struct Inputs {
    /// Scenario 1 of the paper, the base of every case.
    pub base: Scenario,
    /// The vectored T200 frame.
    pub vectored: model::Frame,
    /// The fault detector's settings (`config/fdi.toml`).
    pub fdi: FdiConfig,
}

impl Inputs {
    /// From the embedded configuration.
    pub fn embedded() -> Result<Inputs, Error> {
        let base = crate::paper::Inputs::embedded()?.scenario("paper_s1")?;
        let read = |rel: &str| {
            EMBEDDED.get(Path::new(rel)).ok_or_else(|| Error::Variant {
                name: rel.to_string(),
                message: "not embedded".to_string(),
            })
        };
        let fpath = Path::new("config/frames/vectored6.toml");
        let vectored = model::config::parse_toml::<model::frame::FrameConfig>(
            read("frames/vectored6.toml")?,
            fpath,
        )?
        .validate()
        .map_err(|e| e.in_file(fpath))?;
        let fdi: FdiConfig = toml::from_str(read("fdi.toml")?).map_err(|e| Error::Variant {
            name: "fdi.toml".to_string(),
            message: e.to_string(),
        })?;
        fdi.check().map_err(|e| Error::Variant {
            name: "fdi.toml".to_string(),
            message: e.to_string(),
        })?;
        Ok(Inputs {
            base,
            vectored,
            fdi,
        })
    }

    /// The scenario of `case`.
    pub fn scenario(&self, case: &Case) -> Scenario {
        let mut s = self.base.clone();
        if case.frame == FrameKind::Vectored6 {
            s.frame = self.vectored.clone();
        }
        // Eq (32) at t + phase: the onset is before the run starts.
        s.disturbance = Disturbance::Paper {
            scale: case.scale,
            start: -case.phase,
        };
        let d = case.uncertainty;
        let n = s.vehicle_nominal;
        s.vehicle_true = model::Vehicle {
            inertia: n.inertia * (1.0 + d[0]),
            linear: n.linear * (1.0 + d[1]),
            quadratic: n.quadratic * (1.0 + d[2]),
            weight_minus_buoyancy: n.weight_minus_buoyancy * (1.0 + d[3]),
        };
        s.parameter_uncertainty = d[0];
        s.noise.enabled = true;
        s.noise.sigma_position = case.sigma_position;
        s.noise.sigma_yaw = case.sigma_yaw;
        s.noise.seed = case.seed;
        s.initial.eta[3] -= case.direction_deg.to_radians();
        s.faults = case
            .fault
            .map(|f| Fault::loss(f.thruster, f.loss, f.time))
            .into_iter()
            .collect();
        s
    }
}

/// A reference flown at `speed` times its own pace (`r(speed t)`) and turned by
/// `angle` (rad) about the vertical.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transformed<R> {
    /// The reference.
    pub inner: R,
    /// The angle (rad).
    pub angle: f64,
    /// The time scale (1: as given).
    pub speed: f64,
}

impl<R: ReferenceSource> ReferenceSource for Transformed<R> {
    fn sample(&self, t: f64) -> Reference {
        let (s, c) = self.angle.sin_cos();
        let turn = |v: Vector4| Vector4::new(c * v[0] - s * v[1], s * v[0] + c * v[1], v[2], v[3]);
        let k = self.speed;
        let r = self.inner.sample(k * t);
        let mut pos = turn(r.pos);
        pos[3] += self.angle;
        Reference {
            pos,
            vel: turn(r.vel) * k,
            acc: turn(r.acc) * (k * k),
        }
    }
}

/// The pace of eq (34) on `frame`: the paper's on the paper frame; half of it on the
/// vectored frame, whose two T200s give 103 N down and 80 N up where eq (34)'s heave
/// (0.5 m/s at its peak) takes 248 N of damping at full pace (every scheme then
/// saturates about 70 % of the time): at half pace 78 N, within the frame but at its
/// edge, so the disturbance and faults push it over.
pub fn path_speed(frame: FrameKind) -> f64 {
    match frame {
        FrameKind::Paper => 1.0,
        FrameKind::Vectored6 => 0.5,
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Finished, tracking.
    Ok,
    /// Finished with a true RMS tracking error over [`DIVERGED_RMS`] or non-finite
    /// figures.
    Diverged,
    /// A control step was refused (a non-finite input: the loop blew up).
    Refused,
}

impl Status {
    /// Its name in the rows.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::Refused => "refused",
        }
    }
}

/// A run is diverged beyond this root-mean-square tracking error, `sqrt(RMSET^2 / T)`
/// (m): twice the 2.24 m initial error of `x1(0) = 0` from eq (34)'s start.
pub const DIVERGED_RMS: f64 = 5.0;

/// The figures of one (case, scheme).
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Case index.
    pub case: u64,
    /// Scheme name.
    pub scheme: String,
    /// Scenario 1, 2 or 3.
    pub scenario: u8,
    /// Frame.
    pub frame: FrameKind,
    /// Noise decade.
    pub noise: &'static str,
    /// How it ended.
    pub status: Status,
    /// Eq (40) from t = 0 (m s^1/2); NaN when refused.
    pub rmset: f64,
    /// Eq (40) over t >= 10 s.
    pub rmset_10: f64,
    /// Eq (39) (N s).
    pub int: f64,
    /// Fraction of control steps with a saturated thruster.
    pub saturated: f64,
}

fn num(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "null".to_string()
    }
}

impl Row {
    /// The row as one JSON line, fixed formatting: RMSET to 1e-6, INT to 1e-3.
    pub fn line(&self) -> String {
        format!(
            "{{\"case\":{},\"scheme\":{},\"scenario\":{},\"frame\":\"{}\",\"noise\":\"{}\",\
             \"status\":\"{}\",\"rmset\":{},\"rmset_10\":{},\"int\":{},\"saturated\":{}}}",
            self.case,
            serde_json::Value::from(self.scheme.as_str()),
            self.scenario,
            self.frame.name(),
            self.noise,
            self.status.name(),
            num(self.rmset, 6),
            num(self.rmset_10, 6),
            num(self.int, 3),
            num(self.saturated, 6),
        )
    }
}

/// Flies `case` (its scenario `s`, from [`Inputs::scenario`]) with `spec` for
/// `duration` s, keeping a sample every `record_every` steps: the detector (with
/// reallocation) on in Scenario 3 only, as the paper runs Scenarios 1 and 2 without one.
pub fn fly(
    s: &Scenario,
    inputs: &Inputs,
    case: &Case,
    spec: &ControllerSpec,
    duration: f64,
    record_every: usize,
) -> Result<RunResult, StepError> {
    let reference = Transformed {
        inner: PaperTrajectory,
        angle: -case.direction_deg.to_radians(),
        speed: path_speed(case.frame),
    };
    let opts = RunOptions {
        duration,
        seed: case.seed,
        record_every,
        fdi: case.fault.map(|_| inputs.fdi),
        reallocate: case.fault.is_some(),
    };
    run(s, spec, &reference, &opts)
}

/// Runs `case` with `spec` for `duration` s ([`fly`]) and keeps its row.
pub fn run_one(inputs: &Inputs, case: &Case, spec: &ControllerSpec, duration: f64) -> Row {
    let s = inputs.scenario(case);
    let mut row = Row {
        case: case.index,
        scheme: spec.name.clone(),
        scenario: case.scenario,
        frame: case.frame,
        noise: noise_bucket(case.sigma_position),
        status: Status::Refused,
        rmset: f64::NAN,
        rmset_10: f64::NAN,
        int: f64::NAN,
        saturated: f64::NAN,
    };
    if let Ok(r) = fly(&s, inputs, case, spec, duration, 0) {
        let m = r.metrics;
        let steps = (m.duration / s.sensor_period).round().max(1.0);
        row.rmset = m.rmset;
        row.rmset_10 = m.rmset_after_10s();
        row.int = m.int;
        row.saturated = m.saturated_steps as f64 / steps;
        let finite = m.rmset.is_finite() && m.int.is_finite();
        row.status = if finite && m.rms_tracking() <= DIVERGED_RMS {
            Status::Ok
        } else {
            Status::Diverged
        };
    }
    row
}
