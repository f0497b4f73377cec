//! The daemon's own tunables, each declared once: its key in `config/autopilot.toml`,
//! parameter, kind, range, unit, description, and where its value lives (in the file
//! and in [`Settings`]). The configuration check and PARAM_SET both read these ranges;
//! the controllers', the gate's and the fault detector's tunables are declared in the
//! control crate and joined in by [`super::Params::new`].
//!
//! The groups are in parameter-index order (ground stations cache by index):
//! [`SCHEME`], then the controllers' parameters, [`LIMITS`], the gate's `NAV_*`,
//! [`SWITCHES`], [`BATTERY`], [`OWNER`], [`PILOT`] and [`NAV_FAILSAFE`] (a new group
//! goes last).

use control::fdi::FdiConfig;
use model::config::Tunable;

use super::super::battery::BatteryAction;
use super::super::config::{AutopilotConfig, DepthAction, GcsAction, NavAction, PilotSection};
use super::super::limits::VehicleLimits;
use super::{SCHEMES, Settings};

/// One of the daemon's parameters and where its value lives.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// The declaration.
    pub tunable: Tunable,
    /// Its value in `config/autopilot.toml` (`None`: not in that file).
    pub file: Option<fn(&AutopilotConfig) -> f64>,
    /// Its value in the settings.
    pub(super) get: fn(&Settings) -> f64,
    /// Writes it; an error says why the value cannot be taken.
    pub(super) set: fn(&mut Settings, f64) -> Result<(), String>,
    /// A top below `tunable.max` for this vehicle: its top speed, which the file is
    /// checked against too (`daemon::limits::check_speeds`).
    pub cap: Option<fn(&VehicleLimits) -> f64>,
    /// Refused while armed unless unchanged.
    pub(super) disarmed_only: bool,
}

impl Entry {
    const fn capped(self, cap: fn(&VehicleLimits) -> f64) -> Self {
        Entry {
            cap: Some(cap),
            ..self
        }
    }
}

/// A real number at the same path in the file and in the settings, the path being its
/// key: `at!(section.key => "PARAM", min, max, "unit", "description")`.
macro_rules! at {
    ($head:ident $(. $rest:ident)* => $id:literal, $min:expr, $max:expr, $unit:literal, $what:literal) => {
        Entry {
            tunable: Tunable::float(
                concat!(stringify!($head) $(, ".", stringify!($rest))*),
                $id,
                $min,
                $max,
                $unit,
                $what,
            ),
            file: Some(|c| c.$head $(.$rest)*),
            get: |s| s.$head $(.$rest)*,
            set: |s, v| {
                s.$head $(.$rest)* = v;
                Ok(())
            },
            cap: None,
            disarmed_only: false,
        }
    };
}

/// A switch at the same path in the file and in the settings, the path being its key:
/// `switch!(section.key => "PARAM", "description")`.
macro_rules! switch {
    ($head:ident $(. $rest:ident)* => $id:literal, $what:literal) => {
        Entry {
            tunable: Tunable::flag(
                concat!(stringify!($head) $(, ".", stringify!($rest))*),
                $id,
                $what,
            ),
            file: Some(|c| f64::from(u8::from(c.$head $(.$rest)*))),
            get: |s| f64::from(u8::from(s.$head $(.$rest)*)),
            set: |s, v| {
                s.$head $(.$rest)* = v != 0.0;
                Ok(())
            },
            cap: None,
            disarmed_only: false,
        }
    };
}

/// A real number declared elsewhere (another file's key) at this path of the settings:
/// `setting!(DECLARATION => path)`.
macro_rules! setting {
    ($t:expr => $($f:ident).+) => {
        Entry {
            tunable: $t,
            file: None,
            get: |s| s.$($f).+,
            set: |s, v| {
                s.$($f).+ = v;
                Ok(())
            },
            cap: None,
            disarmed_only: false,
        }
    };
}

/// The index of the scheme flown in [`SCHEMES`] (0 when it has none).
pub(super) fn scheme_index(s: &Settings) -> usize {
    SCHEMES
        .iter()
        .position(|n| *n == s.controllers[s.active].name)
        .unwrap_or(0)
}

