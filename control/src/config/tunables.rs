//! The tunables of a `[[controller]]` entry, declared once per observer and law kind,
//! and where each value lives in the entry ([`ControllerConfig::value`]).
//!
//! Fields are keys of the entry (`law.k1`, `observer.zeta`); parameter ids are given
//! after the scheme's prefix (the daemon's `FADSC_K1_X` is `K1` of [`DSC`]). Ranges:
//! * observer bandwidths 0.01..1000 rad/s: from a 100 s time constant to one sample per
//!   time constant at 1 kHz (`w h = 1`); faster, the discrete observer (poles
//!   `exp(-w h)`) nears a deadbeat one that passes the measurement noise through. The
//!   paper uses 5..25, on any frame: the bandwidth sets how fast the estimate follows,
//!   not how much thrust there is;
//! * gains: positive where the law needs it (DSC), up to what a 1 kHz loop can still
//!   follow (`k h` at most 1 for the inner DSC loop); the same ranges serve a T200-class
//!   vehicle and the paper's 10 kN frame, since the laws command accelerations (PD, a
//!   force: up to 1 MN/m).

use model::config::Tunable;

use super::{ControllerConfig, FilterConfig, LawConfig, ObserverConfig};

/// An observer bandwidth (rad/s) in the observers' range (module header).
const fn bandwidth(field: &'static str, param: &'static str, description: &'static str) -> Tunable {
    Tunable::float(field, param, 0.01, 1000.0, "rad/s", description)
}

/// `observer = { kind = "leso" }`.
pub const LESO: [Tunable; 1] = [bandwidth(
    "observer.bandwidth",
    "ESO_W",
    "bandwidth of the fixed-bandwidth ESO",
)];

/// `observer = { kind = "faeso" }`; the daemon's `FAESO_*`, shared by every scheme
/// with a FAESO.
pub const FAESO: [Tunable; 5] = [
    Tunable::float(
        "observer.error[0]",
        "EY_MIN",
        0.0,
        1.0,
        "m or rad",
        "filtered innovation |e_bar_y| below which the bandwidth is w_min",
    ),
    Tunable::float(
        "observer.error[1]",
        "EY_MAX",
        0.0,
        1.0,
        "m or rad",
        "filtered innovation |e_bar_y| above which the bandwidth is w_max",
    ),
    bandwidth("observer.bandwidth[0]", "W_MIN", "FAESO bandwidth w_min"),
    bandwidth("observer.bandwidth[1]", "W_MAX", "FAESO bandwidth w_max"),
    Tunable::float(
        "observer.zeta",
        "ZETA",
        1e-3,
        100.0,
        "s",
        "time constant zeta of the innovation filter, eq (13)",
    ),
];

/// `observer = { kind = "noise" }`: the noise-scheduled ESO (`noise_level.rs`).
pub const NOISE_ESO: [Tunable; 4] = [
    bandwidth(
        "observer.bandwidth[0]",
        "W_MIN",
        "lowest bandwidth of the noise-scheduled ESO",
    ),
    bandwidth(
        "observer.bandwidth[1]",
        "W_MAX",
        "highest bandwidth of the noise-scheduled ESO",
    ),
    Tunable::float(
        "observer.share",
        "SHARE",
        1e-4,
        1.0,
        "1",
        "share of the frame's thrust on an axis the disturbance estimate's noise may take",
    ),
    Tunable::float(
        "observer.time",
        "NOISE_TIME",
        1e-2,
        100.0,
        "s",
        "time constant of the online noise estimate",
    ),
];

/// `law = { kind = "dsc" }`, with the tunables of its filter: [`FIXED_FILTER`] or
/// [`FUZZY_FILTER`].
pub const DSC: [Tunable; 2] = [
    Tunable::float(
        "law.k1",
        "K1",
        1e-6,
        100.0,
        "1/s",
        "DSC gain k1 on the position error, eq (19)",
    )
    .channels(),
    Tunable::float(
        "law.k2",
        "K2",
        1e-6,
        1000.0,
        "1/s",
        "DSC gain k2 on the surface error, eq (24)",
    )
    .channels(),
];

/// `filter = { kind = "fixed" }` of a DSC law.
pub const FIXED_FILTER: [Tunable; 1] = [Tunable::float(
    "law.filter.rho",
    "RHO",
    0.01,
    1e4,
    "1/s",
    "bandwidth rho of the DSC filter, eq (21)",
)];

