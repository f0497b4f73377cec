//! The detector's settings (`config/fdi.toml`), checked once.

use model::DOF;

use super::MAX_SAMPLES;

/// Detector settings (validated by [`FdiConfig::check`]).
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

impl FdiConfig {
    /// Checks the values; returns every problem with its field.
    pub fn check(&self) -> Result<(), String> {
        let mut p = Vec::new();
        let mut range = |name: &str, v: f64, lo: f64, hi: f64| {
            if !(v.is_finite() && v >= lo && v <= hi) {
                p.push(format!("{name} = {v} is outside [{lo}, {hi}]"));
            }
        };
        range("observer_bandwidth", self.observer_bandwidth, 0.1, 1000.0);
        range("sample_period", self.sample_period, 1e-4, 1.0);
        range("window", self.window, 0.0, 60.0);
        range("min_lag", self.min_lag, 0.0, 60.0);
        range("max_lag", self.max_lag, self.min_lag, self.window);
        for (i, s) in self.sigma.iter().enumerate() {
            range(&format!("sigma[{i}]"), *s, 1e-9, 1e9);
        }
        range("threshold", self.threshold, 0.0, 1e12);
        range("consistency", self.consistency, 0.0, 1.0);
        range("min_change", self.min_change, 0.0, 1.0);
        range("confirm", self.confirm as f64, 1.0, 1000.0);
        range("dead_below", self.dead_below, 0.0, 1.0);
        range("separation", self.separation, 0.0, 1e12);
        range("ambiguity", self.ambiguity, 0.0, 1.0);
        range("settle", self.settle, 0.0, 60.0);
        range("sigma_time", self.sigma_time, 0.0, 3600.0);
        range("noise_time", self.noise_time, 1e-3, 3600.0);
        range("noise_margin", self.noise_margin, 1.0, 1e6);
        range("cascade_time", self.cascade_time, 0.0, 3600.0);
        range("warmup", self.warmup, 0.0, 3600.0);
        range("degree", self.degree as f64, 0.0, 3.0);
        range("probe_amplitude", self.probe_amplitude, 0.0, 1e4);
        range("resolve_time", self.resolve_time, 0.0, 60.0);
        range(
            "probe_frequency",
            self.probe_frequency,
            0.01,
            0.25 / self.sample_period,
        );
        let n = self.samples();
        if !(8..=MAX_SAMPLES).contains(&n) {
            p.push(format!(
                "window / sample_period = {n} samples: 8..={MAX_SAMPLES} are supported"
            ));
        }
        if p.is_empty() {
            Ok(())
        } else {
            Err(p.join("; "))
        }
    }

    /// Samples in a window.
    pub fn samples(&self) -> usize {
        (self.window / self.sample_period).round() as usize
    }
}