/// CTRL_SCHEME, CTRL_RATE_HZ.
pub const SCHEME: [Entry; 2] = [
    Entry {
        tunable: Tunable::choice(
            "",
            "CTRL_SCHEME",
            &SCHEMES,
            0.0,
            "the scheme flown (changed only while disarmed)",
        ),
        file: None,
        get: |s| scheme_index(s) as f64,
        set: |s, v| {
            let name = SCHEMES[v as usize];
            match s.controllers.iter().position(|c| c.name == name) {
                Some(i) => {
                    s.active = i;
                    Ok(())
                }
                None => Err(format!("{name} is not in the controllers file")),
            }
        },
        cap: None,
        disarmed_only: true,
    },
    Entry {
        tunable: Tunable::float(
            "control.rate_hz",
            "CTRL_RATE_HZ",
            1.0,
            2000.0,
            "Hz",
            "control rate when the plant is not in lockstep",
        ),
        file: Some(|c| c.control.rate_hz),
        get: |s| s.control_rate_hz,
        set: |s, v| {
            s.control_rate_hz = v;
            Ok(())
        },
        cap: None,
        disarmed_only: false,
    },
];

/// Reference shaping, setpoints, manual input, failsafe timeouts, arming, missions,
/// depth, and the fault detector's threshold and probe (declared with `fdi.toml`).
/// Speeds stop at the vehicle's top speeds as well (`daemon::limits`).
///
/// REF_JERK: 1e-3..1000 m/s^3, a decade above the acceleration limits (100 m/s^2) as
/// the shaping bandwidth goes to 100 rad/s: the paper's 10 kN frame (some 300 m/s^2
/// in surge) takes a step's 100 m/s^2 within 0.1 s, where a limit of 100 would stretch
/// every ramp to 1 s; a T200 vehicle (about 3 m/s^2) uses a few m/s^3.
#[rustfmt::skip]
pub const LIMITS: [Entry; 23] = [
    at!(reference.bandwidth => "REF_BW", 0.01, 100.0, "rad/s", "bandwidth of the shaping"),
    at!(reference.max_speed_xy => "REF_VEL_XY", 1e-3, 100.0, "m/s", "horizontal speed limit")
        .capped(|l| l.top_speed_xy),
    at!(reference.max_speed_z => "REF_VEL_Z", 1e-3, 100.0, "m/s", "vertical speed limit")
        .capped(|l| l.top_speed_z),
    at!(reference.max_accel_xy => "REF_ACC_XY", 1e-3, 100.0, "m/s^2", "horizontal accel. limit"),
    at!(reference.max_accel_z => "REF_ACC_Z", 1e-3, 100.0, "m/s^2", "vertical accel. limit"),
    at!(reference.max_jerk => "REF_JERK", 1e-3, 1000.0, "m/s^3", "jerk limit, translation"),
    at!(reference.max_yaw_rate => "REF_YAW_RATE", 1e-3, 100.0, "rad/s", "yaw rate limit")
        .capped(|l| l.top_yaw_rate),
    at!(reference.max_yaw_accel => "REF_YAW_ACC", 1e-3, 100.0, "rad/s^2", "yaw accel. limit"),
    at!(setpoints.timeout => "SP_TIMEOUT", 0.01, 600.0, "s", "a GUIDED stream older holds"),
    at!(manual.gain => "MAN_GAIN", 0.0, 1.0, "", "share of the wrench at full stick"),
    at!(manual.timeout => "MAN_TIMEOUT", 0.05, 60.0, "s", "older sticks are neutral"),
    at!(failsafe.plant_timeout => "FS_PLANT_TIMEOUT", 0.01, 60.0, "s", "no measurement: lost"),
    at!(failsafe.gcs_timeout => "FS_GCS_TIMEOUT", 0.5, 600.0, "s", "no GCS heartbeat: failsafe"),
    at!(arming.converge_time => "ARM_CONV_TIME", 0.0, 60.0, "s", "measurements before arming"),
    at!(arming.max_innovation => "ARM_MAX_INNOV", 1e-6, 10.0, "m or rad", "converged below"),
    at!(mission.speed => "WP_SPEED", 0.01, 10.0, "m/s", "speed along mission legs")
        .capped(|l| l.top_speed_xy),
    at!(mission.acceptance_radius => "WP_RADIUS", 0.01, 100.0, "m", "when an item gives none"),
    at!(mission.turn_first => "WP_TURN_FIRST", 0.0, 180.0, "deg", "larger turns: in place first"),
    at!(mission.max_depth => "MIS_MAX_DEPTH", 0.1, 11_000.0, "m", "deepest mission point"),
    at!(mission.max_distance => "MIS_MAX_DIST", 1.0, 1e5, "m", "largest waypoint offset N, E"),
    at!(limits.max_depth => "DEPTH_MAX", 0.1, 11_000.0, "m", "deepest target of any mode"),
    setting!(FdiConfig::THRESHOLD => fdi.threshold),
    setting!(FdiConfig::PROBE_AMPLITUDE => fdi.probe),
];

