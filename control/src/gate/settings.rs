//! The gate's settings, their one declaration ([`TUNABLES`]) and the `[navigation]`
//! section of the daemon's configuration file that gives them.

use serde::Deserialize;

pub use model::config::Tunable;

/// The gate's tunables, in [`GateSettings::get`] order: the one declaration that the
/// configuration check and the parameters both read. Fields are keys of
/// `[navigation]`.
pub const TUNABLES: [Tunable; 6] = [
    Tunable::float(
        "gate_sigmas",
        "NAV_GATE_SIGMAS",
        2.0,
        1000.0,
        "",
        "gate width in mean absolute innovations",
    ),
    Tunable::float(
        "gate_position",
        "NAV_GATE_POS",
        1e-3,
        1000.0,
        "m",
        "smallest gate on x, y, z",
    ),
    Tunable::float(
        "gate_yaw",
        "NAV_GATE_YAW",
        1e-3,
        3.2,
        "rad",
        "smallest gate on yaw",
    ),
    Tunable::float(
        "max_dt",
        "NAV_MAX_DT",
        1e-3,
        10.0,
        "s",
        "largest step between two measurement stamps",
    ),
    Tunable::float(
        "persist",
        "NAV_PERSIST",
        0.01,
        60.0,
        "s",
        "agreeing refusals taken as the sensor's new truth after",
    ),
    Tunable::float(
        "timeout",
        "NAV_TIMEOUT",
        0.05,
        600.0,
        "s",
        "refusals after which navigation is lost",
    ),
];

/// The gate's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GateSettings {
    /// Gate width in multiples of the mean absolute innovation.
    pub sigmas: f64,
    /// Smallest gate on x, y, z (m).
    pub floor_position: f64,
    /// Smallest gate on yaw (rad).
    pub floor_yaw: f64,
    /// Largest plausible step between two measurements' time stamps (s).
    pub max_dt: f64,
    /// Time agreeing refusals must last before they are the sensor's new truth (s).
    pub persist: f64,
    /// Time of refusals after which navigation is lost (s).
    pub timeout: f64,
    /// Averaging time of the innovation scale (s).
    pub scale_time: f64,
}

impl Default for GateSettings {
    fn default() -> Self {
        GateSettings {
            sigmas: 10.0,
            floor_position: 0.25,
            floor_yaw: 0.25,
            max_dt: 0.5,
            persist: 0.5,
            timeout: 2.0,
            scale_time: 1.0,
        }
    }
}

impl GateSettings {
    /// Tunable `i` of [`TUNABLES`].
    pub fn get(&self, i: usize) -> f64 {
        [
            self.sigmas,
            self.floor_position,
            self.floor_yaw,
            self.max_dt,
            self.persist,
            self.timeout,
        ][i]
    }

    /// Sets tunable `i` of [`TUNABLES`] (range checks are the caller's: [`Self::check`]).
    pub fn set(&mut self, i: usize, v: f64) {
        *[
            &mut self.sigmas,
            &mut self.floor_position,
            &mut self.floor_yaw,
            &mut self.max_dt,
            &mut self.persist,
            &mut self.timeout,
        ]
        .into_iter()
        .nth(i)
        .expect("a tunable index") = v;
    }

    /// Every problem, as (field, message): a value outside its range, or a persistence
    /// time not below the timeout (agreeing refusals must be taken before navigation is
    /// declared lost).
    pub fn check(&self) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        for (i, t) in TUNABLES.iter().enumerate() {
            let v = self.get(i);
            if let Some(message) = t.refusal(v) {
                out.push((t.field, message));
            }
        }
        if self.persist >= self.timeout {
            out.push((
                "persist",
                format!(
                    "{} s must be below timeout ({} s)",
                    self.persist, self.timeout
                ),
            ));
        }
        out
    }
}

/// `[navigation]`: the measurement gate (`crate::gate`); every field is optional, its
/// default that of [`GateSettings`]. Ranges: [`TUNABLES`].
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct NavigationSection {
    /// Gate width in mean absolute innovations.
    pub gate_sigmas: f64,
    /// Smallest gate on x, y, z (m).
    pub gate_position: f64,
    /// Smallest gate on yaw (rad).
    pub gate_yaw: f64,
    /// Largest step between two measurement stamps (s).
    pub max_dt: f64,
    /// Agreeing refusals are the sensor's new truth after this long (s).
    pub persist: f64,
    /// Refusals for this long lose navigation (s).
    pub timeout: f64,
}

impl Default for NavigationSection {
    fn default() -> Self {
        let g = GateSettings::default();
        NavigationSection {
            gate_sigmas: g.sigmas,
            gate_position: g.floor_position,
            gate_yaw: g.floor_yaw,
            max_dt: g.max_dt,
            persist: g.persist,
            timeout: g.timeout,
        }
    }
}

impl NavigationSection {
    /// The gate's settings.
    pub fn gate(&self) -> GateSettings {
        GateSettings {
            sigmas: self.gate_sigmas,
            floor_position: self.gate_position,
            floor_yaw: self.gate_yaw,
            max_dt: self.max_dt,
            persist: self.persist,
            timeout: self.timeout,
            ..GateSettings::default()
        }
    }
}
