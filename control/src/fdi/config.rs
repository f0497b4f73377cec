//! The detector's settings (`config/fdi.toml`), each declared once with its range
//! ([`FdiConfig::TUNABLES`]) and checked once.

use model::config::Tunable;
use model::{DOF, Error, Problems};

use super::MAX_SAMPLES;

/// Detector settings (validated by [`FdiConfig::check`]; ranges in
/// [`FdiConfig::TUNABLES`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct FdiConfig {
    /// Bandwidth of the diagnostic observer (rad/s).
    pub observer_bandwidth: f64,
    /// Test period (s).
    pub sample_period: f64,
    /// Window (s); at most `MAX_SAMPLES` samples.
    pub window: f64,
    /// Onset candidates from `min_lag` to `max_lag` before the newest sample (s).
    pub min_lag: f64,
    /// See `min_lag` (s); less than the window, so a background remains before it.
    pub max_lag: f64,
    /// Smallest residual scale per channel x, y, z (N) and psi (N m). The scale in use
    /// is the larger of this and the RMS of the residual left by the background in
    /// recent healthy tests (time constant `sigma_time`), so that the statistic means
    /// the same in calm water and in a storm.
    pub sigma: [f64; DOF],
    /// Time constant of the residual scale estimate (s).
    pub sigma_time: f64,
    /// Time constant of the online estimate of the measurement noise (s), from which
    /// the residual scale floor follows (see `noise`): the floor in use is the larger of
    /// `sigma` and what the measured noise puts in the residual as the test sees it.
    #[serde(default = "default_noise_time")]
    pub noise_time: f64,
    /// Factor on the variance the measured noise puts in the residual before it is
    /// used as the floor (>= 1): the statistic is the largest of some 200 correlated
    /// tests per window, so a scale of exactly the noise's would cross the threshold by
    /// chance (calibrated on fault-free calibration runs, README "noise").
    #[serde(default = "default_noise_margin")]
    pub noise_margin: f64,
    /// A loss declared for another thruster less than this after a loss was declared
    /// (s), or one that would leave the thrusters in use unable to span the four
    /// degrees of freedom or to give the recent mean wrench, is the detector's fault:
    /// reported, nothing switched off (see the module header). 0 = only the span and
    /// wrench checks.
    #[serde(default = "default_cascade_time")]
    pub cascade_time: f64,
    /// Degree of the polynomial background (0..=3).
    pub degree: usize,
    /// Include the applied wrench, through the observer, in the background (absorbs
    /// a model error proportional to the command, e.g. a wrong mass).
    pub model_error_term: bool,
    /// Prior standard deviation of that term's coefficient in a window (fraction of the
    /// told wrench). The term is fitted per window, but a closed loop's told wrench
    /// answers a fault too (the law makes up for the lost thrust), so a coefficient free
    /// to take any value absorbs part of every fault; the prior lets the coefficient
    /// range over the model errors the vehicle may have (0.3: the ±30 % parameter
    /// uncertainty the controllers are designed for) and counts it in the statistic's
    /// covariance (see `glr`). 10 leaves it practically free.
    #[serde(default = "default_model_error_prior")]
    pub model_error_prior: f64,
    /// GLR statistic above which a change is declared.
    pub threshold: f64,
    /// A thruster's change must explain at least this fraction of what a change of
    /// free direction (every channel its own, with the same time course) explains, less
    /// `threshold` (0..1): an external change (a disturbance switched on, a collision)
    /// along no thruster's column is not a thruster fault. 0 = off.
    pub consistency: f64,
    /// Smallest effectiveness change reported (0..1).
    pub min_change: f64,
    /// Consecutive samples agreeing before a change is declared.
    pub confirm: usize,
    /// Effectiveness below which a thruster is taken as dead and switched off.
    pub dead_below: f64,
    /// Another thruster is a plausible explanation too when its statistic is both
    /// within `separation` of the best (the statistics are twice log-likelihood ratios,
    /// so this is the evidence that prefers one thruster to another) and at least
    /// `ambiguity` times the best.
    pub separation: f64,
    /// See `separation` (0..1).
    pub ambiguity: f64,
    /// Time after a declared change before testing again (s), on top of the window.
    pub settle: f64,
    /// Time after the detector starts (or restarts: arming, a measurement gap) before
    /// the first test (s): the controller's start-up transient, where a model error
    /// (mass, damping) is as large as any fault, is not tested.
    pub warmup: f64,
    /// Peak thrust per thruster of the null-space probe (N); 0 = off, passive
    /// detection only (see `probe` and README, "Active probing").
    pub probe_amplitude: f64,
    /// Frequency of the probe (Hz).
    pub probe_frequency: f64,
    /// With the probe: time after a group's declaration during which the share test
    /// sorts out which of its thrusters lost the thrust (s).
    pub resolve_time: f64,
}

