//! `config/autopilot.toml`: the daemon's configuration, validated once into a
//! [`DaemonConfig`] (every problem reported with its field). The ranges are the
//! declarations the parameters use too: the daemon's (`params::table`), the gate's
//! (`control::gate::TUNABLES`), the controllers' and the fault detector's.

use std::path::PathBuf;

use serde::Deserialize;

use model::{Frame, Vehicle};

use control::ControllerConfig;
use control::fdi::FdiConfig;
use control::gate::NavigationSection;

use super::battery::BatterySettings;
pub use super::realtime::RealtimeSection;

/// `[mavlink]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MavlinkSection {
    /// Our system id (1..=255).
    #[serde(default = "one")]
    pub system_id: u8,
    /// Our component id (1 = MAV_COMP_ID_AUTOPILOT1).
    #[serde(default = "one")]
    pub component_id: u8,
}

/// `[links]`: rust-mavlink address strings.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LinksSection {
    /// The plant (simulator or hardware bridge).
    #[serde(default = "default_plant")]
    pub plant: String,
    /// Ground-station links.
    #[serde(default = "default_gcs")]
    pub gcs: Vec<String>,
    /// The plant runs in lockstep: answer every measurement with controls.
    #[serde(default = "yes")]
    pub lockstep: bool,
}

/// `[vehicle]`: files, relative to the configuration file.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VehicleSection {
    /// Nominal vehicle parameters.
    pub model: PathBuf,
    /// Thruster frame.
    pub frame: PathBuf,
    /// The controller schemes.
    pub controllers: PathBuf,
    /// The scheme flown (a name in the controllers file).
    pub controller: String,
}

/// `[control]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControlSection {
    /// Control rate when the plant is not in lockstep (Hz); in lockstep every measurement
    /// is answered.
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// What the allocation gives up when the thrusters cannot give the whole wrench:
    /// `prioritized` (depth, then the horizontal force with its direction kept, then
    /// heading; the default) or `redistributed` (clamp and reallocate only).
    #[serde(default)]
    pub allocation: control::alloc::Mode,
}

/// `[reference]`: shaping of setpoint steps (see `guidance::shaper`).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSection {
    /// Bandwidth of the shaping filter (rad/s).
    pub bandwidth: f64,
    /// Horizontal speed limit (m/s).
    pub max_speed_xy: f64,
    /// Vertical speed limit (m/s).
    pub max_speed_z: f64,
    /// Horizontal acceleration limit (m/s^2).
    pub max_accel_xy: f64,
    /// Vertical acceleration limit (m/s^2).
    pub max_accel_z: f64,
    /// Jerk limit, every translational axis (m/s^3).
    pub max_jerk: f64,
    /// Yaw rate limit (rad/s).
    pub max_yaw_rate: f64,
    /// Yaw acceleration limit (rad/s^2).
    pub max_yaw_accel: f64,
}

/// `[setpoints]`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SetpointSection {
    /// A GUIDED stream older than this (s, vehicle clock) holds the last position.
    pub timeout: f64,
}

/// `[manual]`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ManualSection {
    /// Fraction of the achievable wrench a full stick commands (0..1).
    pub gain: f64,
    /// Sticks older than this (s, wall clock) read as neutral.
    pub timeout: f64,
}

/// What the GCS failsafe does.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum GcsAction {
    /// Ascend to the surface and hold.
    Surface,
    /// Hold position.
    Poshold,
    /// Disarm.
    Disarm,
}

/// `[failsafe]`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FailsafeSection {
    /// No measurement for this long (s, wall clock): plant link lost.
    pub plant_timeout: f64,
    /// Whether the GCS heartbeat failsafe is on.
    pub gcs_enable: bool,
    /// No GCS heartbeat for this long (s, wall clock) while armed in a mode that needs a
    /// GCS: failsafe.
    pub gcs_timeout: f64,
    /// What the GCS failsafe does.
    pub gcs_action: GcsAction,
}

/// `[arming]`: pre-arm check of the estimate.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ArmingSection {
    /// Uninterrupted measurements needed before arming (s, vehicle clock).
    pub converge_time: f64,
    /// Largest |measurement - estimate| on any channel to call the estimate converged
    /// (m or rad).
    pub max_innovation: f64,
}

/// `[telemetry]`: default rates (Hz; 0 = off), each changeable by SET_MESSAGE_INTERVAL.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TelemetrySection {
    /// HEARTBEAT.
    pub heartbeat: f64,
    /// SYS_STATUS.
    pub sys_status: f64,
    /// ATTITUDE.
    pub attitude: f64,
    /// LOCAL_POSITION_NED.
    pub local_position_ned: f64,
    /// VFR_HUD.
    pub vfr_hud: f64,
    /// SERVO_OUTPUT_RAW.
    pub servo_output_raw: f64,
    /// POSITION_TARGET_LOCAL_NED.
    pub position_target_local_ned: f64,
    /// NAMED_VALUE_FLOAT: observer bandwidth, disturbance estimate, rho per channel and
    /// the loop statistics.
    pub named_value_float: f64,
    /// MISSION_CURRENT.
    pub mission_current: f64,
    /// GLOBAL_POSITION_INT.
    pub global_position_int: f64,
    /// EXTENDED_SYS_STATE.
    pub extended_sys_state: f64,
    /// SYSTEM_TIME.
    pub system_time: f64,
    /// BATTERY_STATUS.
    pub battery_status: f64,
    /// HOME_POSITION.
    pub home_position: f64,
}

