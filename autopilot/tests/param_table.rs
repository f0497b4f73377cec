//! The one parameter table: every tunable of the shipped configuration files is
//! declared, has its parameter with the same kind and range (or is listed here with the
//! reason it has none), and a value out of range is refused by the configuration check
//! and by PARAM_SET alike; the shipped defaults load and lie in range.

use std::path::PathBuf;
use std::time::Duration;

use autopilot::daemon::io::{GcsInput, Out};
use autopilot::daemon::params::{
    PREFIXES, ParamError, ParamType, Params, SCHEMES, Settings, table,
};
use autopilot::daemon::{Autopilot, AutopilotConfig, DaemonConfig};
use control::ControllersFile;
use control::fdi::FdiConfig;
use model::config::{Kind, Tunable};
use serde_json::Value;

mod param_lists;

use param_lists::{FDI_FIXED, ORDER};

fn config_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config")
}

fn shipped() -> DaemonConfig {
    AutopilotConfig::load(&config_dir().join("autopilot.toml")).expect("the shipped config")
}

/// A shipped TOML file as a JSON value.
fn file(name: &str) -> Value {
    let path = config_dir().join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    model::config::parse_toml::<Value>(&text, &path).unwrap()
}

/// Keys of `config/autopilot.toml` that are not tunables declared with a range, and why.
const NOT_DECLARED: [(&str, &str); 9] = [
    ("mavlink.", "the MAVLink identity, fixed at start"),
    ("links.", "the links, opened at start"),
    ("vehicle.", "files, the scheme by name (CTRL_SCHEME)"),
    ("telemetry.", "stream rates: SET_MESSAGE_INTERVAL's bounds"),
    ("fdi.settings", "a file"),
    ("realtime.", "the control thread, set up at start"),
    ("control.allocation", "an algorithm, set at start"),
    ("mission.reach", "a planning rule, set at start"),
    ("sensing.correct_observer", "an ablation, set at start"),
];

/// Declared tunables of `config/autopilot.toml` without a parameter, and why.
const NO_PARAMETER: [(&str, &str); 7] = [
    (
        "mission.origin[0]",
        "SET_GPS_GLOBAL_ORIGIN moves the origin",
    ),
    (
        "mission.origin[1]",
        "SET_GPS_GLOBAL_ORIGIN moves the origin",
    ),
    (
        "limits.min_depth",
        "where the surface is belongs to the plant, not to tuning",
    ),
    ("sensing.source", "which pose is flown, chosen at start"),
    ("sensing.water_density", SENSING),
    ("sensing.atmospheric_pressure", SENSING),
    ("sensing.velocity_noise", SENSING),
];

/// Why `[sensing]`'s tunables have no parameter.
const SENSING: &str = "the navigator is built with them at start";

/// Parameters with no key in any file: commands and the scheme's number.
const PARAMETER_ONLY: [&str; 2] = ["CTRL_SCHEME", "FD_RESET"];

/// Which file a tunable is a key of.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Home {
    /// `config/autopilot.toml`.
    Daemon,
    /// `config/controllers.toml`, the entry of this index.
    Controller(usize),
    /// `config/fdi.toml`.
    Fdi,
}

/// A declared key of a shipped file: its declaration, the file, the key (element
/// included) and the parameter id (`None`: it has none).
#[derive(Debug, Clone)]
struct Declared {
    tunable: Tunable,
    home: Home,
    field: String,
    param: Option<String>,
    /// A top below the declaration's (a top speed).
    cap: Option<f64>,
}

