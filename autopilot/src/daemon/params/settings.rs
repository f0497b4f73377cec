//! [`Settings`]: everything the parameters view, and the vehicle limits they are
//! checked against.

use control::alloc::Allocator;
use control::gate::GateSettings;
use control::{ControllerConfig, ControllerSpec};

use super::super::battery::BatterySettings;
use super::super::config::{
    ArmingSection, DaemonConfig, FailsafeSection, GcsSection, ManualSection, MissionSection,
    PilotSection, ReferenceSection, SetpointSection,
};
use super::super::limits::{VehicleLimits, axis_limits, top_speeds};

/// Everything the parameters view.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Every scheme of the controllers file.
    pub controllers: Vec<ControllerConfig>,
    /// Index in `controllers` of the scheme flown.
    pub active: usize,
    /// Reference shaping.
    pub reference: ReferenceSection,
    /// Setpoint stream.
    pub setpoints: SetpointSection,
    /// Manual input.
    pub manual: ManualSection,
    /// The sticks in the hold modes (PILOT_*, ACRO_YAW_P, THR_DZ; ArduSub's units).
    pub pilot: PilotSection,
    /// Failsafes.
    pub failsafe: FailsafeSection,
    /// Pre-arm checks.
    pub arming: ArmingSection,
    /// Control rate when not in lockstep (Hz).
    pub control_rate_hz: f64,
    /// Missions.
    pub mission: MissionSection,
    /// Fault detection.
    pub fdi: FdiSettings,
    /// Depth limits (DEPTH_MAX) and top speeds (from the frame and the damping).
    pub limits: VehicleLimits,
    /// The measurement gate (NAV_*).
    pub gate: GateSettings,
    /// The battery failsafe (BATT_*).
    pub battery: BatterySettings,
    /// Ground-station ownership (SYSID_MYGCS, SYSID_ENFORCE).
    pub gcs: GcsSection,
}

/// The fault detector's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FdiSettings {
    /// FD_ENABLE.
    pub enabled: bool,
    /// FD_REALLOC.
    pub reallocate: bool,
    /// FD_THRESH: the GLR statistic that declares a change.
    pub threshold: f64,
    /// FD_RESET written 1: forget the faults (reads 0).
    pub reset: bool,
    /// FD_PROBE: peak thrust of the null-space probe per thruster (N, 0 = off).
    pub probe: f64,
}

impl Settings {
    /// The settings the configuration file gives.
    pub fn from_config(c: &DaemonConfig) -> Self {
        let top = top_speeds(&c.vehicle, &axis_limits(&Allocator::new(&c.frame)));
        Settings {
            controllers: c.controllers.clone(),
            active: c.active,
            reference: c.file.reference,
            setpoints: c.file.setpoints,
            manual: c.file.manual,
            pilot: c.file.pilot,
            failsafe: c.file.failsafe,
            arming: c.file.arming,
            control_rate_hz: c.file.control.rate_hz,
            mission: c.file.mission,
            fdi: FdiSettings {
                enabled: c.file.fdi.enabled,
                reallocate: c.file.fdi.reallocate,
                threshold: c.fdi.threshold,
                reset: false,
                probe: c.fdi.probe_amplitude,
            },
            limits: VehicleLimits {
                max_depth: c.file.limits.max_depth,
                min_depth: c.file.limits.min_depth,
                top_speed_xy: top[0].max(top[1]),
                top_speed_z: top[2],
                top_yaw_rate: top[3],
            },
            gate: c.file.navigation.gate(),
            battery: c.file.battery,
            gcs: c.file.gcs,
        }
    }

    /// The validated scheme flown.
    pub fn active_spec(&self) -> ControllerSpec {
        self.controllers[self.active]
            .validate()
            .expect("settings only hold valid schemes")
    }

    pub(super) fn scheme_mut(&mut self, name: &str) -> Option<&mut ControllerConfig> {
        self.controllers.iter_mut().find(|c| c.name == name)
    }

    pub(super) fn scheme(&self, name: &str) -> Option<&ControllerConfig> {
        self.controllers.iter().find(|c| c.name == name)
    }
}
