//! What the failsafes of the fused estimate do ([`NavAction`]: FS_EKF_ACTION,
//! [`DepthAction`]: FS_DEPTH_ACTION), as `[failsafe]` of `config/autopilot.toml` spells
//! them (`daemon::config` re-exports them) and as their parameters number them.

use serde::Deserialize;

/// What the position failsafe does (FS_EKF_ACTION, numbered as ArduSub's FS_EKF_ACTION
/// 0..2 and, beyond, as its FS_GCS_ENABLE 3..4; `as u8` is the parameter's value).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum NavAction {
    /// 0: no failsafe (the texts of the navigator's state still go out).
    Disabled = 0,
    /// 1: warn only; the mode is kept (its horizontal axes are not closed while the
    /// position is lost).
    Warn = 1,
    /// 2: disarm.
    Disarm = 2,
    /// 3: ALT_HOLD: depth and heading held, the horizontal axes to the sticks.
    Hold = 3,
    /// 4: SURFACE (the horizontal axes not closed while the position is lost).
    Surface = 4,
}

impl NavAction {
    /// By parameter value.
    pub const ALL: [NavAction; 5] = [
        NavAction::Disabled,
        NavAction::Warn,
        NavAction::Disarm,
        NavAction::Hold,
        NavAction::Surface,
    ];
    /// The names, in value order (the configuration's spelling).
    pub const NAMES: [&'static str; 5] = ["disabled", "warn", "disarm", "hold", "surface"];
}

/// What the depth failsafe does (FS_DEPTH_ACTION; `as u8` is the parameter's value).
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum DepthAction {
    /// 0: no failsafe (the texts still go out).
    Disabled = 0,
    /// 1: warn only; the mode is kept, its vertical axis not closed while the depth is
    /// lost (no vertical thrust: the vehicle's buoyancy takes it).
    Warn = 1,
    /// 2: disarm.
    Disarm = 2,
    /// 3: SURFACE, thrusting up open loop while the depth is lost.
    Surface = 3,
}

impl DepthAction {
    /// By parameter value.
    pub const ALL: [DepthAction; 4] = [
        DepthAction::Disabled,
        DepthAction::Warn,
        DepthAction::Disarm,
        DepthAction::Surface,
    ];
    /// The names, in value order (the configuration's spelling).
    pub const NAMES: [&'static str; 4] = ["disabled", "warn", "disarm", "surface"];
}