/// Every declared key of the shipped files, with its parameter.
fn declared(cfg: &DaemonConfig) -> Vec<Declared> {
    let limits = Settings::from_config(cfg).limits;
    let mut out = Vec::new();
    // `prefix`: of the parameter ids, `None` for none.
    let mut add = |t: &Tunable, home, prefix: Option<&str>, cap: Option<f64>| {
        let mut ids = prefix.map_or(Vec::new(), |p| t.params(p)).into_iter();
        for field in t.fields() {
            let (tunable, param) = (*t, ids.next());
            out.push(Declared {
                tunable,
                home,
                field,
                param,
                cap,
            });
        }
    };
    for e in table::entries().filter(|e| e.file.is_some()) {
        add(
            &e.tunable,
            Home::Daemon,
            Some(""),
            e.cap.map(|c| c(&limits)),
        );
    }
    let sensing = table::SENSING.iter();
    for t in table::ORIGIN
        .iter()
        .chain([&table::MIN_DEPTH])
        .chain(sensing)
    {
        add(t, Home::Daemon, Some(""), None);
    }
    for t in &control::gate::TUNABLES {
        let field = format!("navigation.{}", t.field).leak();
        add(&Tunable { field, ..*t }, Home::Daemon, Some(""), None);
    }
    for t in &FdiConfig::TUNABLES {
        add(t, Home::Fdi, Some(""), None);
    }
    for (i, c) in cfg.controllers.iter().enumerate() {
        let scheme = SCHEMES.iter().position(|n| *n == c.name);
        for t in c.tunables() {
            let faeso = control::config::tunables::FAESO.contains(t);
            let prefix = scheme.map(|s| if faeso { "FAESO" } else { PREFIXES[s] });
            add(t, Home::Controller(i), prefix, None);
        }
    }
    out
}

/// The keys of a TOML table (as JSON), arrays of numbers by element.
fn keys(v: &Value, prefix: &str, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                keys(x, &key, out);
            }
        }
        Value::Array(a) if a.iter().all(Value::is_number) => {
            out.extend((0..a.len()).map(|i| format!("{prefix}[{i}]")));
        }
        _ => out.push(prefix.to_string()),
    }
}

#[test]
fn every_key_of_the_shipped_files_is_declared() {
    let cfg = shipped();
    let d = declared(&cfg);
    let has = |home: Home, key: &str| d.iter().any(|x| x.home == home && x.field == key);
    let mut daemon = Vec::new();
    keys(&file("autopilot.toml"), "", &mut daemon);
    for k in &daemon {
        let excluded = NOT_DECLARED.iter().any(|(p, _)| k.starts_with(p));
        assert!(has(Home::Daemon, k) != excluded, "autopilot.toml: {k}");
    }
    let mut fdi = Vec::new();
    keys(&file("fdi.toml"), "", &mut fdi);
    for k in &fdi {
        assert!(has(Home::Fdi, k), "fdi.toml: {k}");
    }
    let controllers = file("controllers.toml");
    for (i, c) in controllers["controller"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        let mut ks = Vec::new();
        keys(c, "", &mut ks);
        // The keys that choose a scheme's form, as `kind` does, are not numbers to tune:
        // the observer's `rate` and `lag` and the law's `position`.
        let form = |k: &str| {
            ["kind", "rate", "lag", "position"].contains(&k.rsplit('.').next().unwrap_or(k))
        };
        for k in ks.iter().filter(|k| *k != "name" && !form(k)) {
            assert!(
                has(Home::Controller(i), k),
                "controllers.toml: controller[{i}].{k}"
            );
        }
    }
    // And every declared key is in the shipped files.
    for x in &d {
        let keys = match x.home {
            Home::Daemon => &daemon,
            Home::Fdi => &fdi,
            Home::Controller(_) => continue,
        };
        assert!(
            keys.contains(&x.field),
            "{:?} {} is not shipped",
            x.home,
            x.field
        );
    }
}