fn default_noise_time() -> f64 {
    1.0
}

fn default_noise_margin() -> f64 {
    4.0
}

fn default_cascade_time() -> f64 {
    10.0
}

fn default_model_error_prior() -> f64 {
    0.3
}

/// `FdiConfig::TUNABLES` entry `f(field, param, min, max, unit, description)`.
const fn f(
    field: &'static str,
    param: &'static str,
    min: f64,
    max: f64,
    unit: &'static str,
    description: &'static str,
) -> Tunable {
    Tunable::float(field, param, min, max, unit, description)
}

impl FdiConfig {
    /// FD_THRESH. 0.01..1e6: the statistic is twice a log-likelihood ratio of residuals
    /// in units of their scale, so its range does not depend on the frame (a T200 vehicle
    /// or the paper's 10 kN one); calibrated at 10, and above 1e6 no fault a calibration
    /// would still want to see is left.
    pub const THRESHOLD: Tunable = f(
        "threshold",
        "FD_THRESH",
        0.01,
        1e6,
        "",
        "GLR statistic above which a change is declared",
    );

    /// FD_PROBE. 0..20 N: at most half a T200's reverse thrust (40.2 N), so that the
    /// control keeps its margin on a real vehicle; the paper's 10 kN frame is probed
    /// with 10 N (docs/fault-detection.md). The allocation scales the probe down near a
    /// thrust limit.
    pub const PROBE_AMPLITUDE: Tunable = f(
        "probe_amplitude",
        "FD_PROBE",
        0.0,
        20.0,
        "N",
        "peak thrust per thruster of the null-space probe (0 = off)",
    );

    /// Every key of the file, in field order: the one declaration [`Self::check`] reads.
    /// Only [`Self::THRESHOLD`] and [`Self::PROBE_AMPLITUDE`] are parameters: the rest
    /// shape the detector, which is built once at start.
    pub const TUNABLES: [Tunable; 25] = [
        f(
            "observer_bandwidth",
            "",
            0.1,
            1000.0,
            "rad/s",
            "diagnostic observer bandwidth",
        ),
        f("sample_period", "", 1e-4, 1.0, "s", "test period"),
        f("window", "", 0.0, 60.0, "s", "residual window of a test"),
        f(
            "min_lag",
            "",
            0.0,
            60.0,
            "s",
            "onsets tested from this before the newest sample",
        ),
        f(
            "max_lag",
            "",
            0.0,
            60.0,
            "s",
            "... to this (min_lag..window)",
        ),
        f(
            "sigma",
            "",
            1e-9,
            1e9,
            "N or N m",
            "smallest residual scale",
        )
        .channels(),
        f(
            "sigma_time",
            "",
            0.0,
            3600.0,
            "s",
            "time constant of the residual scale",
        ),
        f(
            "noise_time",
            "",
            1e-3,
            3600.0,
            "s",
            "time constant of the noise estimate",
        ),
        f(
            "noise_margin",
            "",
            1.0,
            1e6,
            "",
            "factor on the noise's residual variance",
        ),
        f(
            "cascade_time",
            "",
            0.0,
            3600.0,
            "s",
            "a second loss within this is suspect",
        ),
        Tunable::int(
            "degree",
            "",
            0.0,
            3.0,
            "",
            "degree of the polynomial background",
        ),
        Tunable::flag(
            "model_error_term",
            "",
            "the applied wrench in the background",
        ),
        f(
            "model_error_prior",
            "",
            0.0,
            10.0,
            "",
            "prior spread of the model-error coefficient",
        ),
        Self::THRESHOLD,
        f(
            "consistency",
            "",
            0.0,
            1.0,
            "",
            "share of a free change a column must explain",
        ),
        f(
            "min_change",
            "",
            0.0,
            1.0,
            "",
            "smallest effectiveness change reported",
        ),
        Tunable::int("confirm", "", 1.0, 1000.0, "", "consecutive tests agreeing"),
        f(
            "dead_below",
            "",
            0.0,
            1.0,
            "",
            "effectiveness below which a thruster is off",
        ),
        f(
            "separation",
            "",
            0.0,
            1e12,
            "",
            "statistic gap to a plausible alternative",
        ),
        f(
            "ambiguity",
            "",
            0.0,
            1.0,
            "",
            "ratio to the best of a plausible alternative",
        ),
        f(
            "settle",
            "",
            0.0,
            60.0,
            "s",
            "wait after a declaration, on top of the window",
        ),
        f(
            "warmup",
            "",
            0.0,
            3600.0,
            "s",
            "wait after start before the first test",
        ),
        Self::PROBE_AMPLITUDE,
        f(
            "probe_frequency",
            "",
            0.01,
            2500.0,
            "Hz",
            "probe frequency (<= 1 / (4 sample_period))",
        ),
        f(
            "resolve_time",
            "",
            0.0,
            60.0,
            "s",
            "share test's time after a group's declaration",
        ),
    ];

