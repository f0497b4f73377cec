//! The constant lists of `param_table.rs`: the parameter order ground stations
//! cache, and the fault detector's keys that have no parameter.

/// Keys of `config/fdi.toml` without a parameter: they shape the detector (its window,
/// observer and statistics), which is built once at start.
pub const FDI_FIXED: [&str; 22] = [
    "observer_bandwidth",
    "sample_period",
    "window",
    "min_lag",
    "max_lag",
    "sigma",
    "sigma_time",
    "noise_time",
    "noise_margin",
    "cascade_time",
    "degree",
    "model_error_term",
    "consistency",
    "min_change",
    "confirm",
    "dead_below",
    "separation",
    "ambiguity",
    "settle",
    "warmup",
    "probe_frequency",
    "resolve_time",
];

/// The parameters of the shipped configuration in index order: ground stations cache
/// by index, so this order is kept.
#[rustfmt::skip]
pub const ORDER: [&str; 116] = [
    "CTRL_SCHEME", "CTRL_RATE_HZ",
    "FAESO_EY_MIN", "FAESO_EY_MAX", "FAESO_W_MIN", "FAESO_W_MAX", "FAESO_ZETA",
    "FADSC_K1_X", "FADSC_K1_Y", "FADSC_K1_Z", "FADSC_K1_PSI",
    "FADSC_K2_X", "FADSC_K2_Y", "FADSC_K2_Z", "FADSC_K2_PSI",
    "FADSC_ES_MIN", "FADSC_ES_MAX", "FADSC_RHO_MIN", "FADSC_RHO_MAX",
    "DSC_K1_X", "DSC_K1_Y", "DSC_K1_Z", "DSC_K1_PSI",
    "DSC_K2_X", "DSC_K2_Y", "DSC_K2_Z", "DSC_K2_PSI", "DSC_RHO", "DSC_ESO_W",
    "STSMC_K1_X", "STSMC_K1_Y", "STSMC_K1_Z", "STSMC_K1_PSI",
    "STSMC_K2_X", "STSMC_K2_Y", "STSMC_K2_Z", "STSMC_K2_PSI",
    "STSMC_K3_X", "STSMC_K3_Y", "STSMC_K3_Z", "STSMC_K3_PSI",
    "ASTSMC_K1_X", "ASTSMC_K1_Y", "ASTSMC_K1_Z", "ASTSMC_K1_PSI",
    "ASTSMC_OMEGA", "ASTSMC_GAMMA", "ASTSMC_MU", "ASTSMC_EPS", "ASTSMC_BETA",
    "ASTSMC_KMIN", "ASTSMC_K2_INIT", "ASTSMC_ETA",
    "PD_KP_X", "PD_KP_Y", "PD_KP_Z", "PD_KP_PSI", "PD_KD_X", "PD_KD_Y", "PD_KD_Z", "PD_KD_PSI",
    "REF_BW", "REF_VEL_XY", "REF_VEL_Z", "REF_ACC_XY", "REF_ACC_Z", "REF_JERK",
    "REF_YAW_RATE", "REF_YAW_ACC", "SP_TIMEOUT", "MAN_GAIN", "MAN_TIMEOUT",
    "FS_PLANT_TIMEOUT", "FS_GCS_TIMEOUT", "ARM_CONV_TIME", "ARM_MAX_INNOV",
    "WP_SPEED", "WP_RADIUS", "WP_TURN_FIRST", "MIS_MAX_DEPTH", "MIS_MAX_DIST", "DEPTH_MAX",
    "FD_THRESH", "FD_PROBE",
    "NAV_GATE_SIGMAS", "NAV_GATE_POS", "NAV_GATE_YAW", "NAV_MAX_DT", "NAV_PERSIST", "NAV_TIMEOUT",
    "FS_GCS_ENABLE", "FS_GCS_ACTION", "FD_ENABLE", "FD_REALLOC", "FD_RESET",
    "BATT_CAPACITY", "BATT_LOW_VOLT", "BATT_CRT_VOLT", "BATT_LOW_TIMER", "BATT_LOW_MAH",
    "BATT_CRT_MAH", "BATT_FS_LOW_ACT", "BATT_FS_CRT_ACT", "BATT_VOLT_WIN", "BATT_LOST_TIME",
    "SYSID_MYGCS", "SYSID_ENFORCE",
    "PILOT_SPEED_UP", "PILOT_SPEED_DN", "PILOT_SPEED", "PILOT_ACCEL_Z", "ACRO_YAW_P", "THR_DZ",
    "FS_EKF_ACTION", "FS_EKF_THRESH", "FS_DEPTH_ACTION",
];