/// The GCS failsafe's actions, numbered from 1 as FS_GCS_ACTION.
const GCS_ACTIONS: [GcsAction; 3] = [GcsAction::Surface, GcsAction::Poshold, GcsAction::Disarm];

fn action_number(a: GcsAction) -> f64 {
    GCS_ACTIONS
        .iter()
        .position(|x| *x == a)
        .map_or(0.0, |i| i as f64 + 1.0)
}

/// The switches (INT32).
#[rustfmt::skip]
pub const SWITCHES: [Entry; 5] = [
    switch!(failsafe.gcs_enable => "FS_GCS_ENABLE", "GCS heartbeat failsafe on"),
    Entry {
        tunable: Tunable::choice(
            "failsafe.gcs_action",
            "FS_GCS_ACTION",
            &["surface", "poshold", "disarm"],
            1.0,
            "what the GCS failsafe does",
        ),
        file: Some(|c| action_number(c.failsafe.gcs_action)),
        get: |s| action_number(s.failsafe.gcs_action),
        set: |s, v| {
            s.failsafe.gcs_action = GCS_ACTIONS[v as usize - 1];
            Ok(())
        },
        cap: None,
        disarmed_only: false,
    },
    switch!(fdi.enabled => "FD_ENABLE", "run the thruster fault detector"),
    switch!(fdi.reallocate => "FD_REALLOC", "fly on the healthy thrusters, else report"),
    Entry {
        tunable: Tunable::flag("", "FD_RESET", "1 forgets the declared faults (reads 0)"),
        file: None,
        get: |_| 0.0,
        set: |s, v| {
            s.fdi.reset = v != 0.0;
            Ok(())
        },
        cap: None,
        disarmed_only: false,
    },
];

/// `mission.origin` (optional), which has no parameter: SET_GPS_GLOBAL_ORIGIN moves it.
pub const ORIGIN: [Tunable; 2] = [
    Tunable::float(
        "mission.origin[0]",
        "",
        -90.0,
        90.0,
        "deg",
        "local origin's latitude",
    ),
    Tunable::float(
        "mission.origin[1]",
        "",
        -180.0,
        180.0,
        "deg",
        "local origin's longitude",
    ),
];

/// `limits.min_depth`, which has no parameter: where the surface is belongs to the
/// plant, not to tuning.
pub const MIN_DEPTH: Tunable = Tunable::float(
    "limits.min_depth",
    "",
    -100.0,
    0.0,
    "m",
    "shallowest target (0 = the surface; negative only for a plant without one)",
);

/// `[sensing]`, which has no parameters: the navigator is built once with them at start
/// (a change would restart its estimate). The ranges are the navigation crate's
/// (`NavConfig::validate`). `source` is a name: auto, ideal, sensors.
pub const SENSING: [Tunable; 4] = [
    Tunable::choice(
        "sensing.source",
        "",
        &super::super::config::Source::NAMES,
        0.0,
        "the pose the loop flies on (auto: ODOMETRY when it comes, else the fused estimate)",
    ),
    Tunable::float(
        "sensing.water_density",
        "",
        900.0,
        1100.0,
        "kg/m^3",
        "water density, pressure to depth",
    ),
    Tunable::float(
        "sensing.atmospheric_pressure",
        "",
        50_000.0,
        120_000.0,
        "Pa",
        "atmospheric pressure at the surface",
    ),
    Tunable::float(
        "sensing.velocity_noise",
        "",
        1e-5,
        10.0,
        "m^2/s^3",
        "horizontal velocity random walk of the navigator (the vehicle's accelerations)",
    ),
];

