//! Telemetry streams and their rates (wall clock: rates are for ground stations and
//! people), each changeable with MAV_CMD_SET_MESSAGE_INTERVAL within bounds: HEARTBEAT
//! between 1 and 50 Hz and never off (ground stations time out without it), the
//! NAMED_VALUE_FLOAT group (21 messages a time) at most 10 Hz, every other stream at most
//! 200 Hz. What is sent on request (MAV_CMD_REQUEST_MESSAGE, PARAM_REQUEST_LIST) is sent
//! at most as often, so a flood of requests cannot multiply the output.

use std::time::Duration;

use model::Problems;

use super::config::TelemetrySection;

/// A periodic telemetry stream (its message id is `wire`'s).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// HEARTBEAT.
    Heartbeat,
    /// SYS_STATUS.
    SysStatus,
    /// ATTITUDE.
    Attitude,
    /// LOCAL_POSITION_NED.
    LocalPosition,
    /// SERVO_OUTPUT_RAW.
    ServoOutput,
    /// VFR_HUD.
    VfrHud,
    /// POSITION_TARGET_LOCAL_NED.
    PositionTarget,
    /// NAMED_VALUE_FLOAT: the group of per-channel and loop values.
    Named,
    /// MISSION_CURRENT.
    MissionCurrent,
    /// GLOBAL_POSITION_INT (sent once an origin is known).
    GlobalPosition,
    /// EXTENDED_SYS_STATE.
    ExtendedSysState,
    /// SYSTEM_TIME.
    SystemTime,
    /// BATTERY_STATUS (sent once the plant has reported its battery).
    Battery,
    /// HOME_POSITION (sent once home is set): QGroundControl never asks a Sub for it.
    Home,
    /// ESTIMATOR_STATUS (sent once the navigator has had a sensor sample).
    EstimatorStatus,
}

/// Number of streams.
const STREAMS: usize = Stream::ALL.len();

impl Stream {
    /// Every stream.
    pub const ALL: [Stream; 15] = [
        Stream::Heartbeat,
        Stream::SysStatus,
        Stream::Attitude,
        Stream::LocalPosition,
        Stream::ServoOutput,
        Stream::VfrHud,
        Stream::PositionTarget,
        Stream::Named,
        Stream::MissionCurrent,
        Stream::GlobalPosition,
        Stream::ExtendedSysState,
        Stream::SystemTime,
        Stream::Battery,
        Stream::Home,
        Stream::EstimatorStatus,
    ];

    fn index(self) -> usize {
        Stream::ALL.iter().position(|s| *s == self).expect("in ALL")
    }

    /// The highest rate the stream may be given (Hz).
    pub fn max_rate_hz(self) -> f64 {
        match self {
            Stream::Heartbeat => HEARTBEAT_HZ.1,
            Stream::Named => 10.0,
            _ => 200.0,
        }
    }
}

/// The rates HEARTBEAT may be given (Hz): never off, at least 1 Hz.
pub const HEARTBEAT_HZ: (f64, f64) = (1.0, 50.0);

/// The longest interval a stream other than HEARTBEAT may be given (us): an hour.
const MAX_INTERVAL_US: f64 = 3.6e9;

/// Why an interval was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadInterval(pub String);

/// Slots of [`OnDemand`]: one per stream, then AUTOPILOT_VERSION, the origin, the
/// parameter list and PROTOCOL_VERSION.
const ON_DEMAND_SLOTS: usize = Stream::ALL.len() + 4;

/// Something sent on request, at most once per its gap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnDemand {
    /// A stream's message (MAV_CMD_REQUEST_MESSAGE): at most at its highest rate.
    Stream(Stream),
    /// AUTOPILOT_VERSION: at most 50 Hz.
    Version,
    /// GPS_GLOBAL_ORIGIN: at most 50 Hz.
    Origin,
    /// The whole parameter list (PARAM_REQUEST_LIST): at most once a second.
    ParamList,
    /// PROTOCOL_VERSION: at most 50 Hz.
    ProtocolVersion,
}

impl OnDemand {
    fn slot(self) -> usize {
        match self {
            OnDemand::Stream(s) => s.index(),
            OnDemand::Version => Stream::ALL.len(),
            OnDemand::Origin => Stream::ALL.len() + 1,
            OnDemand::ParamList => Stream::ALL.len() + 2,
            OnDemand::ProtocolVersion => Stream::ALL.len() + 3,
        }
    }

    /// The shortest time between two sends.
    pub fn gap(self) -> Duration {
        match self {
            OnDemand::Stream(s) => Duration::from_secs_f64(1.0 / s.max_rate_hz()),
            OnDemand::Version | OnDemand::Origin | OnDemand::ProtocolVersion => {
                Duration::from_millis(20)
            }
            OnDemand::ParamList => Duration::from_secs(1),
        }
    }
}

