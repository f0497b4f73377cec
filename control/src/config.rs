//! Controller configuration: `config/controllers.toml` entries, validated once into a
//! [`ControllerSpec`] the control core accepts.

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
    },
    /// Fuzzy adaptive ESO.
    Faeso {
        /// Range of `|e_bar_y|` (m, rad): the paper's [e_ymin, e_ymax].
        error: [f64; 2],
        /// Range of the bandwidth (rad/s): [w_min, w_max].
        bandwidth: [f64; 2],
        /// Time constant zeta of the innovation filter, eq (13) (s).
        zeta: f64,
    },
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
    /// Law.
    pub law: LawSpec,
}

fn gains(p: &mut Problems, field: &str, g: [f64; 4], lo: f64, hi: f64) -> Vector4 {
    for (i, v) in g.iter().enumerate() {
        p.range(format!("{field}[{i}]"), *v, lo, hi);
    }
    Vector4::from(g)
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
    /// Checks every gain and range.
    pub fn validate(&self) -> Result<ControllerSpec, Error> {
        let mut p = Problems::new();
        let observer = match self.observer {
            ObserverConfig::Leso { bandwidth } => {
                p.range("observer.bandwidth", bandwidth, 1e-3, 1e4);
                Bandwidth::Fixed(bandwidth)
            }
            ObserverConfig::Faeso {
                error,
                bandwidth,
                zeta,
            } => {
                p.range("observer.error[0]", error[0], 0.0, 1e3);
                p.range("observer.bandwidth[0]", bandwidth[0], 1e-3, 1e4);
                p.range("observer.bandwidth[1]", bandwidth[1], 1e-3, 1e4);
                p.range("observer.zeta", zeta, 1e-6, 1e4);
                Bandwidth::Fuzzy {
                    scheduler: scheduler(&mut p, "observer", error, bandwidth),
                    zeta,
                }
            }
        };
        let law = match self.law {
            LawConfig::Dsc { k1, k2, filter } => {
                let k1 = gains(&mut p, "law.k1", k1, 1e-6, 1e4);
                let k2 = gains(&mut p, "law.k2", k2, 1e-6, 1e4);
                let filter = match filter {
                    FilterConfig::Fixed { rho } => {
                        p.range("law.filter.rho", rho, 1e-3, 1e5);
                        Filter::Fixed(rho)
                    }
                    FilterConfig::Fuzzy { error, rho } => {
                        p.range("law.filter.error[0]", error[0], 0.0, 1e3);
                        p.range("law.filter.rho[0]", rho[0], 1e-3, 1e5);
                        p.range("law.filter.rho[1]", rho[1], 1e-3, 1e5);
                        Filter::Fuzzy(scheduler(&mut p, "law.filter", error, rho))
                    }
                };
                LawSpec::Dsc { k1, k2, filter }
            }
            LawConfig::Pd { kp, kd } => LawSpec::Pd {
                kp: gains(&mut p, "law.kp", kp, 0.0, 1e7),
                kd: gains(&mut p, "law.kd", kd, 0.0, 1e7),
            },
            LawConfig::Stsmc { k1, k2, k3 } => LawSpec::SuperTwisting {
                k1: gains(&mut p, "law.k1", k1, 0.0, 1e4),
                k2: gains(&mut p, "law.k2", k2, 0.0, 1e4),
                k3: gains(&mut p, "law.k3", k3, 0.0, 1e4),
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
            } => {
                let k1 = gains(&mut p, "law.k1", k1, 0.0, 1e4);
                for (f, v) in [
                    ("law.omega", omega),
                    ("law.gamma", gamma),
                    ("law.mu", mu),
                    ("law.epsilon", epsilon),
                    ("law.beta", beta),
                    ("law.k_min", k_min),
                    ("law.eta", eta),
                ] {
                    p.range(f, v, 1e-9, 1e4);
                }
                p.range("law.k2_initial", k2_initial, 0.0, 1e4);
                LawSpec::SuperTwisting {
                    k1,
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
                }
            }
        };
        p.finish(ControllerSpec {
            name: self.name.clone(),
            observer,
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
