//! What the detector declares, and how thrusters are named to a person.

/// What the detector concluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Effectiveness reduced.
    Fault,
    /// Effectiveness below `dead_below`, or within two standard errors of
    /// zero: switched off.
    Dead,
    /// Back to health.
    Recovered,
    /// Several thrusters explain the residual about as well: nothing changed.
    Ambiguous,
    /// A loss the cascade guard refused (see `guard`): the detector's fault, nothing
    /// changed.
    Inconsistent,
}

/// A declared change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diagnosis {
    /// What.
    pub kind: Kind,
    /// The thrusters concerned (bit k = thruster k + 1); more than one bit: cannot be
    /// told apart.
    pub thrusters: u8,
    /// Estimated effectiveness of the thruster, if it alone were at fault (0..1).
    pub effectiveness: f64,
    /// Estimated onset (s).
    pub onset: f64,
    /// When declared (s).
    pub at: f64,
    /// The GLR statistic.
    pub statistic: f64,
}

/// "3", "5 or 6", "1, 4 or 6": the thrusters of a mask (bit k = thruster k + 1), as
/// the declarations name them.
pub fn names(mask: u8) -> String {
    let v: Vec<String> = (0..model::THRUSTERS)
        .filter(|k| mask & (1 << k) != 0)
        .map(|k| (k + 1).to_string())
        .collect();
    match v.len() {
        0 => String::new(),
        1 => v[0].clone(),
        n => format!("{} or {}", v[..n - 1].join(", "), v[n - 1]),
    }
}

/// A thruster whose estimated effectiveness lies within this many standard errors of
/// zero is taken as dead, like one below `dead_below`. The estimate's standard error is
/// `|de| / sqrt(S)` (the GLR's least-squares change `de` and statistic `S`). Without
/// this rule, a thruster estimated just above `dead_below` could never be switched off
/// afterwards: the change to zero is smaller than `min_change`, so it is never declared,
/// and the allocation keeps asking that thruster for `1 / e` times its share. A fast
/// disturbance observer makes up for a lost thruster within the test's window, and the
/// estimate of a dead thruster then spreads over 0-0.11 (docs/fault-detection.md).
pub(super) const DEAD_WITHIN: f64 = 2.0;

/// Whether effectiveness `e`, estimated with the change `de` at statistic `s`, is to
/// be taken as dead: below `dead_below`, or within [`DEAD_WITHIN`] standard errors of
/// zero.
pub(super) fn is_dead(e: f64, de: f64, s: f64, dead_below: f64) -> bool {
    e < dead_below || (s > 0.0 && e < DEAD_WITHIN * de.abs() / s.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thrusters_are_named_from_one() {
        assert_eq!(names(0b000100), "3");
        assert_eq!(names(0b110000), "5 or 6");
        assert_eq!(names(0b101001), "1, 4 or 6");
    }

    #[test]
    fn a_thruster_within_two_standard_errors_of_zero_is_dead() {
        // Below dead_below: dead, whatever the statistic.
        assert!(is_dead(0.05, -0.95, 1e6, 0.1));
        // 0.16 left of a change of 0.84 at S = 64: standard error 0.105, within 2 of 0.
        assert!(is_dead(0.16, -0.84, 64.0, 0.1));
        // The same estimate at S = 400 (standard error 0.042): a working thruster.
        assert!(!is_dead(0.16, -0.84, 400.0, 0.1));
        // A 75 % loss estimated at 0.25 on S = 100 (standard error 0.075): not dead.
        assert!(!is_dead(0.25, -0.75, 100.0, 0.1));
    }
}
