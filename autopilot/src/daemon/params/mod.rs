//! Parameters: every gain, fuzzy range, limit and failsafe setting under a 16-character
//! id, range-checked, read and written over the MAVLink parameter protocol.
//!
//! [`Settings`] is the single source of truth; a parameter is a typed view of one of its
//! fields. A set is validated as a whole (the controller scheme it touches must still
//! validate, e.g. a fuzzy range keeps min < max) before it is committed.

mod bindings;
mod settings;

use bindings::{read, scheme_index, write};
pub use settings::{FdiSettings, Settings};

/// The schemes the daemon can fly, by CTRL_SCHEME value.
pub const SCHEMES: [&str; 5] = ["FADSC+FAESO", "DSC+ESO", "STSMC", "ASTSMC", "PD"];

/// MAVLink parameter types used here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamType {
    /// MAV_PARAM_TYPE_REAL32.
    Real32,
    /// MAV_PARAM_TYPE_INT32 (values carried as floats, C-cast: PARAM_FLOAT capability).
    Int32,
}

/// One field of a control law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Law {
    K1(usize),
    K2(usize),
    K3(usize),
    Kp(usize),
    Kd(usize),
    FilterRho,
    FilterErr(usize),
    FilterRhoRange(usize),
    Omega,
    Gamma,
    Mu,
    Epsilon,
    Beta,
    KMin,
    K2Init,
    Eta,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Faeso {
    Err(usize),
    W(usize),
    Zeta,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Binding {
    Scheme,
    /// FAESO setting, applied to every scheme that uses a FAESO.
    Faeso(Faeso),
    /// Bandwidth of a scheme's fixed-bandwidth ESO.
    Leso(&'static str),
    Law(&'static str, Law),
    RefBw,
    RefSpeedXy,
    RefSpeedZ,
    RefAccXy,
    RefAccZ,
    RefJerk,
    RefYawRate,
    RefYawAcc,
    SpTimeout,
    ManGain,
    ManTimeout,
    FsPlant,
    FsGcsEnable,
    FsGcsTimeout,
    FsGcsAction,
    ArmConv,
    ArmInnov,
    CtrlRate,
    WpSpeed,
    WpRadius,
    MaxDepth,
    MaxDistance,
    DepthMax,
    FdEnable,
    FdRealloc,
    FdThresh,
    FdReset,
    FdProbe,
    /// Tunable `i` of `control::gate::TUNABLES`.
    Nav(usize),
}

/// A parameter definition.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDef {
    /// Id (at most 16 characters).
    pub id: String,
    /// Type.
    pub kind: ParamType,
    /// Smallest value allowed.
    pub min: f64,
    /// Largest value allowed.
    pub max: f64,
    pub(super) binding: Binding,
}

/// Why a PARAM_SET was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// No parameter of that id.
    #[error("unknown parameter {0}")]
    Unknown(String),
    /// NaN, infinite, or outside the range.
    #[error("{id}: {value} out of range [{min}, {max}]")]
    Range {
        /// Id.
        id: String,
        /// Refused value.
        value: f64,
        /// Range.
        min: f64,
        /// Range.
        max: f64,
    },
    /// An INT32 parameter given a fraction.
    #[error("{id}: {value} is not a whole number")]
    NotInteger {
        /// Id.
        id: String,
        /// Refused value.
        value: f64,
    },
    /// The value is in range but makes the configuration invalid.
    #[error("{id}: {reason}")]
    Invalid {
        /// Id.
        id: String,
        /// Why.
        reason: String,
    },
    /// Changing the controller scheme while armed.
    #[error("{0}: disarm first")]
    Armed(String),
}

const CH: [&str; 4] = ["X", "Y", "Z", "PSI"];

/// The parameter table.
#[derive(Debug, Clone)]
pub struct Params {
    defs: Vec<ParamDef>,
}

impl Params {
    /// The table for these settings (only the schemes present get parameters).
    pub fn new(s: &Settings) -> Self {
        let mut defs = Vec::new();
        let mut add = |id: String, kind, min, max, binding| {
            debug_assert!(id.len() <= 16, "{id}");
            defs.push(ParamDef {
                id,
                kind,
                min,
                max,
                binding,
            });
        };
        use Binding as B;
        use ParamType::{Int32, Real32};
        add(
            "CTRL_SCHEME".into(),
            Int32,
            0.0,
            (SCHEMES.len() - 1) as f64,
            B::Scheme,
        );
        add("CTRL_RATE_HZ".into(), Real32, 1.0, 2000.0, B::CtrlRate);
        add(
            "FAESO_EY_MIN".into(),
            Real32,
            0.0,
            1.0,
            B::Faeso(Faeso::Err(0)),
        );
        add(
            "FAESO_EY_MAX".into(),
            Real32,
            0.0,
            1.0,
            B::Faeso(Faeso::Err(1)),
        );
        add(
            "FAESO_W_MIN".into(),
            Real32,
            0.01,
            1000.0,
            B::Faeso(Faeso::W(0)),
        );
        add(
            "FAESO_W_MAX".into(),
            Real32,
            0.01,
            1000.0,
            B::Faeso(Faeso::W(1)),
        );
        add(
            "FAESO_ZETA".into(),
            Real32,
            1e-3,
            100.0,
            B::Faeso(Faeso::Zeta),
        );
        let per_channel = |add: &mut dyn FnMut(String, ParamType, f64, f64, Binding),
                           prefix: &str,
                           scheme: &'static str,
                           name: &str,
                           f: fn(usize) -> Law,
                           max: f64| {
            for (i, c) in CH.iter().enumerate() {
                add(
                    format!("{prefix}_{name}_{c}"),
                    Real32,
                    0.0,
                    max,
                    B::Law(scheme, f(i)),
                );
            }
        };
        if s.scheme(SCHEMES[0]).is_some() {
            let sc = SCHEMES[0];
            per_channel(&mut add, "FADSC", sc, "K1", Law::K1, 100.0);
            per_channel(&mut add, "FADSC", sc, "K2", Law::K2, 1000.0);
            add(
                "FADSC_ES_MIN".into(),
                Real32,
                0.0,
                10.0,
                B::Law(sc, Law::FilterErr(0)),
            );
            add(
                "FADSC_ES_MAX".into(),
                Real32,
                0.0,
                10.0,
                B::Law(sc, Law::FilterErr(1)),
            );
            add(
                "FADSC_RHO_MIN".into(),
                Real32,
                0.01,
                10000.0,
                B::Law(sc, Law::FilterRhoRange(0)),
            );
            add(
                "FADSC_RHO_MAX".into(),
                Real32,
                0.01,
                10000.0,
                B::Law(sc, Law::FilterRhoRange(1)),
            );
        }
        if s.scheme(SCHEMES[1]).is_some() {
            let sc = SCHEMES[1];
            per_channel(&mut add, "DSC", sc, "K1", Law::K1, 100.0);
            per_channel(&mut add, "DSC", sc, "K2", Law::K2, 1000.0);
            add(
                "DSC_RHO".into(),
                Real32,
                0.01,
                10000.0,
                B::Law(sc, Law::FilterRho),
            );
            add("DSC_ESO_W".into(), Real32, 0.01, 1000.0, B::Leso(sc));
        }
        if s.scheme(SCHEMES[2]).is_some() {
            let sc = SCHEMES[2];
            per_channel(&mut add, "STSMC", sc, "K1", Law::K1, 1000.0);
            per_channel(&mut add, "STSMC", sc, "K2", Law::K2, 1000.0);
            per_channel(&mut add, "STSMC", sc, "K3", Law::K3, 1000.0);
        }
        if s.scheme(SCHEMES[3]).is_some() {
            let sc = SCHEMES[3];
            per_channel(&mut add, "ASTSMC", sc, "K1", Law::K1, 1000.0);
            for (id, law) in [
                ("ASTSMC_OMEGA", Law::Omega),
                ("ASTSMC_GAMMA", Law::Gamma),
                ("ASTSMC_MU", Law::Mu),
                ("ASTSMC_EPS", Law::Epsilon),
                ("ASTSMC_BETA", Law::Beta),
                ("ASTSMC_KMIN", Law::KMin),
                ("ASTSMC_K2_INIT", Law::K2Init),
                ("ASTSMC_ETA", Law::Eta),
            ] {
                add(id.into(), Real32, 1e-6, 1000.0, B::Law(sc, law));
            }
        }
        if s.scheme(SCHEMES[4]).is_some() {
            let sc = SCHEMES[4];
            per_channel(&mut add, "PD", sc, "KP", Law::Kp, 1e6);
            per_channel(&mut add, "PD", sc, "KD", Law::Kd, 1e6);
        }
        // Speeds stop at the vehicle's top speeds (`daemon::limits`).
        let v = &s.limits;
        for (id, min, max, b) in [
            ("REF_BW", 0.01, 100.0, B::RefBw),
            ("REF_VEL_XY", 1e-3, v.top_speed_xy.min(100.0), B::RefSpeedXy),
            ("REF_VEL_Z", 1e-3, v.top_speed_z.min(100.0), B::RefSpeedZ),
            ("REF_ACC_XY", 1e-3, 100.0, B::RefAccXy),
            ("REF_ACC_Z", 1e-3, 100.0, B::RefAccZ),
            ("REF_JERK", 1e-3, 1000.0, B::RefJerk),
            (
                "REF_YAW_RATE",
                1e-3,
                v.top_yaw_rate.min(100.0),
                B::RefYawRate,
            ),
            ("REF_YAW_ACC", 1e-3, 100.0, B::RefYawAcc),
            ("SP_TIMEOUT", 0.01, 600.0, B::SpTimeout),
            ("MAN_GAIN", 0.0, 1.0, B::ManGain),
            ("MAN_TIMEOUT", 0.05, 60.0, B::ManTimeout),
            ("FS_PLANT_TIMEOUT", 0.01, 60.0, B::FsPlant),
            ("FS_GCS_TIMEOUT", 0.5, 600.0, B::FsGcsTimeout),
            ("ARM_CONV_TIME", 0.0, 60.0, B::ArmConv),
            ("ARM_MAX_INNOV", 1e-6, 10.0, B::ArmInnov),
            ("WP_SPEED", 0.01, v.top_speed_xy.min(10.0), B::WpSpeed),
            ("WP_RADIUS", 0.01, 100.0, B::WpRadius),
            ("MIS_MAX_DEPTH", 0.1, 11_000.0, B::MaxDepth),
            ("MIS_MAX_DIST", 1.0, 100_000.0, B::MaxDistance),
            ("DEPTH_MAX", 0.1, 11_000.0, B::DepthMax),
            ("FD_THRESH", 0.01, 1e6, B::FdThresh),
            ("FD_PROBE", 0.0, 20.0, B::FdProbe),
        ] {
            add(id.into(), Real32, min, max, b);
        }
        for (i, t) in control::gate::TUNABLES.iter().enumerate() {
            add(t.param.into(), Real32, t.min, t.max, B::Nav(i));
        }
        add("FS_GCS_ENABLE".into(), Int32, 0.0, 1.0, B::FsGcsEnable);
        add("FS_GCS_ACTION".into(), Int32, 1.0, 3.0, B::FsGcsAction);
        add("FD_ENABLE".into(), Int32, 0.0, 1.0, B::FdEnable);
        add("FD_REALLOC".into(), Int32, 0.0, 1.0, B::FdRealloc);
        add("FD_RESET".into(), Int32, 0.0, 1.0, B::FdReset);
        Params { defs }
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.defs.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.defs.is_empty()
    }

    /// Definition by index.
    pub fn def(&self, index: usize) -> Option<&ParamDef> {
        self.defs.get(index)
    }

    /// Index of an id.
    pub fn index_of(&self, id: &str) -> Option<usize> {
        self.defs.iter().position(|d| d.id == id)
    }

    /// Value of parameter `index` in `s`.
    pub fn get(&self, s: &Settings, index: usize) -> f64 {
        read(s, self.defs[index].binding)
    }

    /// Validates `value` for `id` and applies it to `s` (unchanged on error). `armed`
    /// refuses a change of controller scheme.
    pub fn set(
        &self,
        s: &mut Settings,
        id: &str,
        value: f64,
        armed: bool,
    ) -> Result<usize, ParamError> {
        let index = self
            .index_of(id)
            .ok_or_else(|| ParamError::Unknown(id.to_string()))?;
        let d = &self.defs[index];
        if !(value.is_finite() && value >= d.min && value <= d.max) {
            return Err(ParamError::Range {
                id: d.id.clone(),
                value,
                min: d.min,
                max: d.max,
            });
        }
        if d.kind == ParamType::Int32 && value.fract() != 0.0 {
            return Err(ParamError::NotInteger {
                id: d.id.clone(),
                value,
            });
        }
        let mut next = s.clone();
        if d.binding == Binding::Scheme {
            if armed && value as usize != scheme_index(s) {
                return Err(ParamError::Armed(d.id.clone()));
            }
            match next
                .controllers
                .iter()
                .position(|c| c.name == SCHEMES[value as usize])
            {
                Some(i) => next.active = i,
                None => {
                    return Err(ParamError::Invalid {
                        id: d.id.clone(),
                        reason: format!(
                            "{} is not in the controllers file",
                            SCHEMES[value as usize]
                        ),
                    });
                }
            }
        } else {
            write(&mut next, d.binding, value);
        }
        for c in &next.controllers {
            if let Err(e) = c.validate() {
                return Err(ParamError::Invalid {
                    id: d.id.clone(),
                    reason: e.to_string(),
                });
            }
        }
        if let Some((_, reason)) = next.gate.check().into_iter().next() {
            return Err(ParamError::Invalid {
                id: d.id.clone(),
                reason,
            });
        }
        *s = next;
        Ok(index)
    }
}
