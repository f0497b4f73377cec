//! How each parameter reads and writes its field of [`Settings`].

use control::ControllerConfig;
use control::config::{FilterConfig, LawConfig, ObserverConfig};

use super::super::config::GcsAction;
use super::{Binding, Faeso, Law, SCHEMES, Settings};

pub(super) fn scheme_index(s: &Settings) -> usize {
    SCHEMES
        .iter()
        .position(|n| *n == s.controllers[s.active].name)
        .unwrap_or(0)
}

pub(super) fn read(s: &Settings, b: Binding) -> f64 {
    let r = &s.reference;
    match b {
        Binding::Scheme => scheme_index(s) as f64,
        Binding::CtrlRate => s.control_rate_hz,
        Binding::Faeso(f) => s
            .controllers
            .iter()
            .find_map(|c| match c.observer {
                ObserverConfig::Faeso {
                    error,
                    bandwidth,
                    zeta,
                } => Some(match f {
                    Faeso::Err(i) => error[i],
                    Faeso::W(i) => bandwidth[i],
                    Faeso::Zeta => zeta,
                }),
                _ => None,
            })
            .unwrap_or(f64::NAN),
        Binding::Leso(name) => match s.scheme(name).map(|c| c.observer) {
            Some(ObserverConfig::Leso { bandwidth }) => bandwidth,
            _ => f64::NAN,
        },
        Binding::Law(name, f) => s.scheme(name).map_or(f64::NAN, |c| law_field(&c.law, f)),
        Binding::RefBw => r.bandwidth,
        Binding::RefSpeedXy => r.max_speed_xy,
        Binding::RefSpeedZ => r.max_speed_z,
        Binding::RefAccXy => r.max_accel_xy,
        Binding::RefAccZ => r.max_accel_z,
        Binding::RefJerk => r.max_jerk,
        Binding::RefYawRate => r.max_yaw_rate,
        Binding::RefYawAcc => r.max_yaw_accel,
        Binding::SpTimeout => s.setpoints.timeout,
        Binding::ManGain => s.manual.gain,
        Binding::ManTimeout => s.manual.timeout,
        Binding::FsPlant => s.failsafe.plant_timeout,
        Binding::FsGcsEnable => f64::from(u8::from(s.failsafe.gcs_enable)),
        Binding::FsGcsTimeout => s.failsafe.gcs_timeout,
        Binding::FsGcsAction => match s.failsafe.gcs_action {
            GcsAction::Surface => 1.0,
            GcsAction::Poshold => 2.0,
            GcsAction::Disarm => 3.0,
        },
        Binding::ArmConv => s.arming.converge_time,
        Binding::ArmInnov => s.arming.max_innovation,
        Binding::WpSpeed => s.mission.speed,
        Binding::WpRadius => s.mission.acceptance_radius,
        Binding::MaxDepth => s.mission.max_depth,
        Binding::MaxDistance => s.mission.max_distance,
        Binding::DepthMax => s.limits.max_depth,
        Binding::Nav(i) => s.gate.get(i),
        Binding::FdEnable => f64::from(u8::from(s.fdi.enabled)),
        Binding::FdRealloc => f64::from(u8::from(s.fdi.reallocate)),
        Binding::FdThresh => s.fdi.threshold,
        Binding::FdProbe => s.fdi.probe,
        Binding::FdReset => 0.0,
    }
}

pub(super) fn write(s: &mut Settings, b: Binding, v: f64) {
    let r = &mut s.reference;
    match b {
        Binding::Scheme => {}
        Binding::CtrlRate => s.control_rate_hz = v,
        Binding::Faeso(f) => {
            for c in &mut s.controllers {
                if let ObserverConfig::Faeso {
                    error,
                    bandwidth,
                    zeta,
                } = &mut c.observer
                {
                    match f {
                        Faeso::Err(i) => error[i] = v,
                        Faeso::W(i) => bandwidth[i] = v,
                        Faeso::Zeta => *zeta = v,
                    }
                }
            }
        }
        Binding::Leso(name) => {
            if let Some(ControllerConfig {
                observer: ObserverConfig::Leso { bandwidth },
                ..
            }) = s.scheme_mut(name)
            {
                *bandwidth = v;
            }
        }
        Binding::Law(name, f) => {
            if let Some(c) = s.scheme_mut(name) {
                set_law_field(&mut c.law, f, v);
            }
        }
        Binding::RefBw => r.bandwidth = v,
        Binding::RefSpeedXy => r.max_speed_xy = v,
        Binding::RefSpeedZ => r.max_speed_z = v,
        Binding::RefAccXy => r.max_accel_xy = v,
        Binding::RefAccZ => r.max_accel_z = v,
        Binding::RefJerk => r.max_jerk = v,
        Binding::RefYawRate => r.max_yaw_rate = v,
        Binding::RefYawAcc => r.max_yaw_accel = v,
        Binding::SpTimeout => s.setpoints.timeout = v,
        Binding::ManGain => s.manual.gain = v,
        Binding::ManTimeout => s.manual.timeout = v,
        Binding::FsPlant => s.failsafe.plant_timeout = v,
        Binding::FsGcsEnable => s.failsafe.gcs_enable = v != 0.0,
        Binding::FsGcsTimeout => s.failsafe.gcs_timeout = v,
        Binding::FsGcsAction => {
            s.failsafe.gcs_action = match v as i64 {
                1 => GcsAction::Surface,
                2 => GcsAction::Poshold,
                _ => GcsAction::Disarm,
            }
        }
        Binding::ArmConv => s.arming.converge_time = v,
        Binding::ArmInnov => s.arming.max_innovation = v,
        Binding::WpSpeed => s.mission.speed = v,
        Binding::WpRadius => s.mission.acceptance_radius = v,
        Binding::MaxDepth => s.mission.max_depth = v,
        Binding::MaxDistance => s.mission.max_distance = v,
        Binding::DepthMax => s.limits.max_depth = v,
        Binding::Nav(i) => s.gate.set(i, v),
        Binding::FdEnable => s.fdi.enabled = v != 0.0,
        Binding::FdRealloc => s.fdi.reallocate = v != 0.0,
        Binding::FdThresh => s.fdi.threshold = v,
        Binding::FdProbe => s.fdi.probe = v,
        Binding::FdReset => s.fdi.reset = v != 0.0,
    }
}

