//! The deterministic case generator: case `i` of a campaign with master seed `S` is
//! drawn from its own generator, ChaCha8 keyed by `S` on stream `i`, so any shard can
//! regenerate any case without drawing the others, and a case never depends on how
//! many cases the campaign has or how it is split.
//!
//! Every variate is drawn in a fixed order whether the case uses it or not (a
//! fault-free case still draws its fault), so one field's range never shifts another.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Disturbance scale s of eq (32) on the paper frame: the paper's 50 ... 300 (its
/// Sections 5.1 and 5.2 use 50, 200 and 300).
pub const SCALE_PAPER: [f64; 2] = [50.0, 300.0];
/// Disturbance scale on the vectored T200 frame: 10 ... 100. Eq (32) peaks at about
/// 0.93 s N on x (s = 100: 93 N) where the four 51.5 N thrusters at 45 deg give about
/// 114 N of pure surge or sway (docs/guidance.md), so the top of the range saturates
/// (the more with a fault); the paper's s = 200 would exceed the frame on its own.
pub const SCALE_VECTORED: [f64; 2] = [10.0, 100.0];
/// Phase (s): eq (32) is evaluated at `t + phase`. Its three frequencies (0.5, 0.8
/// and 4 rad/s) share the period 20 pi s, so this range covers every relative phase.
pub const PHASE: [f64; 2] = [0.0, 20.0 * std::f64::consts::PI];
/// Parameter uncertainty delta per group (true = (1 + delta) nominal), Scenarios 2
/// and 3: the paper's 30 %, either sign.
pub const UNCERTAINTY: [f64; 2] = [-0.3, 0.3];
/// Position noise sigma (m), log-uniform: the paper's 1e-5 m to 0.2 m (an acoustic
/// fix of the realistic suite, `config/scenarios/realistic.toml`).
pub const SIGMA_POSITION: [f64; 2] = [1e-5, 0.2];
/// Yaw noise sigma (rad), log-uniform at the same quantile as the position noise:
/// the paper's 1e-5 rad to 0.01 rad (a magnetometer's 0.5 deg).
pub const SIGMA_YAW: [f64; 2] = [1e-5, 1e-2];
/// Fraction of the thrust lost in a fault case.
pub const LOSS: [f64; 2] = [0.3, 1.0];
/// Earliest fault time (s): the detector's warm-up (`config/fdi.toml`).
pub const FAULT_EARLIEST: f64 = 5.0;
/// Latest fault time as a fraction of the duration.
pub const FAULT_LATEST: f64 = 0.7;
/// Probability of Scenario 1 (no uncertainty, no fault), of Scenario 2 (uncertainty),
/// the rest Scenario 3 (uncertainty and a thruster fault).
pub const SCENARIO_P: [f64; 2] = [0.25, 0.5];

/// The thruster frame of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrameKind {
    /// `config/frames/paper.toml`: 10 kN, no lag, the paper's idealization.
    Paper,
    /// `config/frames/vectored6.toml`: T200 thrusters, 51.5 / 40.2 N, 0.05 s lag.
    Vectored6,
}

impl FrameKind {
    /// Its name in the outputs.
    pub fn name(self) -> &'static str {
        match self {
            FrameKind::Paper => "paper",
            FrameKind::Vectored6 => "vectored6",
        }
    }
}

/// A thruster loss.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FaultCase {
    /// Thruster, 0-based.
    pub thruster: usize,
    /// Fraction of thrust lost.
    pub loss: f64,
    /// Onset (s).
    pub time: f64,
}

/// Everything that defines one case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// Index in the campaign, from 0.
    pub index: u64,
    /// Noise seed of the run (every scheme gets the same).
    pub seed: u64,
    /// The paper's scenario it varies: 1 (disturbance), 2 (plus parameter
    /// uncertainty), 3 (plus a thruster fault, detector and reallocation on).
    pub scenario: u8,
    /// Thruster frame.
    pub frame: FrameKind,
    /// Disturbance scale s of eq (32).
    pub scale: f64,
    /// Horizontal angle of the disturbance's axes from the path's (deg, -180 ... 180).
    pub direction_deg: f64,
    /// Phase of eq (32) (s).
    pub phase: f64,
    /// Parameter uncertainty delta of M (and C), linear D, quadratic D, g - B.
    pub uncertainty: [f64; 4],
    /// Position noise sigma (m).
    pub sigma_position: f64,
    /// Yaw noise sigma (rad).
    pub sigma_yaw: f64,
    /// The thruster loss (Scenario 3).
    pub fault: Option<FaultCase>,
}

