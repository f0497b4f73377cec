//! Controller configuration: `config/controllers.toml` entries, validated once into a
//! [`ControllerSpec`] the control core accepts. Every tunable of an entry is declared
//! once in [`tunables`], with its range.

pub mod tunables;

use serde::Deserialize;

use model::{Error, Problems, Vector4};

use super::dsc::Filter;
use super::eso::Bandwidth;
use super::fuzzy::FuzzyScheduler;
use super::smc::Adaptation;

/// Observer section.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObserverConfig {
    /// Fixed-bandwidth linear ESO (FxLESO / FxHESO / the ESO of DSC+ESO).
    Leso {
        /// Bandwidth w (rad/s).
        bandwidth: f64,
        /// Also estimate the disturbance's rate (a fourth state; `eso.rs`).
        #[serde(default)]
        rate: bool,
        /// The observer's input is the thrusters' lagged thrust (`lag.rs`), not the
        /// wrench the allocation achieved.
        #[serde(default)]
        lag: bool,
    },
    /// Fuzzy adaptive ESO.
    Faeso {
        /// Range of `|e_bar_y|` (m, rad): the paper's [e_ymin, e_ymax].
        error: [f64; 2],
        /// Range of the bandwidth (rad/s): [w_min, w_max].
        bandwidth: [f64; 2],
        /// Time constant zeta of the innovation filter, eq (13) (s).
        zeta: f64,
        /// Also estimate the disturbance's rate (a fourth state; `eso.rs`).
        #[serde(default)]
        rate: bool,
        /// The observer's input is the thrusters' lagged thrust (`lag.rs`), not the
        /// wrench the allocation achieved.
        #[serde(default)]
        lag: bool,
    },
    /// ESO whose bandwidth follows the measured noise (`noise_level.rs`).
    Noise {
        /// Range of the bandwidth (rad/s): [w_min, w_max].
        bandwidth: [f64; 2],
        /// The share of the frame's capability on an axis the disturbance estimate's
        /// noise may take (`noise_level.rs`).
        share: f64,
        /// Time constant of the noise estimate (s).
        time: f64,
        /// Also estimate the disturbance's rate (a fourth state; `eso.rs`).
        #[serde(default)]
        rate: bool,
        /// The observer's input is the thrusters' lagged thrust (`lag.rs`), not the
        /// wrench the allocation achieved.
        #[serde(default)]
        lag: bool,
    },
}

impl ObserverConfig {
    /// Whether the observer's input models the thrusters' lag.
    pub fn lag(&self) -> bool {
        match *self {
            ObserverConfig::Leso { lag, .. }
            | ObserverConfig::Faeso { lag, .. }
            | ObserverConfig::Noise { lag, .. } => lag,
        }
    }
}

/// Which position the dynamic surface law's first surface is taken on.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Feedback {
    /// The measurement `y`, as the paper's eq (19).
    #[default]
    Measurement,
    /// The observer's position `x1_hat`: the measurement through the observer, whose
    /// noise is the observer's bandwidth's share of it.
    Estimate,
}

/// Filter section of the DSC law.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FilterConfig {
    /// Fixed filter bandwidth rho (1/s).
    Fixed {
        /// rho.
        rho: f64,
    },
    /// Fuzzy rho (FADSC).
    Fuzzy {
        /// Range of `|e_sigma|` (m/s, rad/s).
        error: [f64; 2],
        /// Range of rho (1/s).
        rho: [f64; 2],
    },
}

/// Control-law section.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LawConfig {
    /// Dynamic surface control, eq (19)-(24).
    Dsc {
        /// k1 per channel (1/s).
        k1: [f64; 4],
        /// k2 per channel (1/s).
        k2: [f64; 4],
        /// The filter of eq (21).
        filter: FilterConfig,
        /// The position the first surface is taken on (the measurement by default).
        #[serde(default)]
        position: Feedback,
    },
    /// PD, eq (35).
    Pd {
        /// Kp per channel.
        kp: [f64; 4],
        /// Kd per channel.
        kd: [f64; 4],
    },
    /// Super-twisting SMC, eq (36).
    Stsmc {
        /// K1.
        k1: [f64; 4],
        /// K2.
        k2: [f64; 4],
        /// K3.
        k3: [f64; 4],
    },
    /// Adaptive super-twisting SMC, eq (37)-(38).
    Astsmc {
        /// K1.
        k1: [f64; 4],
        /// omega.
        omega: f64,
        /// The paper's zeta (Shtessel's gamma1).
        gamma: f64,
        /// mu.
        mu: f64,
        /// epsilon.
        epsilon: f64,
        /// beta.
        beta: f64,
        /// k_m.
        k_min: f64,
        /// k2(0).
        k2_initial: f64,
        /// eta (not given by the paper; see `smc.rs`).
        eta: f64,
    },
}

/// One `[[controller]]` entry.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    /// Scheme name as in the paper, e.g. `FADSC+FAESO`.
    pub name: String,
    /// Observer.
    pub observer: ObserverConfig,
    /// Control law.
    pub law: LawConfig,
}

/// `config/controllers.toml`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllersFile {
    /// The controller schemes.
    pub controller: Vec<ControllerConfig>,
}

