//! The FAESO's fuzzy error range under realistic sensing.
//!
//! The FAESO (eq 13-14) schedules its bandwidth on the filtered innovation
//! `|e_bar_y|`: small innovation, low bandwidth (noise rejected); large innovation (the
//! observer lagging a changing disturbance), high bandwidth. The paper's range,
//! `e_y in [0, 2e-3]` m, was set for 1e-5 m of noise, where `e_bar_y` is all lag. The
//! error of a fused estimate is not white: it wanders by a fraction of its 1-sigma
//! `sigma_p` over seconds and jumps at every fix, and the part of it the observer
//! does not follow reaches `e_bar_y` as a floor that noise alone sets. The rule keeps
//! the paper's span above that floor:
//!
//! ```text
//! e_y in [kappa sigma_p, kappa sigma_p + 2e-3]   (m and rad alike, every channel)
//! ```
//!
//! with `sigma_p` the navigator's mean reported horizontal 1-sigma (larger axis) at
//! the fix noise in use, and one constant `kappa`: three times the RMS of the part of
//! `e_bar_y` that the sensing adds (the difference of squares of its RMS under
//! realistic and ideal sensing), divided by `sigma_p`, measured on the tuning seeds
//! at the shipped fix noise (0.2 m) for FADSC+FAESO with the paper's range in Section
//! 5.1's two scenarios. It is measured once and applied to every fix noise; nothing is
//! set per noise level nor per scenario.

use control::ControllerSpec;
use control::eso::Bandwidth;
use control::fuzzy::FuzzyScheduler;

/// The paper's FAESO error range (m, rad).
pub const PAPER_RANGE: [f64; 2] = [0.0, 2e-3];

/// The error range of the rule for a fused-estimate 1-sigma `sigma_p` (m).
pub fn range(kappa: f64, sigma_p: f64) -> [f64; 2] {
    let floor = kappa * sigma_p;
    [PAPER_RANGE[0] + floor, PAPER_RANGE[1] + floor]
}

/// `spec` with its FAESO's error range set to `input` (a fixed-bandwidth observer is
/// returned as it is).
pub fn with_range(spec: &ControllerSpec, input: [f64; 2]) -> ControllerSpec {
    let mut s = spec.clone();
    if let Bandwidth::Fuzzy { scheduler, zeta } = spec.observer {
        let scheduler = FuzzyScheduler::new(input, scheduler.output(), "observer")
            .expect("a finite range with min < max");
        s.observer = Bandwidth::Fuzzy { scheduler, zeta };
    }
    s
}

/// `kappa` from the RMS of `e_bar_y` under realistic (`real`) and ideal (`ideal`)
/// sensing and the fused estimate's 1-sigma `sigma_p` (m): `3 sqrt(real^2 - ideal^2) /
/// sigma_p`.
pub fn kappa(real: f64, ideal: f64, sigma_p: f64) -> f64 {
    3.0 * (real * real - ideal * ideal).max(0.0).sqrt() / sigma_p
}

/// The rule's constant and the fused estimate's 1-sigma per fix noise, from the tuning
/// seeds ([`rule`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The navigator's velocity random walk picked (m^2/s^3), station and paper ...
    pub velocity_noise: [f64; 2],
    /// ... and the tuning seeds' mean fed-pose horizontal RMS at every grid point (m).
    pub velocity_noise_grid: [Vec<(f64, f64)>; 2],
    /// kappa.
    pub kappa: f64,
    /// RMS `e_bar_y` (x), FADSC+FAESO, paper range, realistic at 0.2 m (m).
    pub innovation_real: f64,
    /// ... ideal (m).
    pub innovation_ideal: f64,
    /// `(fix sigma, the navigator's mean reported horizontal 1-sigma)` (m).
    pub sigma_p: Vec<(f64, f64)>,
}

impl Calibration {
    /// sigma_p at fix noise `sigma`.
    pub fn sigma_p(&self, sigma: f64) -> f64 {
        self.sigma_p
            .iter()
            .find(|(s, _)| *s == sigma)
            .map(|p| p.1)
            .expect("calibrated at every fix noise of the plan")
    }

    /// The rule's error range at fix noise `sigma`.
    pub fn range(&self, sigma: f64) -> [f64; 2] {
        range(self.kappa, self.sigma_p(sigma))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_floor_shifts_the_paper_span() {
        assert_eq!(range(0.0, 0.05), PAPER_RANGE);
        let r = range(0.1, 0.05);
        assert!((r[0] - 0.005).abs() < 1e-15 && (r[1] - 0.007).abs() < 1e-15);
        assert!((kappa(5.0, 4.0, 1.0) - 9.0).abs() < 1e-12);
        assert_eq!(kappa(1.0, 2.0, 1.0), 0.0);
    }
}