/// The generator of case `index` of a campaign seeded with `master`.
pub fn rng(master: u64, index: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(master);
    r.set_stream(index);
    r
}

fn lerp(r: [f64; 2], u: f64) -> f64 {
    r[0] + (r[1] - r[0]) * u
}

fn log_lerp(r: [f64; 2], u: f64) -> f64 {
    (r[0].ln() + (r[1].ln() - r[0].ln()) * u).exp()
}

/// Case `index` of the campaign seeded with `master`, for runs of `duration` s (the
/// fault time is drawn in [`FAULT_EARLIEST`, `FAULT_LATEST` x duration]).
pub fn generate(master: u64, index: u64, duration: f64) -> Case {
    let mut r = rng(master, index);
    let seed: u64 = r.random();
    let mut u = || r.random_range(0.0..1.0);
    let p_scenario = u();
    let frame = if u() < 0.5 {
        FrameKind::Paper
    } else {
        FrameKind::Vectored6
    };
    let u_scale = u();
    let direction_deg = lerp([-180.0, 180.0], u());
    let phase = lerp(PHASE, u());
    let delta = [u(), u(), u(), u()].map(|v| lerp(UNCERTAINTY, v));
    let u_noise = u();
    let thruster = ((u() * 6.0) as usize).min(5);
    let loss = lerp(LOSS, u());
    let earliest = FAULT_EARLIEST.min(0.5 * duration);
    let time = lerp([earliest, (FAULT_LATEST * duration).max(earliest)], u());
    let scenario = if p_scenario < SCENARIO_P[0] {
        1
    } else if p_scenario < SCENARIO_P[0] + SCENARIO_P[1] {
        2
    } else {
        3
    };
    let scale = lerp(
        match frame {
            FrameKind::Paper => SCALE_PAPER,
            FrameKind::Vectored6 => SCALE_VECTORED,
        },
        u_scale,
    );
    Case {
        index,
        seed,
        scenario,
        frame,
        scale,
        direction_deg,
        phase,
        uncertainty: if scenario == 1 { [0.0; 4] } else { delta },
        sigma_position: log_lerp(SIGMA_POSITION, u_noise),
        sigma_yaw: log_lerp(SIGMA_YAW, u_noise),
        fault: (scenario == 3).then_some(FaultCase {
            thruster,
            loss,
            time,
        }),
    }
}

/// Cases `0..n`.
pub fn all(master: u64, n: u64, duration: f64) -> Vec<Case> {
    (0..n).map(|i| generate(master, i, duration)).collect()
}

/// The noise buckets of the summary: decades of the position sigma.
pub const NOISE_BUCKETS: [&str; 5] = ["1e-5", "1e-4", "1e-3", "1e-2", "1e-1"];

/// The decade of `sigma` (m): `"1e-3"` for 1e-3 <= sigma < 1e-2.
pub fn noise_bucket(sigma: f64) -> &'static str {
    let d = sigma.log10().floor() as i32;
    NOISE_BUCKETS[(d + 5).clamp(0, 4) as usize]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_and_mix() {
        let cases = all(7, 2000, 60.0);
        let mut per = [0usize; 3];
        for c in &cases {
            per[usize::from(c.scenario) - 1] += 1;
            assert!((-180.0..=180.0).contains(&c.direction_deg));
            assert!(c.sigma_position >= 1e-5 && c.sigma_position <= 0.2);
            assert!(c.uncertainty.iter().all(|d| d.abs() <= 0.3));
            if let Some(f) = c.fault {
                assert!(f.time >= 5.0 && f.time <= 42.0 && f.thruster < 6);
                assert!((0.3..=1.0).contains(&f.loss));
            }
        }
        assert!(per.iter().all(|&n| n > 400), "{per:?}");
        assert_eq!(noise_bucket(1e-5), "1e-5");
        assert_eq!(noise_bucket(0.0099), "1e-3");
        assert_eq!(noise_bucket(0.2), "1e-1");
    }
}