/// `[mission]`: what missions are checked against and flown with.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MissionSection {
    /// Deepest point an uploaded mission may go to (m).
    pub max_depth: f64,
    /// Largest north or east offset of a waypoint from the origin (m).
    pub max_distance: f64,
    /// Acceptance radius when an item gives none (m).
    pub acceptance_radius: f64,
    /// Horizontal speed along mission legs until a DO_CHANGE_SPEED (m/s).
    pub speed: f64,
    /// A leg turning the heading more than this (deg) starts with a turn in place at
    /// its start (180: never).
    #[serde(default = "default_turn_first")]
    pub turn_first: f64,
    /// Latitude and longitude (deg) of the local origin for global-frame items;
    /// SET_GPS_GLOBAL_ORIGIN changes it.
    #[serde(default)]
    pub origin: Option<[f64; 2]>,
}

/// `[limits]`: what every mode obeys.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LimitsSection {
    /// Deepest target any mode may be given: setpoints in GUIDED and ALT_HOLD, and
    /// mission uploads, which are checked against min(this, `mission.max_depth`) (m).
    pub max_depth: f64,
    /// Shallowest target (m, -100..0): 0 is the surface; a simulated plant without one
    /// (the paper's Section 5) may allow negative depths.
    #[serde(default)]
    pub min_depth: f64,
}

/// `[fdi]`: thruster fault detection.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FdiSection {
    /// Detector settings file (`autopilot::fdi::FdiConfig`), relative to this file.
    pub settings: PathBuf,
    /// Run the detector.
    pub enabled: bool,
    /// Reallocate with the estimated effectiveness (else only report).
    pub reallocate: bool,
}

/// The whole file.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AutopilotConfig {
    /// MAVLink identity.
    pub mavlink: MavlinkSection,
    /// Links.
    pub links: LinksSection,
    /// Vehicle files.
    pub vehicle: VehicleSection,
    /// Control rate.
    pub control: ControlSection,
    /// The control thread when not in lockstep (`SCHED_FIFO`, locked memory).
    #[serde(default)]
    pub realtime: RealtimeSection,
    /// Reference shaping.
    pub reference: ReferenceSection,
    /// Setpoint stream.
    pub setpoints: SetpointSection,
    /// Manual input.
    pub manual: ManualSection,
    /// Failsafes.
    pub failsafe: FailsafeSection,
    /// Pre-arm checks.
    pub arming: ArmingSection,
    /// Telemetry rates.
    pub telemetry: TelemetrySection,
    /// Missions.
    pub mission: MissionSection,
    /// Vehicle limits.
    pub limits: LimitsSection,
    /// Measurement gate.
    #[serde(default)]
    pub navigation: NavigationSection,
    /// Thruster fault detection.
    pub fdi: FdiSection,
    /// The battery failsafe.
    pub battery: BatterySettings,
    /// Which ground station owns the vehicle.
    #[serde(default)]
    pub gcs: GcsSection,
}

/// `[gcs]`: ground-station ownership, as ArduPilot's SYSID_MYGCS and SYSID_ENFORCE.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GcsSection {
    /// The owning ground station's system id, 1..255 (checked with the other
    /// tunables, so a wider type): only its HEARTBEAT keeps the GCS failsafe off (255,
    /// QGroundControl's, MAVProxy's and pymavlink's default).
    #[serde(default = "gcs_owner")]
    pub owner: u32,
    /// Accept what changes the vehicle's state from the owner only.
    #[serde(default)]
    pub enforce: bool,
}

impl Default for GcsSection {
    fn default() -> Self {
        GcsSection {
            owner: gcs_owner(),
            enforce: false,
        }
    }
}

fn gcs_owner() -> u32 {
    255
}

fn one() -> u8 {
    1
}
fn yes() -> bool {
    true
}
fn default_plant() -> String {
    "tcpout:127.0.0.1:4560".into()
}
fn default_gcs() -> Vec<String> {
    vec![
        "udpout:127.0.0.1:14550".into(),
        "tcpin:127.0.0.1:5760".into(),
        "tcpin:127.0.0.1:5761,convention=px4".into(),
    ]
}
fn default_turn_first() -> f64 {
    30.0
}

fn default_rate() -> f64 {
    200.0
}

/// The validated configuration the daemon runs with.
#[derive(Debug, Clone)]
pub struct DaemonConfig {
    /// The file as written (sections the parameters start from).
    pub file: AutopilotConfig,
    /// Nominal vehicle.
    pub vehicle: Vehicle,
    /// Thruster frame.
    pub frame: Frame,
    /// Every controller scheme of the controllers file, as written.
    pub controllers: Vec<ControllerConfig>,
    /// Index of the scheme flown.
    pub active: usize,
    /// Fault detector settings.
    pub fdi: FdiConfig,
}