/// Every entry, in parameter-index order but for the controllers' and the gate's.
pub fn entries() -> impl Iterator<Item = &'static Entry> {
    SCHEME
        .iter()
        .chain(&LIMITS)
        .chain(&SWITCHES)
        .chain(&BATTERY)
        .chain(&OWNER)
        .chain(&PILOT)
        .chain(&NAV_FAILSAFE)
}

/// The sticks in the hold modes (`daemon::pilot`), named, ranged and scaled as
/// ArduSub's parameters (`ArduSub/Parameters.cpp`): cm/s, cm/s/s, PWM microseconds,
/// ACRO_YAW_P in units of 45 deg/s. Last in index order (added after [`OWNER`]).
///
/// The speeds stop at the vehicle's top speeds too (`cap`, in the parameter's unit):
/// ArduSub's tops (500 cm/s, 10 x 45 deg/s) are far beyond this frame's. PILOT_SPEED_DN
/// admits 0 (ArduSub's default: PILOT_SPEED_UP's), below ArduSub's documented 20.
/// PILOT_ACCEL_Z has no cap: the reference's acceleration is the controller's to follow.
/// THR_DZ is an integer, as ArduSub's.
#[rustfmt::skip]
pub const PILOT: [Entry; 6] = [
    at!(pilot.speed_up_cms => "PILOT_SPEED_UP", 20.0, 500.0, "cm/s", "ascent rate at full throttle up")
        .capped(|l| l.top_speed_z / PilotSection::METRE_PER_CM),
    at!(pilot.speed_dn_cms => "PILOT_SPEED_DN", 0.0, 500.0, "cm/s", "descent rate at full down (0 = up's)")
        .capped(|l| l.top_speed_z / PilotSection::METRE_PER_CM),
    at!(pilot.speed_cms => "PILOT_SPEED", 10.0, 500.0, "cm/s", "horizontal speed at full stick (POSHOLD)")
        .capped(|l| l.top_speed_xy / PilotSection::METRE_PER_CM),
    at!(pilot.accel_z_cmss => "PILOT_ACCEL_Z", 50.0, 500.0, "cm/s/s", "acceleration of the sticks' motion"),
    at!(pilot.acro_yaw_p => "ACRO_YAW_P", 1.0, 10.0, "x 45 deg/s", "yaw rate at full yaw stick")
        .capped(|l| l.top_yaw_rate / PilotSection::YAW_RATE_PER_P),
    Entry {
        tunable: Tunable::int("pilot.deadzone_us", "THR_DZ", 0.0, 300.0, "PWM us",
            "dead zone about the centre of the throttle, surge, sway sticks"),
        file: Some(|c| c.pilot.deadzone_us),
        get: |s| s.pilot.deadzone_us,
        set: |s, v| {
            s.pilot.deadzone_us = v;
            Ok(())
        },
        cap: None,
        disarmed_only: false,
    },
];

/// Ground-station ownership, named as ArduPilot's parameters (after [`BATTERY`]).
#[rustfmt::skip]
pub const OWNER: [Entry; 2] = [
    Entry {
        tunable: Tunable::int("gcs.owner", "SYSID_MYGCS", 1.0, 255.0, "",
            "the owning ground station's system id"),
        file: Some(|c| f64::from(c.gcs.owner)),
        get: |s| f64::from(s.gcs.owner),
        set: |s, v| {
            s.gcs.owner = v as u32;
            Ok(())
        },
        cap: None,
        disarmed_only: false,
    },
    switch!(gcs.enforce => "SYSID_ENFORCE", "changes accepted from SYSID_MYGCS only"),
];

/// A battery threshold at `battery.key` in the file and the settings, refused when it
/// would put a critical level above its low one (BatterySettings::check).
macro_rules! battery {
    ($key:ident => $id:literal, $min:expr, $max:expr, $unit:literal, $what:literal) => {
        Entry {
            tunable: Tunable::float(
                concat!("battery.", stringify!($key)),
                $id,
                $min,
                $max,
                $unit,
                $what,
            ),
            file: Some(|c| c.battery.$key),
            get: |s| s.battery.$key,
            set: |s, v| {
                let mut b = s.battery;
                b.$key = v;
                b.check()?;
                s.battery = b;
                Ok(())
            },
            cap: None,
            disarmed_only: false,
        }
    };
}