/// A validated law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LawSpec {
    /// DSC / FADSC.
    Dsc {
        /// k1.
        k1: Vector4,
        /// k2.
        k2: Vector4,
        /// Filter policy.
        filter: Filter,
        /// The position the first surface is taken on.
        feedback: Feedback,
    },
    /// PD.
    Pd {
        /// Kp.
        kp: Vector4,
        /// Kd.
        kd: Vector4,
    },
    /// STSMC (`adapt = None`) or ASTSMC.
    SuperTwisting {
        /// K1.
        k1: Vector4,
        /// K2 (initial for ASTSMC).
        k2: Vector4,
        /// K3 (ignored by ASTSMC, which derives it).
        k3: Vector4,
        /// Adaptation law.
        adapt: Option<Adaptation>,
    },
}

/// A validated controller scheme.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    /// Name.
    pub name: String,
    /// Observer bandwidth policy.
    pub observer: Bandwidth,
    /// The observer also estimates the disturbance's rate (a fourth state).
    pub observer_rate: bool,
    /// The observer's input is the thrusters' lagged thrust ([`crate::lag`]) rather
    /// than the wrench the allocation achieved.
    pub observer_lag: bool,
    /// Law.
    pub law: LawSpec,
}

fn scheduler(p: &mut Problems, field: &str, input: [f64; 2], output: [f64; 2]) -> FuzzyScheduler {
    match FuzzyScheduler::new(input, output, field) {
        Ok(s) => s,
        Err(Error::Invalid(inner)) => {
            p.list.extend(inner.list);
            FuzzyScheduler::new([0.0, 1.0], [0.0, 1.0], field).expect("valid")
        }
        Err(e) => unreachable!("{e}"),
    }
}

impl ControllerConfig {
    /// Checks every tunable against its declared range ([`Self::tunables`]) and every
    /// fuzzy range for min < max.
    pub fn validate(&self) -> Result<ControllerSpec, Error> {
        let mut p = Problems::new();
        for t in self.tunables() {
            for field in t.fields() {
                let v = self.value(&field).expect("a declared tunable has a value");
                t.check(&mut p, field, v);
            }
        }
        let (observer, observer_rate) = match self.observer {
            ObserverConfig::Leso {
                bandwidth, rate, ..
            } => (Bandwidth::Fixed(bandwidth), rate),
            ObserverConfig::Faeso {
                error,
                bandwidth,
                zeta,
                rate,
                ..
            } => (
                Bandwidth::Fuzzy {
                    scheduler: scheduler(&mut p, "observer", error, bandwidth),
                    zeta,
                },
                rate,
            ),
            ObserverConfig::Noise {
                bandwidth,
                share,
                time,
                rate,
                ..
            } => {
                if bandwidth[0] >= bandwidth[1] {
                    p.push(
                        "observer.bandwidth",
                        format!("w_min {} is not below w_max {}", bandwidth[0], bandwidth[1]),
                    );
                }
                (
                    Bandwidth::Noise {
                        range: bandwidth,
                        share,
                        time,
                    },
                    rate,
                )
            }
        };
        let law = match self.law {
            LawConfig::Dsc {
                k1,
                k2,
                filter,
                position,
            } => LawSpec::Dsc {
                feedback: position,
                k1: k1.into(),
                k2: k2.into(),
                filter: match filter {
                    FilterConfig::Fixed { rho } => Filter::Fixed(rho),
                    FilterConfig::Fuzzy { error, rho } => {
                        Filter::Fuzzy(scheduler(&mut p, "law.filter", error, rho))
                    }
                },
            },
            LawConfig::Pd { kp, kd } => LawSpec::Pd {
                kp: kp.into(),
                kd: kd.into(),
            },
            LawConfig::Stsmc { k1, k2, k3 } => LawSpec::SuperTwisting {
                k1: k1.into(),
                k2: k2.into(),
                k3: k3.into(),
                adapt: None,
            },
            LawConfig::Astsmc {
                k1,
                omega,
                gamma,
                mu,
                epsilon,
                beta,
                k_min,
                k2_initial,
                eta,
            } => LawSpec::SuperTwisting {
                k1: k1.into(),
                k2: Vector4::repeat(k2_initial),
                k3: Vector4::zeros(),
                adapt: Some(Adaptation {
                    omega,
                    gamma,
                    mu,
                    epsilon,
                    beta,
                    k_min,
                    eta,
                }),
            },
        };
        p.finish(ControllerSpec {
            name: self.name.clone(),
            observer,
            observer_rate,
            observer_lag: self.observer.lag(),
            law,
        })
    }
}

impl ControllersFile {
    /// Validates every entry and checks that names are unique.
    pub fn validate(&self) -> Result<Vec<ControllerSpec>, Error> {
        let mut p = Problems::new();
        let mut out = Vec::new();
        for (i, c) in self.controller.iter().enumerate() {
            if self.controller[..i].iter().any(|o| o.name == c.name) {
                p.push(
                    format!("controller[{i}].name"),
                    format!("{} is used twice", c.name),
                );
            }
            match c.validate() {
                Ok(s) => out.push(s),
                Err(Error::Invalid(inner)) => p.absorb(&format!("controller[{i}]"), inner),
                Err(e) => return Err(e),
            }
        }
        p.finish(out)
    }
}