#[test]
fn every_tunable_has_its_parameter_with_the_same_kind_and_range() {
    let cfg = shipped();
    let settings = Settings::from_config(&cfg);
    let params = Params::new(&settings);
    let ids: Vec<&str> = (0..params.len())
        .map(|i| params.def(i).unwrap().id.as_str())
        .collect();
    assert_eq!(
        ids, ORDER,
        "ids and their order are what ground stations cache"
    );
    let mut covered = Vec::new();
    for x in declared(&cfg) {
        let Some(id) = &x.param else {
            let listed = match x.home {
                Home::Daemon => NO_PARAMETER.iter().any(|(f, _)| *f == x.field),
                Home::Fdi => FDI_FIXED
                    .iter()
                    .any(|f| x.field.split('[').next() == Some(f)),
                Home::Controller(i) => !SCHEMES.contains(&cfg.controllers[i].name.as_str()),
            };
            assert!(
                listed,
                "{:?} {}: no parameter and no reason",
                x.home, x.field
            );
            continue;
        };
        let i = params
            .index_of(id)
            .unwrap_or_else(|| panic!("{} has no {id}", x.field));
        let def = params.def(i).unwrap();
        let t = &x.tunable;
        assert_eq!(def.kind, ParamType::of(t.kind), "{id}");
        assert_eq!((def.tunable.min, def.tunable.max), (t.min, t.max), "{id}");
        assert_eq!(def.min, t.min, "{id}");
        assert_eq!(def.max, x.cap.map_or(t.max, |c| c.min(t.max)), "{id}");
        covered.push(id.clone());
    }
    for id in ids {
        assert!(
            covered.iter().any(|c| c == id) || PARAMETER_ONLY.contains(&id),
            "{id} is no file's tunable"
        );
    }
    // The schemes not selectable by CTRL_SCHEME are the only controllers without.
    let without: Vec<&str> = cfg
        .controllers
        .iter()
        .map(|c| c.name.as_str())
        .filter(|n| !SCHEMES.contains(n))
        .collect();
    assert_eq!(
        without,
        ["FADSC+FxLESO", "FADSC+FxHESO"],
        "Section 5.1's observers only"
    );
}

/// A value just outside `[min, max]` on each side (NaN too for PARAM_SET).
fn outside(t: &Tunable, cap: Option<f64>) -> Vec<f64> {
    let step = |v: f64| {
        if t.kind == Kind::Float {
            0.5 * v.abs().max(1.0)
        } else {
            1.0
        }
    };
    let mut v = vec![t.min - step(t.min), t.max + step(t.max)];
    if let Some(c) = cap.filter(|c| *c < t.max) {
        v.push(c + 0.5 * (t.max - c).min(0.1));
    }
    v
}

/// The value at the dotted `field` (`law.k1[2]`) of `v`.
fn slot<'a>(mut at: &'a mut Value, field: &str) -> &'a mut Value {
    for part in field.split('.') {
        match part.strip_suffix(']').and_then(|p| p.split_once('[')) {
            Some((k, i)) => at = &mut at[k][i.parse::<usize>().unwrap()],
            None => at = &mut at[part],
        }
    }
    at
}

/// The shipped file of `x` as JSON, and `x`'s key in it.
fn home(x: &Declared) -> (Value, String) {
    match x.home {
        Home::Daemon => (file("autopilot.toml"), x.field.clone()),
        Home::Controller(i) => (
            file("controllers.toml"),
            format!("controller[{i}].{}", x.field),
        ),
        Home::Fdi => (file("fdi.toml"), x.field.clone()),
    }
}

/// Whether the configuration check refuses `value` at `x`'s key, naming it.
fn check_refuses(x: &Declared, value: f64) -> bool {
    let (mut v, key) = home(x);
    *slot(&mut v, &key) = match x.tunable.kind {
        Kind::Float => Value::from(value),
        _ => Value::from(value as i64),
    };
    let named = |e: model::Error| e.to_string().contains(&key) || panic!("{key} not named: {e}");
    match x.home {
        Home::Daemon => serde_json::from_value::<AutopilotConfig>(v)
            .unwrap()
            .validate(&config_dir())
            .map_err(named)
            .is_err(),
        Home::Controller(_) => serde_json::from_value::<ControllersFile>(v)
            .unwrap()
            .validate()
            .map_err(named)
            .is_err(),
        // A whole number below 0 does not even parse as one (`usize`).
        Home::Fdi => match serde_json::from_value::<FdiConfig>(v) {
            Ok(c) => c.check().map_err(named).is_err(),
            Err(_) => value < 0.0,
        },
    }
}