/// The battery failsafe's actions by BATT_FS_LOW_ACT / BATT_FS_CRT_ACT value (ArduSub's).
const BATTERY_ACTIONS: [BatteryAction; 4] = [
    BatteryAction::None,
    BatteryAction::Warn,
    BatteryAction::Disarm,
    BatteryAction::Surface,
];

/// An enumerated setting at `section.key`: `names` in value order, `all` the values by
/// parameter value (`as u8` of each is its value).
macro_rules! choice {
    ($section:ident . $key:ident => $id:literal, $names:expr, $all:expr, $what:literal) => {
        Entry {
            tunable: Tunable::choice(
                concat!(stringify!($section), ".", stringify!($key)),
                $id,
                $names,
                0.0,
                $what,
            ),
            file: Some(|c| f64::from(c.$section.$key as u8)),
            get: |s| f64::from(s.$section.$key as u8),
            set: |s, v| {
                s.$section.$key = $all[v as usize];
                Ok(())
            },
            cap: None,
            disarmed_only: false,
        }
    };
}

/// A battery failsafe action at `battery.key`.
macro_rules! battery_action {
    ($key:ident => $id:literal, $what:literal) => {
        choice!(battery.$key => $id, &["none", "warn", "disarm", "surface"], BATTERY_ACTIONS, $what)
    };
}

/// The battery failsafe, named as ArduSub's parameters (after [`SWITCHES`]).
#[rustfmt::skip]
pub const BATTERY: [Entry; 10] = [
    battery!(capacity_mah => "BATT_CAPACITY", 0.0, 1e6, "mAh", "rated capacity (0 = unknown)"),
    battery!(low_voltage_v => "BATT_LOW_VOLT", 0.0, 100.0, "V", "low level voltage (0 = off)"),
    battery!(critical_voltage_v => "BATT_CRT_VOLT", 0.0, 100.0, "V", "critical level voltage (0 = off)"),
    battery!(low_timer_s => "BATT_LOW_TIMER", 0.0, 120.0, "s", "time below a voltage before its level"),
    battery!(low_mah => "BATT_LOW_MAH", 0.0, 1e6, "mAh", "low level remaining charge (0 = off)"),
    battery!(critical_mah => "BATT_CRT_MAH", 0.0, 1e6, "mAh", "critical level remaining charge (0 = off)"),
    battery_action!(low_action => "BATT_FS_LOW_ACT", "what the low level does"),
    battery_action!(critical_action => "BATT_FS_CRT_ACT", "what the critical level does"),
    battery!(voltage_window_s => "BATT_VOLT_WIN", 0.0, 60.0, "s", "voltage moving-average window"),
    battery!(lost_timeout_s => "BATT_LOST_TIME", 0.0, 60.0, "s", "no reading this long: data lost (0 = off)"),
];

/// The failsafes of the navigation on the sensor suite (`daemon::sensing::watch`),
/// named after ArduSub's EKF failsafe (FS_EKF_ACTION, FS_EKF_THRESH; `failsafe.cpp`
/// `failsafe_ekf_check`) and its depth-sensor check (`failsafe_sensors_check`, which
/// has no parameter in ArduSub). Last in index order (added after [`PILOT`]).
///
/// FS_EKF_THRESH is in metres of horizontal 1-sigma, not ArduSub's normalized
/// variance: the navigator's position has no test ratio while it is dead-reckoned. Its
/// top is the navigator's own `position_ok` bound (1 m): above it the position is lost
/// anyway. The default 1 m lets 30 s of DVL dead reckoning go on (the 1-sigma grows by
/// a few cm) and trips within seconds of losing the DVL too (docs/sensors.md).
#[rustfmt::skip]
pub const NAV_FAILSAFE: [Entry; 3] = [
    choice!(failsafe.ekf_action => "FS_EKF_ACTION", &NavAction::NAMES, NavAction::ALL,
        "position lost in AUTO, GUIDED, POSHOLD, RTL: 0 off, 1 warn, 2 disarm, 3 ALT_HOLD, 4 SURFACE"),
    at!(failsafe.ekf_threshold => "FS_EKF_THRESH", 0.05, 1.0, "m",
        "position lost above this horizontal 1-sigma"),
    choice!(failsafe.depth_action => "FS_DEPTH_ACTION", &DepthAction::NAMES, DepthAction::ALL,
        "depth lost in a mode holding depth: 0 off, 1 warn, 2 disarm, 3 SURFACE (thrust up)"),
];