    /// The value at `field`, a key of the file as in [`Tunable::fields`] (`sigma[2]`).
    pub fn value(&self, field: &str) -> Option<f64> {
        let flag = |b: bool| f64::from(u8::from(b));
        Some(match field {
            "observer_bandwidth" => self.observer_bandwidth,
            "sample_period" => self.sample_period,
            "window" => self.window,
            "min_lag" => self.min_lag,
            "max_lag" => self.max_lag,
            "sigma[0]" => self.sigma[0],
            "sigma[1]" => self.sigma[1],
            "sigma[2]" => self.sigma[2],
            "sigma[3]" => self.sigma[3],
            "sigma_time" => self.sigma_time,
            "noise_time" => self.noise_time,
            "noise_margin" => self.noise_margin,
            "cascade_time" => self.cascade_time,
            "degree" => self.degree as f64,
            "model_error_term" => flag(self.model_error_term),
            "model_error_prior" => self.model_error_prior,
            "threshold" => self.threshold,
            "consistency" => self.consistency,
            "min_change" => self.min_change,
            "confirm" => self.confirm as f64,
            "dead_below" => self.dead_below,
            "separation" => self.separation,
            "ambiguity" => self.ambiguity,
            "settle" => self.settle,
            "warmup" => self.warmup,
            "probe_amplitude" => self.probe_amplitude,
            "probe_frequency" => self.probe_frequency,
            "resolve_time" => self.resolve_time,
            _ => return None,
        })
    }

    /// Checks every value against [`Self::TUNABLES`], `max_lag` against
    /// `min_lag..=window`, the probe frequency against a quarter of the test rate and the
    /// window's length in samples; returns every problem with its field.
    pub fn check(&self) -> Result<(), Error> {
        let mut p = Problems::new();
        for t in &Self::TUNABLES {
            for field in t.fields() {
                let v = self.value(&field).expect("a declared tunable has a value");
                t.check(&mut p, field, v);
            }
        }
        p.check(
            (self.min_lag..=self.window).contains(&self.max_lag),
            "max_lag",
            format!(
                "{} s must lie in [min_lag, window] = [{}, {}] s",
                self.max_lag, self.min_lag, self.window
            ),
        );
        let top = 0.25 / self.sample_period;
        p.check(
            self.probe_frequency <= top,
            "probe_frequency",
            format!(
                "{} Hz is above a quarter of the test rate ({top} Hz)",
                self.probe_frequency
            ),
        );
        let n = self.samples();
        p.check(
            (8..=MAX_SAMPLES).contains(&n),
            "window",
            format!("window / sample_period = {n} samples: 8..={MAX_SAMPLES} are supported"),
        );
        p.finish(())
    }

    /// Samples in a window.
    pub fn samples(&self) -> usize {
        (self.window / self.sample_period).round() as usize
    }
}
