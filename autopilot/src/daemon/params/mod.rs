//! Parameters: every gain, fuzzy range, limit and failsafe setting under a 16-character
//! id, range-checked, read and written over the MAVLink parameter protocol.
//!
//! [`Settings`] is the single source of truth; a parameter is a typed view of one of its
//! fields. Every parameter comes from one declaration ([`Tunable`]: id, kind, range,
//! unit, description), the same the configuration check reads: the daemon's in
//! [`table`] with where each value lives, the controllers', the gate's and the fault
//! detector's in the control crate. A set is validated as a whole (the controller
//! scheme it touches must still validate, e.g. a fuzzy range keeps min < max) before it
//! is committed.

mod settings;
pub mod table;

use std::sync::Arc;

use control::config::ObserverConfig;
use control::config::tunables::FAESO;
use model::config::{Kind, Tunable};

pub use settings::{FdiSettings, Settings};
use table::Entry;

/// The schemes the daemon can fly, by CTRL_SCHEME value.
pub const SCHEMES: [&str; 6] = [
    "FADSC+FAESO",
    "DSC+ESO",
    "STSMC",
    "ASTSMC",
    "PD",
    "FADSC+NRESO",
];

/// Parameter id prefix of each scheme of [`SCHEMES`] (`FADSC_K1_X`); a FAESO's
/// parameters are `FAESO_*`, shared by every scheme that has one.
pub const PREFIXES: [&str; 6] = ["FADSC", "DSC", "STSMC", "ASTSMC", "PD", "NRESO"];

/// The schemes of [`SCHEMES`] from this index on have their parameters at the end of
/// the table, so that the indices ground stations cached before they were added hold.
const APPENDED_SCHEMES: usize = 5;

/// MAVLink parameter types used here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamType {
    /// MAV_PARAM_TYPE_REAL32.
    Real32,
    /// MAV_PARAM_TYPE_INT32 (values carried as floats, C-cast: PARAM_FLOAT capability).
    Int32,
}

impl ParamType {
    /// The type a tunable of this kind is carried as.
    pub fn of(kind: Kind) -> Self {
        match kind {
            Kind::Float => ParamType::Real32,
            Kind::Int | Kind::Bool | Kind::Enum(_) => ParamType::Int32,
        }
    }
}

type Get = Arc<dyn Fn(&Settings) -> f64 + Send + Sync>;
type Set = Arc<dyn Fn(&mut Settings, f64) -> Result<(), String> + Send + Sync>;

/// A parameter definition.
#[derive(Clone)]
pub struct ParamDef {
    /// Id (at most 16 characters).
    pub id: String,
    /// Type.
    pub kind: ParamType,
    /// Smallest value allowed.
    pub min: f64,
    /// Largest value allowed: the declaration's, or lower for this vehicle (a top
    /// speed).
    pub max: f64,
    /// The declaration it comes from.
    pub tunable: Tunable,
    /// Its key in the file the declaration belongs to, element included (`law.k1[0]`;
    /// empty: none); for a scheme's gain, a key of that scheme's `[[controller]]` entry.
    pub field: String,
    disarmed_only: bool,
    get: Get,
    set: Set,
}

impl std::fmt::Debug for ParamDef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParamDef")
            .field("id", &self.id)
            .field("kind", &self.kind)
            .field("min", &self.min)
            .field("max", &self.max)
            .field("field", &self.field)
            .finish_non_exhaustive()
    }
}

/// MAV_PARAM_ERROR, reduced to what the daemon reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamErrorCode {
    /// No parameter of that id or index.
    DoesNotExist,
    /// Out of range, not a number, or not whole for an integer parameter.
    ValueOutOfRange,
    /// Not settable now (e.g. while armed).
    PermissionDenied,
    /// Could not be stored (the state directory's write failed): not changed.
    ReadOnly,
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
    #[error("{id}: {shown} is not a whole number{hint}", shown = shown(*.value), hint = bytewise_hint(*.value))]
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

impl ParamError {
    /// The MAV_PARAM_ERROR a ground station is told.
    pub fn code(&self) -> ParamErrorCode {
        match self {
            ParamError::Unknown(_) => ParamErrorCode::DoesNotExist,
            ParamError::Range { .. }
            | ParamError::NotInteger { .. }
            | ParamError::Invalid { .. } => ParamErrorCode::ValueOutOfRange,
            ParamError::Armed(_) => ParamErrorCode::PermissionDenied,
        }
    }
}