/// Checks the configured rates against the bounds.
pub fn check_rates(p: &mut Problems, t: &TelemetrySection) {
    let (lo, hi) = HEARTBEAT_HZ;
    p.range("telemetry.heartbeat", t.heartbeat, lo, hi);
    for (f, v, s) in [
        ("sys_status", t.sys_status, Stream::SysStatus),
        ("attitude", t.attitude, Stream::Attitude),
        (
            "local_position_ned",
            t.local_position_ned,
            Stream::LocalPosition,
        ),
        ("vfr_hud", t.vfr_hud, Stream::VfrHud),
        ("servo_output_raw", t.servo_output_raw, Stream::ServoOutput),
        (
            "position_target_local_ned",
            t.position_target_local_ned,
            Stream::PositionTarget,
        ),
        ("named_value_float", t.named_value_float, Stream::Named),
        ("mission_current", t.mission_current, Stream::MissionCurrent),
        (
            "global_position_int",
            t.global_position_int,
            Stream::GlobalPosition,
        ),
        (
            "extended_sys_state",
            t.extended_sys_state,
            Stream::ExtendedSysState,
        ),
        ("system_time", t.system_time, Stream::SystemTime),
        ("battery_status", t.battery_status, Stream::Battery),
        ("home_position", t.home_position, Stream::Home),
        (
            "estimator_status",
            t.estimator_status,
            Stream::EstimatorStatus,
        ),
    ] {
        p.range(format!("telemetry.{f}"), v, 0.0, s.max_rate_hz());
    }
}

/// Named timers, one per stream.
#[derive(Debug, Clone)]
pub struct Scheduler {
    default: [Option<Duration>; STREAMS],
    interval: [Option<Duration>; STREAMS],
    next: [Option<Duration>; STREAMS],
    sent_on_demand: [Option<Duration>; ON_DEMAND_SLOTS],
}

fn period(hz: f64) -> Option<Duration> {
    (hz > 0.0).then(|| Duration::from_secs_f64(1.0 / hz))
}

impl Scheduler {
    /// Streams at the configured rates, the first of each due at `now`.
    pub fn new(rates: &TelemetrySection, now: Duration) -> Self {
        let default = [
            period(rates.heartbeat),
            period(rates.sys_status),
            period(rates.attitude),
            period(rates.local_position_ned),
            period(rates.servo_output_raw),
            period(rates.vfr_hud),
            period(rates.position_target_local_ned),
            period(rates.named_value_float),
            period(rates.mission_current),
            period(rates.global_position_int),
            period(rates.extended_sys_state),
            period(rates.system_time),
            period(rates.battery_status),
            period(rates.home_position),
            period(rates.estimator_status),
        ];
        Scheduler {
            default,
            interval: default,
            next: default.map(|d| d.map(|_| now)),
            sent_on_demand: [None; ON_DEMAND_SLOTS],
        }
    }

    /// Whether `what` may be sent at `now` (then recorded as sent); `Err` gives the time
    /// since the last send when it came too soon.
    pub fn on_demand(&mut self, what: OnDemand, now: Duration) -> Result<(), Duration> {
        let slot = &mut self.sent_on_demand[what.slot()];
        if let Some(at) = *slot {
            let since = now.saturating_sub(at);
            if since < what.gap() {
                return Err(since);
            }
        }
        *slot = Some(now);
        Ok(())
    }

    /// MAV_CMD_SET_MESSAGE_INTERVAL: `interval_us` -1 stops, 0 restores the default,
    /// a positive value sets the period (us): HEARTBEAT 20 ms..1 s and never off, the
    /// others from their highest rate down to once an hour. Unchanged on error.
    pub fn set_interval(
        &mut self,
        s: Stream,
        interval_us: f64,
        now: Duration,
    ) -> Result<(), BadInterval> {
        let i = s.index();
        let min_us = 1e6 / s.max_rate_hz();
        let max_us = if s == Stream::Heartbeat {
            1e6 / HEARTBEAT_HZ.0
        } else {
            MAX_INTERVAL_US
        };
        let interval = if interval_us == -1.0 && s != Stream::Heartbeat {
            None
        } else if interval_us == 0.0 {
            self.default[i]
        } else if interval_us.is_finite() && (min_us..=max_us).contains(&interval_us) {
            Some(Duration::from_secs_f64(interval_us * 1e-6))
        } else {
            let off = if s == Stream::Heartbeat {
                "HEARTBEAT is never off"
            } else {
                "-1 off"
            };
            return Err(BadInterval(format!(
                "{interval_us} us: {} us..{} us, 0 default; {off}",
                min_us, max_us
            )));
        };
        self.interval[i] = interval;
        self.next[i] = interval.map(|_| now);
        Ok(())
    }