fn law_field(law: &LawConfig, f: Law) -> f64 {
    match (law, f) {
        (LawConfig::Dsc { k1, .. }, Law::K1(i))
        | (LawConfig::Stsmc { k1, .. }, Law::K1(i))
        | (LawConfig::Astsmc { k1, .. }, Law::K1(i)) => k1[i],
        (LawConfig::Dsc { k2, .. }, Law::K2(i)) | (LawConfig::Stsmc { k2, .. }, Law::K2(i)) => {
            k2[i]
        }
        (LawConfig::Stsmc { k3, .. }, Law::K3(i)) => k3[i],
        (LawConfig::Pd { kp, .. }, Law::Kp(i)) => kp[i],
        (LawConfig::Pd { kd, .. }, Law::Kd(i)) => kd[i],
        (
            LawConfig::Dsc {
                filter: FilterConfig::Fixed { rho },
                ..
            },
            Law::FilterRho,
        ) => *rho,
        (
            LawConfig::Dsc {
                filter: FilterConfig::Fuzzy { error, .. },
                ..
            },
            Law::FilterErr(i),
        ) => error[i],
        (
            LawConfig::Dsc {
                filter: FilterConfig::Fuzzy { rho, .. },
                ..
            },
            Law::FilterRhoRange(i),
        ) => rho[i],
        (LawConfig::Astsmc { omega, .. }, Law::Omega) => *omega,
        (LawConfig::Astsmc { gamma, .. }, Law::Gamma) => *gamma,
        (LawConfig::Astsmc { mu, .. }, Law::Mu) => *mu,
        (LawConfig::Astsmc { epsilon, .. }, Law::Epsilon) => *epsilon,
        (LawConfig::Astsmc { beta, .. }, Law::Beta) => *beta,
        (LawConfig::Astsmc { k_min, .. }, Law::KMin) => *k_min,
        (LawConfig::Astsmc { k2_initial, .. }, Law::K2Init) => *k2_initial,
        (LawConfig::Astsmc { eta, .. }, Law::Eta) => *eta,
        _ => f64::NAN,
    }
}

fn set_law_field(law: &mut LawConfig, f: Law, v: f64) {
    match (law, f) {
        (LawConfig::Dsc { k1, .. }, Law::K1(i))
        | (LawConfig::Stsmc { k1, .. }, Law::K1(i))
        | (LawConfig::Astsmc { k1, .. }, Law::K1(i)) => k1[i] = v,
        (LawConfig::Dsc { k2, .. }, Law::K2(i)) | (LawConfig::Stsmc { k2, .. }, Law::K2(i)) => {
            k2[i] = v
        }
        (LawConfig::Stsmc { k3, .. }, Law::K3(i)) => k3[i] = v,
        (LawConfig::Pd { kp, .. }, Law::Kp(i)) => kp[i] = v,
        (LawConfig::Pd { kd, .. }, Law::Kd(i)) => kd[i] = v,
        (
            LawConfig::Dsc {
                filter: FilterConfig::Fixed { rho },
                ..
            },
            Law::FilterRho,
        ) => *rho = v,
        (
            LawConfig::Dsc {
                filter: FilterConfig::Fuzzy { error, .. },
                ..
            },
            Law::FilterErr(i),
        ) => error[i] = v,
        (
            LawConfig::Dsc {
                filter: FilterConfig::Fuzzy { rho, .. },
                ..
            },
            Law::FilterRhoRange(i),
        ) => rho[i] = v,
        (LawConfig::Astsmc { omega, .. }, Law::Omega) => *omega = v,
        (LawConfig::Astsmc { gamma, .. }, Law::Gamma) => *gamma = v,
        (LawConfig::Astsmc { mu, .. }, Law::Mu) => *mu = v,
        (LawConfig::Astsmc { epsilon, .. }, Law::Epsilon) => *epsilon = v,
        (LawConfig::Astsmc { beta, .. }, Law::Beta) => *beta = v,
        (LawConfig::Astsmc { k_min, .. }, Law::KMin) => *k_min = v,
        (LawConfig::Astsmc { k2_initial, .. }, Law::K2Init) => *k2_initial = v,
        (LawConfig::Astsmc { eta, .. }, Law::Eta) => *eta = v,
        _ => {}
    }
}