/// PARAM_SET through the daemon's core: the value answered.
fn param_set(ap: &mut Autopilot, id: &str, value: f64) -> f64 {
    ap.handle_gcs(
        1,
        (255, 190),
        GcsInput::ParamSet {
            id: id.into(),
            value: value as f32,
        },
        Duration::from_secs(1),
    );
    // The I/O layer's part: the write, reported done.
    while let Some(snapshot) = ap.poll_persist() {
        ap.handle_persisted(snapshot.generation, Ok(()));
    }
    let mut answer = None;
    while let Some((_, out)) = ap.poll_transmit() {
        if let Out::ParamValue { id: i, value, .. } = out {
            if i == id {
                answer = Some(value);
            }
        }
    }
    answer.unwrap_or_else(|| panic!("{id}: no PARAM_VALUE"))
}

#[test]
fn out_of_range_values_are_refused_by_the_check_and_by_param_set() {
    let cfg = shipped();
    let mut settings = Settings::from_config(&cfg);
    let params = Params::new(&settings);
    let mut ap = Autopilot::new(&cfg, Duration::ZERO);
    for x in declared(&cfg) {
        for v in outside(&x.tunable, x.cap) {
            // A switch or a choice cannot be out of range in a file: it is a bool or a name.
            if matches!(x.tunable.kind, Kind::Float | Kind::Int) {
                assert!(
                    check_refuses(&x, v),
                    "{:?} {} = {v} accepted",
                    x.home,
                    x.field
                );
            }
            let Some(id) = &x.param else { continue };
            let was = params.get(&settings, params.index_of(id).unwrap());
            assert!(
                matches!(
                    params.set(&mut settings, id, v, false),
                    Err(ParamError::Range { .. })
                ),
                "{id} = {v} accepted"
            );
            assert_eq!(
                param_set(&mut ap, id, v),
                was,
                "{id} = {v}: the value is unchanged"
            );
        }
    }
    for (id, v) in [
        ("CTRL_SCHEME", -1.0),
        ("CTRL_SCHEME", 6.0),
        ("FD_RESET", 2.0),
    ] {
        let was = params.get(&settings, params.index_of(id).unwrap());
        assert_eq!(param_set(&mut ap, id, v), was, "{id} = {v}");
    }
    for i in 0..params.len() {
        let id = &params.def(i).unwrap().id;
        assert!(
            params.set(&mut settings, id, f64::NAN, false).is_err(),
            "{id} = NaN"
        );
    }
    assert!(ap.poll_persist().is_none(), "nothing left to save");
}

#[test]
fn the_shipped_configuration_loads_and_every_default_is_in_range() {
    let cfg = shipped();
    let mut settings = Settings::from_config(&cfg);
    let params = Params::new(&settings);
    for i in 0..params.len() {
        let d = params.def(i).unwrap();
        let v = params.get(&settings, i);
        let whole = d.kind == ParamType::Real32 || v.fract() == 0.0;
        assert!(
            v >= d.min && v <= d.max && whole,
            "{} = {v} outside [{}, {}]",
            d.id,
            d.min,
            d.max
        );
        assert_eq!(
            params.set(&mut settings, &d.id.clone(), v, false),
            Ok(i),
            "{} takes {v}",
            d.id
        );
    }
    // And in the files, as written.
    for x in declared(&cfg) {
        let (mut file, key) = home(&x);
        let v = &*slot(&mut file, &key);
        let number = match v {
            Value::Bool(b) => f64::from(u8::from(*b)),
            Value::String(name) => x.tunable.number_of(name).expect("a name of the choice"),
            v => v.as_f64().unwrap(),
        };
        assert!(x.tunable.allows(number), "{key} = {v}");
    }
}
