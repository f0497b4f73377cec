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

/// `[pilot]`: what the sticks do where a mode holds the axis (STABILIZE's heading,
/// ALT_HOLD's depth and heading, POSHOLD's every axis): they move its target at a
/// bounded rate (`daemon::pilot`). Named and scaled as ArduSub's parameters
/// (its `Parameters.cpp`), because QGroundControl shows ArduSub's metadata for this
/// vehicle: cm/s, cm/s/s and PWM microseconds here, SI once inside.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PilotSection {
    /// PILOT_SPEED_UP: the ascent rate at full throttle up (cm/s).
    pub speed_up_cms: f64,
    /// PILOT_SPEED_DN: the descent rate at full throttle down (cm/s); 0 is
    /// PILOT_SPEED_UP's, as ArduSub's `get_pilot_speed_dn`.
    pub speed_dn_cms: f64,
    /// PILOT_SPEED: the horizontal speed at full surge or sway stick, POSHOLD (cm/s).
    pub speed_cms: f64,
    /// PILOT_ACCEL_Z: the acceleration of the stick's motion (cm/s/s), vertical and, as
    /// ArduSub's POSHOLD takes it, horizontal.
    pub accel_z_cmss: f64,
    /// ACRO_YAW_P: the yaw rate at full yaw stick, in units of 45 deg/s (ArduSub: the
    /// stick's 4500 cdeg times this, in cdeg/s).
    pub acro_yaw_p: f64,
    /// THR_DZ: the dead zone around the centre of the throttle (and, as ArduSub, the
    /// surge and sway) sticks (PWM microseconds of ArduSub's 1100-1900 channels).
    pub deadzone_us: f64,
}

impl PilotSection {
    /// Metres in one of its centimetres.
    pub const METRE_PER_CM: f64 = 0.01;
    /// The yaw rate (rad/s) of one unit of ACRO_YAW_P at full stick: 45 deg/s, ArduSub's
    /// yaw stick (an angle channel of 4500 cdeg) times ACRO_YAW_P in cdeg/s.
    pub const YAW_RATE_PER_P: f64 = std::f64::consts::FRAC_PI_4;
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
    /// FS_EKF_ACTION: what losing the position estimate does (flying on the fused
    /// estimate, armed, in a mode that needs a position).
    #[serde(default = "default_ekf_action")]
    pub ekf_action: NavAction,
    /// FS_EKF_THRESH: the horizontal position 1-sigma (m, the larger axis) above which
    /// the position estimate is lost (the navigator's own bound also applies).
    #[serde(default = "default_ekf_threshold")]
    pub ekf_threshold: f64,
    /// FS_DEPTH_ACTION: what losing the depth does (flying on the fused estimate,
    /// armed, in a mode that holds depth).
    #[serde(default = "default_depth_action")]
    pub depth_action: DepthAction,
}

pub use super::sensing::actions::{DepthAction, NavAction};

fn default_ekf_action() -> NavAction {
    NavAction::Hold
}

fn default_ekf_threshold() -> f64 {
    1.0
}

fn default_depth_action() -> DepthAction {
    DepthAction::Surface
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
    /// ESTIMATOR_STATUS: the navigator's flags, innovation ratios and accuracies (sent
    /// once a sensor sample has come). Optional, 1 Hz by default.
    #[serde(default = "default_estimator_status")]
    pub estimator_status: f64,
}

fn default_estimator_status() -> f64 {
    1.0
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
    /// Each leg's speeds within what the thrust holds now (`daemon::limits::reach`:
    /// the damping against the achievable wrench, the fault detector's estimates
    /// included, less the acceleration and a reserve); false: the configured speeds
    /// alone.
    #[serde(default = "yes")]
    pub reach: bool,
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
    /// The sticks in the hold modes.
    pub pilot: PilotSection,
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
    /// The sensor suite: the pose the loop flies on, the site's constants.
    #[serde(default)]
    pub sensing: SensingSection,
}

/// Which pose the control loop flies on (`[sensing] source`).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The plant's ideal pose (ODOMETRY) when it sends one, else the navigator's fused
    /// estimate: decided by the first lockstep tick (`daemon::sensing`).
    #[default]
    Auto,
    /// ODOMETRY only; HIL_SENSOR is never answered (the sensors still feed the
    /// navigator, whose status is reported).
    Ideal,
    /// The fused estimate, HIL_SENSOR the tick; ODOMETRY is counted and not flown.
    Sensors,
}

impl Source {
    /// The names, in [`Source`] order (the configuration's spelling).
    pub const NAMES: [&'static str; 3] = ["auto", "ideal", "sensors"];
}

/// `[sensing]`: the sensor suite (IMU, magnetometer, pressure, DVL, acoustic fixes)
/// through the navigation front end (`navigation` crate, `daemon::sensing`).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct SensingSection {
    /// The pose the loop flies on.
    pub source: Source,
    /// Water density rho (kg/m^3): depth = (p - p_atm) / (rho g).
    pub water_density: f64,
    /// Atmospheric pressure at the surface p_atm (Pa).
    pub atmospheric_pressure: f64,
    /// The horizontal filter's velocity random walk (m^2/s^3). The filter is driven by
    /// the accelerometer, so this is what the accelerometer's noise and bias put into
    /// the velocity between two DVL samples: the navigation crate's rule and default,
    /// `sigma_a^2 / f_imu + b_a^2 T_dvl` = 5e-4 for the realistic suite
    /// (docs/navigation.md).
    pub velocity_noise: f64,
    /// A fused fix's correction of the estimate goes to the observer as a correction
    /// of its state (`control::ControlLoop::correct`), not as motion. `false` is the
    /// ablation: the step of the fused estimate reaches the observer as a measurement,
    /// and its disturbance estimate (so the thrust and the fault detector) sees it.
    pub correct_observer: bool,
}

impl Default for SensingSection {
    /// The navigation crate's environment (sea water, standard atmosphere), which is
    /// plant-sim's too.
    fn default() -> Self {
        let e = navigation::Environment::default();
        SensingSection {
            source: Source::Auto,
            water_density: e.water_density,
            atmospheric_pressure: e.atmospheric_pressure,
            velocity_noise: navigation::HorizontalConfig::default().velocity_noise,
            correct_observer: true,
        }
    }
}

impl SensingSection {
    /// The navigator's configuration: the crate's defaults (its filters, gates and
    /// health bounds: docs/navigation.md) with this site and velocity noise.
    pub fn nav_config(&self) -> navigation::NavConfig {
        let mut c = navigation::NavConfig::default();
        c.environment.water_density = self.water_density;
        c.environment.atmospheric_pressure = self.atmospheric_pressure;
        c.horizontal.velocity_noise = self.velocity_noise;
        c
    }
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
