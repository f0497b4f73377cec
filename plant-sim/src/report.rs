//! What the simulator process records: ground truth CSV, anomalies, the exit summary.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::Path;
use std::time::Duration;

use serde::Serialize;

use crate::battery::BatteryState;
use crate::sensors::SensorStats;
use crate::session::{Mode, Session, Stats, TruthRow};

/// Column names of the truth CSV.
pub const TRUTH_HEADER: &str = "t,x,y,z,psi,u,v,w,r,thrust_1,thrust_2,thrust_3,thrust_4,\
thrust_5,thrust_6,tau_d_x,tau_d_y,tau_d_z,tau_d_psi,battery_voltage,battery_current,\
battery_consumed,battery_energy,battery_soc";

/// Writes one truth row: time (s), true eta (m, rad), nu (m/s, rad/s), thrust produced
/// (N), external disturbance in the earth frame (N, N m), then the battery: terminal
/// voltage (V), current (A), charge consumed (mAh), energy consumed (J), state of
/// charge (0 to 1).
pub fn write_truth(w: &mut impl Write, row: &TruthRow) -> std::io::Result<()> {
    let (t, b) = (&row.plant, &row.battery);
    write!(w, "{}", t.t)?;
    for v in t
        .state
        .eta
        .iter()
        .chain(t.state.nu.iter())
        .chain(t.thrust.iter())
        .chain(t.disturbance.iter())
        .chain(&[b.voltage_v, b.current_a, b.consumed_mah, b.energy_j, b.soc])
    {
        write!(w, ",{v}")?;
    }
    writeln!(w)
}

/// Input the simulator had to ignore or repair, by kind.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Anomalies {
    /// Bytes that did not form a valid MAVLink frame of the common dialect (garbage,
    /// bad CRC, unknown message id, truncated frame).
    pub discarded_bytes: u64,
    /// Valid frames whose payload did not decode (e.g. an undefined enum value).
    pub undecodable: u64,
    /// Valid messages that are not for the simulator, by name.
    pub ignored: BTreeMap<String, u64>,
    /// Control values that were NaN or infinite (read as 0).
    pub controls_not_finite: u64,
    /// Control values outside [-1, 1] (clamped).
    pub controls_out_of_range: u64,
    #[serde(skip)]
    logged: BTreeSet<String>,
}

impl Anomalies {
    /// Returns true the first time `kind` is seen, so that each kind is logged once.
    pub fn first(&mut self, kind: &str) -> bool {
        self.logged.insert(kind.to_string())
    }

    /// Logs, once per kind, the controls the session ignored (or applied without the
    /// lockstep flag) between two snapshots of its counters.
    pub fn log_ignored_controls(&mut self, before: &Stats, after: &Stats) {
        for (changed, kind, what) in [
            (
                after.controls_stale > before.controls_stale,
                "stale",
                "controls older than the latest measurement ignored",
            ),
            (
                after.controls_unsolicited > before.controls_unsolicited,
                "unsolicited",
                "controls with no measurement awaiting an answer ignored",
            ),
            (
                after.controls_before_heartbeat > before.controls_before_heartbeat,
                "early",
                "controls before the client's HEARTBEAT ignored",
            ),
            (
                after.controls_without_lockstep_flag > before.controls_without_lockstep_flag,
                "no_lockstep",
                "controls without the lockstep flag while in lockstep (applied)",
            ),
        ] {
            if changed && self.first(kind) {
                tracing::warn!("{what} (logged once)");
            }
        }
    }
}

/// The JSON summary written at exit.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// `lockstep` or `realtime`.
    pub mode: String,
    /// Noise seed.
    pub seed: u64,
    /// Why the process ended: `finished`, `interrupted`.
    pub ended: String,
    /// Sensor periods simulated.
    pub steps: u64,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Wall time since start (s).
    pub wall_time_s: f64,
    /// Wall time while a client was running the simulation (s).
    pub running_wall_time_s: f64,
    /// Steps per second of running wall time.
    pub steps_per_second: f64,
    /// Achieved speed: simulated time per running wall time (1 = real time; the
    /// pacing's accuracy under `--speed`).
    pub speed: f64,
    /// Session counters.
    pub stats: Stats,
    /// Ignored and repaired input.
    pub anomalies: Anomalies,
    /// Final true pose `[x, y, z, psi]` (m, rad).
    pub final_eta: [f64; 4],
    /// Final true body velocity `[u, v, w, r]` (m/s, rad/s).
    pub final_nu: [f64; 4],
    /// Final battery state.
    pub final_battery: BatteryState,
    /// What the sensor suite produced and sent (absent without `[sensors]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensors: Option<SensorStats>,
}

impl Summary {
    /// The summary of `session` run in `mode` with noise `seed` on scenario `name`:
    /// `finished` (else interrupted), after `wall` since the start, `running` of it
    /// with a client.
    #[allow(clippy::too_many_arguments)]
    pub fn of(
        name: &str,
        mode: Mode,
        seed: u64,
        finished: bool,
        session: &Session,
        wall: Duration,
        running: Duration,
        anomalies: Anomalies,
    ) -> Summary {
        let state = session.plant().state();
        let running = running.as_secs_f64();
        let per_running = |v: f64| if running > 0.0 { v / running } else { 0.0 };
        Summary {
            scenario: name.to_string(),
            mode: match mode {
                Mode::Lockstep { .. } => "lockstep".into(),
                Mode::Realtime => "realtime".into(),
            },
            seed,
            ended: if finished { "finished" } else { "interrupted" }.into(),
            steps: session.steps(),
            sim_time_s: session.time(),
            wall_time_s: wall.as_secs_f64(),
            running_wall_time_s: running,
            steps_per_second: per_running(session.steps() as f64),
            speed: per_running(session.time()),
            stats: session.stats().clone(),
            anomalies,
            final_eta: [state.eta[0], state.eta[1], state.eta[2], state.eta[3]],
            final_nu: [state.nu[0], state.nu[1], state.nu[2], state.nu[3]],
            final_battery: session.battery(),
            sensors: session.sensors().map(|r| r.stats()),
        }
    }
}

/// Writes `bytes` to a temporary file beside `path`, then renames it into place.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
