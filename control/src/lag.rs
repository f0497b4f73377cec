//! The thrusters' first-order lag as the control core models it: each thruster's
//! thrust follows its command with the time constant `T_k` of the frame file
//! (`f' = (c - f) / T`; plant-sim integrates the same law), so over an interval `h`
//! under a held command `c` from the thrust `f0`:
//!
//! ```text
//! f(h) = c + (f0 - c) exp(-h/T),   mean over [0, h] = c + (f0 - c) (T/h) (1 - exp(-h/T))
//! ```
//!
//! The observer's input over an interval is the mean (the force the vehicle felt), the
//! fault detector's the thrust at the end. A thruster with `T = 0` gives its command at
//! once.

use model::Vector6;

/// The modelled thrust of six thrusters under their commands.
#[derive(Debug, Clone, PartialEq)]
pub struct ThrusterLag {
    /// Each thruster's time constant (s; 0 = none).
    time_constant: Vector6,
    /// The thrusts commanded last (N); they act until the next [`ThrusterLag::advance`].
    commanded: Vector6,
    /// The thrusts produced now (N).
    thrust: Vector6,
}

impl ThrusterLag {
    /// Thrusters with these time constants (s), all at rest.
    pub fn new(time_constant: Vector6) -> Self {
        ThrusterLag {
            time_constant,
            commanded: Vector6::zeros(),
            thrust: Vector6::zeros(),
        }
    }

    /// Whether any thruster lags its command.
    pub fn lags(&self) -> bool {
        self.time_constant.iter().any(|&t| t > 0.0)
    }

    /// The thrusts (N) commanded from now on.
    pub fn command(&mut self, thrust: &Vector6) {
        self.commanded = *thrust;
    }

    /// The thrusts commanded last (N).
    pub fn commanded(&self) -> &Vector6 {
        &self.commanded
    }

    /// The thrusts produced now (N).
    pub fn thrust(&self) -> &Vector6 {
        &self.thrust
    }

    /// Advances `dt` (s) under the last command; returns each thruster's mean thrust
    /// over the interval (N). A non-positive `dt` changes nothing and returns the
    /// thrust now.
    pub fn advance(&mut self, dt: f64) -> Vector6 {
        if dt.is_nan() || dt <= 0.0 {
            return self.thrust;
        }
        let mut mean = Vector6::zeros();
        for k in 0..6 {
            let (tc, c, f0) = (self.time_constant[k], self.commanded[k], self.thrust[k]);
            let (a, m) = if tc > 0.0 {
                let a = 1.0 - (-dt / tc).exp();
                (a, c + (f0 - c) * tc / dt * a)
            } else {
                (1.0, c)
            };
            self.thrust[k] += a * (c - f0);
            mean[k] = m;
        }
        mean
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mean_and_the_end_follow_the_exact_solution() {
        let mut lag = ThrusterLag::new(Vector6::new(0.05, 0.0, 0.05, 0.05, 0.05, 0.05));
        lag.command(&Vector6::repeat(10.0));
        let mean = lag.advance(0.05);
        let e = (-1.0f64).exp();
        assert!((lag.thrust()[0] - 10.0 * (1.0 - e)).abs() < 1e-12);
        assert!((mean[0] - 10.0 * e).abs() < 1e-12, "mean {}", mean[0]);
        // No lag: the command at once, and as the mean.
        assert_eq!((lag.thrust()[1], mean[1]), (10.0, 10.0));
        // The mean is the integral: many small steps give the same.
        let mut fine = ThrusterLag::new(Vector6::repeat(0.05));
        fine.command(&Vector6::repeat(10.0));
        let n = 10_000;
        let sum: f64 = (0..n).map(|_| fine.advance(0.05 / n as f64)[0]).sum();
        assert!((sum / n as f64 - mean[0]).abs() < 1e-6);
        assert!(!ThrusterLag::new(Vector6::zeros()).lags());
    }
}