/// A value as a person reads it: tiny ones in scientific notation.
fn shown(value: f64) -> String {
    if value != 0.0 && value.abs() < 1e-4 {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

/// Names the bytewise encoding when a fraction's bits are a small integer (a client
/// that assumed PARAM_ENCODE_BYTEWISE sends 1 as 1.4e-45).
fn bytewise_hint(value: f64) -> String {
    let bits = (value as f32).to_bits() as i32;
    if value != 0.0 && (-1_000_000..=1_000_000).contains(&bits) {
        format!(
            " (bytewise-encoded {bits}?): integers are sent as their float value (PARAM_ENCODE_C_CAST)"
        )
    } else {
        String::new()
    }
}

/// The parameter table.
#[derive(Debug, Clone, Default)]
pub struct Params {
    defs: Vec<ParamDef>,
}

impl Params {
    /// The table for these settings, in index order: [`table::SCHEME`], the FAESO's
    /// tunables, those of each scheme of [`SCHEMES`] in the controllers file (its
    /// law's, then its observer's unless a FAESO), [`table::LIMITS`], the gate's and
    /// [`table::SWITCHES`], [`table::BATTERY`], [`table::OWNER`], [`table::PILOT`],
    /// [`table::NAV_FAILSAFE`], then the schemes added later (`APPENDED_SCHEMES`).
    pub fn new(s: &Settings) -> Self {
        let mut p = Params::default();
        for e in &table::SCHEME {
            p.entry(e, s);
        }
        for t in &FAESO {
            for (field, id) in t.fields().into_iter().zip(t.params("FAESO")) {
                let (f, g) = (field.clone(), field.clone());
                p.push(
                    id,
                    t,
                    field,
                    t.max,
                    Arc::new(move |s| {
                        s.controllers
                            .iter()
                            .find_map(|c| c.value(&f))
                            .unwrap_or(f64::NAN)
                    }),
                    Arc::new(move |s, v| {
                        for c in &mut s.controllers {
                            c.set_value(&g, v);
                        }
                        Ok(())
                    }),
                );
            }
        }
        for (name, prefix) in SCHEMES.into_iter().zip(PREFIXES).take(APPENDED_SCHEMES) {
            p.scheme(name, prefix, s);
        }
        for e in &table::LIMITS {
            p.entry(e, s);
        }
        for (i, t) in control::gate::TUNABLES.iter().enumerate() {
            p.push(
                t.param.into(),
                t,
                format!("navigation.{}", t.field),
                t.max,
                Arc::new(move |s| s.gate.get(i)),
                Arc::new(move |s, v| {
                    s.gate.set(i, v);
                    Ok(())
                }),
            );
        }
        for e in table::SWITCHES
            .iter()
            .chain(&table::BATTERY)
            .chain(&table::OWNER)
            .chain(&table::PILOT)
            .chain(&table::NAV_FAILSAFE)
        {
            p.entry(e, s);
        }
        for (name, prefix) in SCHEMES.into_iter().zip(PREFIXES).skip(APPENDED_SCHEMES) {
            p.scheme(name, prefix, s);
        }
        p
    }

    /// The tunables of the scheme `name` under `prefix`: its law's, then its
    /// observer's unless a FAESO (those are `FAESO_*`, shared).
    fn scheme(&mut self, name: &'static str, prefix: &str, s: &Settings) {
        let Some(c) = s.scheme(name) else { return };
        let mut tunables = c.law.tunables();
        if !matches!(c.observer, ObserverConfig::Faeso { .. }) {
            tunables.extend(c.observer.tunables());
        }
        for t in tunables {
            for (field, id) in t.fields().into_iter().zip(t.params(prefix)) {
                let (f, g) = (field.clone(), field.clone());
                self.push(
                    id,
                    t,
                    field,
                    t.max,
                    Arc::new(move |s| s.scheme(name).and_then(|c| c.value(&f)).unwrap_or(f64::NAN)),
                    Arc::new(move |s, v| {
                        if let Some(c) = s.scheme_mut(name) {
                            c.set_value(&g, v);
                        }
                        Ok(())
                    }),
                );
            }
        }
    }

    fn entry(&mut self, e: &'static Entry, s: &Settings) {
        let t = &e.tunable;
        let max = e.cap.map_or(t.max, |cap| cap(&s.limits).min(t.max));
        self.push(
            t.param.into(),
            t,
            t.field.into(),
            max,
            Arc::new(e.get),
            Arc::new(e.set),
        );
        self.defs.last_mut().expect("pushed").disarmed_only = e.disarmed_only;
    }

    fn push(&mut self, id: String, t: &Tunable, field: String, max: f64, get: Get, set: Set) {
        debug_assert!(id.len() <= 16, "{id}");
        self.defs.push(ParamDef {
            id,
            kind: ParamType::of(t.kind),
            min: t.min,
            max,
            tunable: *t,
            field,
            disarmed_only: false,
            get,
            set,
        });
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
        (self.defs[index].get)(s)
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
        if d.kind == ParamType::Int32 && value.is_finite() && value.fract() != 0.0 {
            return Err(ParamError::NotInteger {
                id: d.id.clone(),
                value,
            });
        }
        if !(value.is_finite() && value >= d.min && value <= d.max) {
            return Err(ParamError::Range {
                id: d.id.clone(),
                value,
                min: d.min,
                max: d.max,
            });
        }
        if d.disarmed_only && armed && value != (d.get)(s) {
            return Err(ParamError::Armed(d.id.clone()));
        }
        let invalid = |reason: String| ParamError::Invalid {
            id: d.id.clone(),
            reason,
        };
        let mut next = s.clone();
        (d.set)(&mut next, value).map_err(invalid)?;
        for c in &next.controllers {
            c.validate().map_err(|e| invalid(e.to_string()))?;
        }
        if let Some((_, reason)) = next.gate.check().into_iter().next() {
            return Err(invalid(reason));
        }
        *s = next;
        Ok(index)
    }
}