/// `filter = { kind = "fuzzy" }` of a DSC law (FADSC).
pub const FUZZY_FILTER: [Tunable; 4] = [
    Tunable::float(
        "law.filter.error[0]",
        "ES_MIN",
        0.0,
        10.0,
        "m/s or rad/s",
        "|e_sigma| below which rho is rho_min",
    ),
    Tunable::float(
        "law.filter.error[1]",
        "ES_MAX",
        0.0,
        10.0,
        "m/s or rad/s",
        "|e_sigma| above which rho is rho_max",
    ),
    Tunable::float(
        "law.filter.rho[0]",
        "RHO_MIN",
        0.01,
        1e4,
        "1/s",
        "fuzzy DSC filter bandwidth rho_min",
    ),
    Tunable::float(
        "law.filter.rho[1]",
        "RHO_MAX",
        0.01,
        1e4,
        "1/s",
        "fuzzy DSC filter bandwidth rho_max",
    ),
];

/// `law = { kind = "pd" }`.
pub const PD: [Tunable; 2] = [
    Tunable::float(
        "law.kp",
        "KP",
        0.0,
        1e6,
        "N/m or N m/rad",
        "PD proportional gain, eq (35)",
    )
    .channels(),
    Tunable::float(
        "law.kd",
        "KD",
        0.0,
        1e6,
        "N s/m or N m s/rad",
        "PD derivative gain, eq (35)",
    )
    .channels(),
];

/// `law = { kind = "stsmc" }` (psi: rad for m).
pub const STSMC: [Tunable; 3] = [
    Tunable::float(
        "law.k1",
        "K1",
        0.0,
        1000.0,
        "1/s",
        "STSMC surface gain K1, eq (36)",
    )
    .channels(),
    Tunable::float(
        "law.k2",
        "K2",
        0.0,
        1000.0,
        "m^(1/2)/s^(3/2)",
        "STSMC gain K2 on |s|^(1/2) sgn(s), eq (36)",
    )
    .channels(),
    Tunable::float(
        "law.k3",
        "K3",
        0.0,
        1000.0,
        "m/s^3",
        "STSMC gain K3 on the integral of sgn(s), eq (36)",
    )
    .channels(),
];

/// `law = { kind = "astsmc" }` (k2 in m^(1/2)/s^(3/2), psi: rad for m).
pub const ASTSMC: [Tunable; 9] = [
    Tunable::float(
        "law.k1",
        "K1",
        0.0,
        1000.0,
        "1/s",
        "ASTSMC surface gain K1, eq (37)",
    )
    .channels(),
    Tunable::float(
        "law.omega",
        "OMEGA",
        1e-6,
        1000.0,
        "",
        "rate scale omega of k2 (k2 per s), eq (38)",
    ),
    Tunable::float(
        "law.gamma",
        "GAMMA",
        1e-6,
        1000.0,
        "",
        "gamma (the paper's zeta), eq (38)",
    ),
    Tunable::float(
        "law.mu",
        "MU",
        1e-6,
        1000.0,
        "m/s",
        "boundary-layer width mu on |s|, eq (38)",
    ),
    Tunable::float(
        "law.epsilon",
        "EPS",
        1e-6,
        1000.0,
        "",
        "epsilon of k3 = 2 epsilon k2 + beta + 4 epsilon^2",
    ),
    Tunable::float(
        "law.beta",
        "BETA",
        1e-6,
        1000.0,
        "",
        "beta of k3 = 2 epsilon k2 + beta + 4 epsilon^2",
    ),
    Tunable::float(
        "law.k_min",
        "KMIN",
        1e-6,
        1000.0,
        "",
        "floor k_m of k2, eq (38)",
    ),
    Tunable::float(
        "law.k2_initial",
        "K2_INIT",
        0.0,
        1000.0,
        "",
        "k2(0); below k_m it rises at eta",
    ),
    Tunable::float(
        "law.eta",
        "ETA",
        1e-6,
        1000.0,
        "",
        "rate eta of k2 at its floor (k2 per s)",
    ),
];

/// `"law.k1[2]"` as `("law.k1", Some(2))`.
fn element(field: &str) -> (&str, Option<usize>) {
    match field.strip_suffix(']').and_then(|f| f.split_once('[')) {
        Some((key, i)) => (key, i.parse().ok()),
        None => (field, None),
    }
}

fn one(v: &mut f64, i: Option<usize>) -> Option<&mut f64> {
    i.is_none().then_some(v)
}

fn at<const N: usize>(a: &mut [f64; N], i: Option<usize>) -> Option<&mut f64> {
    a.get_mut(i?)
}