    /// The current interval of a stream (None = off).
    pub fn interval(&self, s: Stream) -> Option<Duration> {
        self.interval[s.index()]
    }

    /// Streams due at `now`, each rescheduled one interval later (or from now, if it
    /// fell more than an interval behind).
    pub fn due(&mut self, now: Duration) -> impl Iterator<Item = Stream> + use<> {
        let mut out = [None; STREAMS];
        for (i, s) in Stream::ALL.into_iter().enumerate() {
            if let (Some(next), Some(iv)) = (self.next[i], self.interval[i]) {
                if next <= now {
                    let mut n = next + iv;
                    if n <= now {
                        n = now + iv;
                    }
                    self.next[i] = Some(n);
                    out[i] = Some(s);
                }
            }
        }
        out.into_iter().flatten()
    }

    /// The earliest next deadline.
    pub fn next_deadline(&self) -> Option<Duration> {
        self.next.iter().flatten().min().copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rates() -> TelemetrySection {
        TelemetrySection {
            heartbeat: 1.0,
            sys_status: 1.0,
            attitude: 10.0,
            local_position_ned: 10.0,
            vfr_hud: 4.0,
            servo_output_raw: 4.0,
            position_target_local_ned: 4.0,
            named_value_float: 0.0,
            mission_current: 1.0,
            global_position_int: 0.0,
            extended_sys_state: 0.0,
            system_time: 0.0,
            battery_status: 0.0,
            home_position: 0.0,
            estimator_status: 0.0,
        }
    }

    #[test]
    fn streams_follow_their_intervals() {
        let mut s = Scheduler::new(&rates(), Duration::ZERO);
        assert_eq!(
            s.due(Duration::ZERO).count(),
            8,
            "all but the disabled one at start"
        );
        assert_eq!(s.next_deadline(), Some(Duration::from_millis(100)));
        let due: Vec<Stream> = s.due(Duration::from_millis(100)).collect();
        assert_eq!(due, vec![Stream::Attitude, Stream::LocalPosition]);
        s.set_interval(Stream::Heartbeat, 200_000.0, Duration::from_millis(100))
            .unwrap();
        assert!(
            s.due(Duration::from_millis(100))
                .any(|x| x == Stream::Heartbeat)
        );
        s.set_interval(Stream::Attitude, -1.0, Duration::ZERO)
            .unwrap();
        assert_eq!(s.interval(Stream::Attitude), None);
        s.set_interval(Stream::Attitude, 0.0, Duration::ZERO)
            .unwrap();
        assert_eq!(
            s.interval(Stream::Attitude),
            Some(Duration::from_millis(100))
        );
        assert!(
            s.set_interval(Stream::Attitude, 5.0, Duration::ZERO)
                .is_err()
        );
        assert!(
            s.set_interval(Stream::Attitude, 4_999.0, Duration::ZERO)
                .is_err()
        );
        assert!(
            s.set_interval(Stream::Attitude, f64::NAN, Duration::ZERO)
                .is_err()
        );
        s.set_interval(Stream::Attitude, 5_000.0, Duration::ZERO)
            .unwrap();
        for bad in [-1.0, 100.0, 19_999.0, 1_000_001.0] {
            assert!(
                s.set_interval(Stream::Heartbeat, bad, Duration::ZERO)
                    .is_err(),
                "{bad}"
            );
        }
        assert_eq!(
            s.interval(Stream::Heartbeat),
            Some(Duration::from_millis(200)),
            "unchanged by the refusals"
        );
        assert!(
            s.set_interval(Stream::Named, 50_000.0, Duration::ZERO)
                .is_err()
        );
    }

    #[test]
    fn requests_are_answered_at_most_at_the_highest_rate() {
        let mut s = Scheduler::new(&rates(), Duration::ZERO);
        let named = OnDemand::Stream(Stream::Named);
        let t = Duration::from_secs(1);
        assert_eq!(s.on_demand(named, t), Ok(()));
        assert_eq!(
            s.on_demand(named, t + Duration::from_millis(50)),
            Err(Duration::from_millis(50))
        );
        assert_eq!(s.on_demand(OnDemand::Version, t), Ok(()), "each its own");
        assert_eq!(s.on_demand(named, t + Duration::from_millis(100)), Ok(()));
        assert_eq!(s.on_demand(OnDemand::ParamList, t), Ok(()));
        assert!(
            s.on_demand(OnDemand::ParamList, t + Duration::from_millis(900))
                .is_err()
        );
    }
}
