//! What the detector declares, and how thrusters are named to a person.

/// What the detector concluded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Effectiveness reduced.
    Fault,
    /// Effectiveness below `dead_below`: switched off.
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

#[cfg(test)]
mod tests {
    #[test]
    fn thrusters_are_named_from_one() {
        assert_eq!(super::names(0b000100), "3");
        assert_eq!(super::names(0b110000), "5 or 6");
        assert_eq!(super::names(0b101001), "1, 4 or 6");
    }
}