impl ObserverConfig {
    /// The tunables of this kind.
    pub fn tunables(&self) -> &'static [Tunable] {
        match self {
            ObserverConfig::Leso { .. } => &LESO,
            ObserverConfig::Faeso { .. } => &FAESO,
            ObserverConfig::Noise { .. } => &NOISE_ESO,
        }
    }

    fn slot(&mut self, key: &str, i: Option<usize>) -> Option<&mut f64> {
        match (self, key) {
            (ObserverConfig::Leso { bandwidth, .. }, "bandwidth") => one(bandwidth, i),
            (ObserverConfig::Faeso { error, .. }, "error") => at(error, i),
            (ObserverConfig::Faeso { bandwidth, .. }, "bandwidth") => at(bandwidth, i),
            (ObserverConfig::Faeso { zeta, .. }, "zeta") => one(zeta, i),
            (ObserverConfig::Noise { bandwidth, .. }, "bandwidth") => at(bandwidth, i),
            (ObserverConfig::Noise { share, .. }, "share") => one(share, i),
            (ObserverConfig::Noise { time, .. }, "time") => one(time, i),
            _ => None,
        }
    }
}

impl LawConfig {
    /// The tunables of this kind (a DSC law's followed by its filter's).
    pub fn tunables(&self) -> Vec<&'static Tunable> {
        let own: &[Tunable] = match self {
            LawConfig::Dsc { .. } => &DSC,
            LawConfig::Pd { .. } => &PD,
            LawConfig::Stsmc { .. } => &STSMC,
            LawConfig::Astsmc { .. } => &ASTSMC,
        };
        let filter: &[Tunable] = match self {
            LawConfig::Dsc {
                filter: FilterConfig::Fixed { .. },
                ..
            } => &FIXED_FILTER,
            LawConfig::Dsc {
                filter: FilterConfig::Fuzzy { .. },
                ..
            } => &FUZZY_FILTER,
            _ => &[],
        };
        own.iter().chain(filter).collect()
    }

    fn slot(&mut self, key: &str, i: Option<usize>) -> Option<&mut f64> {
        use FilterConfig as F;
        use LawConfig as L;
        match (self, key) {
            (L::Dsc { k1, .. } | L::Stsmc { k1, .. } | L::Astsmc { k1, .. }, "k1") => at(k1, i),
            (L::Dsc { k2, .. } | L::Stsmc { k2, .. }, "k2") => at(k2, i),
            (L::Stsmc { k3, .. }, "k3") => at(k3, i),
            (L::Pd { kp, .. }, "kp") => at(kp, i),
            (L::Pd { kd, .. }, "kd") => at(kd, i),
            (
                L::Dsc {
                    filter: F::Fixed { rho },
                    ..
                },
                "filter.rho",
            ) => one(rho, i),
            (
                L::Dsc {
                    filter: F::Fuzzy { error, .. },
                    ..
                },
                "filter.error",
            ) => at(error, i),
            (
                L::Dsc {
                    filter: F::Fuzzy { rho, .. },
                    ..
                },
                "filter.rho",
            ) => at(rho, i),
            (L::Astsmc { omega, .. }, "omega") => one(omega, i),
            (L::Astsmc { gamma, .. }, "gamma") => one(gamma, i),
            (L::Astsmc { mu, .. }, "mu") => one(mu, i),
            (L::Astsmc { epsilon, .. }, "epsilon") => one(epsilon, i),
            (L::Astsmc { beta, .. }, "beta") => one(beta, i),
            (L::Astsmc { k_min, .. }, "k_min") => one(k_min, i),
            (L::Astsmc { k2_initial, .. }, "k2_initial") => one(k2_initial, i),
            (L::Astsmc { eta, .. }, "eta") => one(eta, i),
            _ => None,
        }
    }
}

impl ControllerConfig {
    /// The tunables of this entry: its observer's, then its law's.
    pub fn tunables(&self) -> Vec<&'static Tunable> {
        let mut out: Vec<_> = self.observer.tunables().iter().collect();
        out.extend(self.law.tunables());
        out
    }

    /// The value at `field`, a key of this entry as in [`Tunable::fields`] (`law.k1[2]`);
    /// `None` when this entry has no such key.
    pub fn value(&self, field: &str) -> Option<f64> {
        let (mut observer, mut law) = (self.observer, self.law);
        Self::slot(&mut observer, &mut law, field).map(|v| *v)
    }

    /// Sets the value at `field` (see [`Self::value`]); false when there is no such key.
    /// Ranges are checked by [`Self::validate`].
    pub fn set_value(&mut self, field: &str, value: f64) -> bool {
        match Self::slot(&mut self.observer, &mut self.law, field) {
            Some(v) => {
                *v = value;
                true
            }
            None => false,
        }
    }

    fn slot<'a>(
        observer: &'a mut ObserverConfig,
        law: &'a mut LawConfig,
        field: &str,
    ) -> Option<&'a mut f64> {
        let (key, i) = element(field);
        match key.split_once('.') {
            Some(("observer", key)) => observer.slot(key, i),
            Some(("law", key)) => law.slot(key, i),
            _ => None,
        }
    }
}
