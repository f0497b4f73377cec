//! The daemon's I/O edge: the core task owns the [`Autopilot`] and the plant link (so
//! a measurement is answered without a hop between tasks), receives ground-station
//! events from the link tasks, and routes what the core sends.

use std::collections::HashMap;
use std::future::Future;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use link::{Address, resolve};
use mavlink::AsyncMavlinkReader;
use mavlink::dialects::common::{self as mav, MavMessage};
use mavlink::error::MessageReadError;
use tokio::io::AsyncWriteExt;
use tokio::net::tcp::{OwnedReadHalf, OwnedWriteHalf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::mpsc;
use tracing::{info, warn};

use super::bridge::{self, Out};
use super::config::DaemonConfig;
use super::core::{Autopilot, Dest, LinkId};
use super::links::{self, Ids, Inbound};
use super::persist;
use super::stats::LoopReport;

/// How the daemon runs (command-line overrides of the configuration).
#[derive(Debug, Clone)]
pub struct Options {
    /// Plant link.
    pub plant: String,
    /// Ground-station links.
    pub gcs: Vec<String>,
    /// Persisted parameters live here.
    pub state_dir: PathBuf,
    /// Write loop statistics (JSON) here at exit.
    pub stats: Option<PathBuf>,
    /// Preload this mission file (`.waypoints` or `.plan`), replacing the stored one.
    pub mission: Option<PathBuf>,
}

struct Plant {
    reader: AsyncMavlinkReader<OwnedReadHalf>,
    writer: OwnedWriteHalf,
}

struct Encoder {
    system_id: u8,
    component_id: u8,
    seq: HashMap<Option<LinkId>, u8>,
}

impl Encoder {
    fn frame(&mut self, link: Option<LinkId>, msg: &MavMessage) -> Vec<u8> {
        let seq = self.seq.entry(link).or_insert(0);
        let f = link::frame(self.system_id, self.component_id, *seq, msg);
        *seq = seq.wrapping_add(1);
        f
    }
}

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(mav::HEARTBEAT_DATA {
        mavtype: mav::MavType::MAV_TYPE_SUBMARINE,
        autopilot: mav::MavAutopilot::MAV_AUTOPILOT_GENERIC,
        mavlink_version: 3,
        ..Default::default()
    })
}

async fn connect_plant(addr: &Address) -> std::io::Result<TcpStream> {
    match addr {
        Address::TcpOut(a) => TcpStream::connect(resolve(a)?).await,
        Address::TcpIn(a) => {
            let l = TcpListener::bind(resolve(a)?).await?;
            Ok(l.accept().await?.0)
        }
        _ => Err(std::io::Error::other(
            "the plant link must be tcpout: or tcpin:",
        )),
    }
}

/// Runs the daemon until `shutdown` completes. `ready` receives each `listening on ...`
/// line as sockets are bound.
pub async fn run(
    cfg: DaemonConfig,
    opts: Options,
    shutdown: impl Future<Output = ()>,
    ready: mpsc::UnboundedSender<String>,
) -> anyhow::Result<LoopReport> {
    let start = Instant::now();
    let mut ap = Autopilot::new(&cfg, Duration::ZERO);
    match persist::load_params(&opts.state_dir) {
        Ok(values) => {
            let refused = ap.load_params(&values);
            if !values.is_empty() {
                info!(
                    "parameters restored from {} ({} values{})",
                    persist::params_file(&opts.state_dir).display(),
                    values.len(),
                    if refused.is_empty() {
                        String::new()
                    } else {
                        format!(", refused: {refused:?}")
                    }
                );
            }
        }
        Err(e) => warn!("persisted parameters not loaded: {e}"),
    }
    restore_mission(&mut ap, &opts)?;
    let params_writer = persist::ParamWriter::new(opts.state_dir.clone());
    let plant_addr: Address = opts.plant.parse().map_err(anyhow::Error::msg)?;
    let (core_tx, mut core_rx) = mpsc::channel::<Inbound>(links::QUEUE);
    let ids = Ids::default();
    for g in &opts.gcs {
        let addr: Address = g.parse().map_err(anyhow::Error::msg)?;
        let (ids, core_tx, ready) = (ids.clone(), core_tx.clone(), ready.clone());
        let name = g.clone();
        tokio::spawn(async move {
            if let Err(e) = links::gcs(addr, ids, core_tx, ready).await {
                warn!("GCS link {name}: {e}");
            }
        });
    }
    let mut enc = Encoder {
        system_id: cfg.file.mavlink.system_id,
        component_id: cfg.file.mavlink.component_id,
        seq: HashMap::new(),
    };
    let mut gcs_links: HashMap<LinkId, mpsc::Sender<Vec<u8>>> = HashMap::new();
    let mut plant: Option<Plant> = None;
    // Connection attempts run in their own task: a connect cancelled half-way by another
    // event would open and drop a TCP connection.
    let (conn_tx, mut conn_rx) = mpsc::channel::<TcpStream>(1);
    let connector = |delay: Duration| {
        let (addr, tx) = (plant_addr.clone(), conn_tx.clone());
        tokio::spawn(async move {
            tokio::time::sleep(delay).await;
            loop {
                match connect_plant(&addr).await {
                    Ok(s) => {
                        let _ = tx.send(s).await;
                        return;
                    }
                    Err(_) => tokio::time::sleep(Duration::from_millis(200)).await,
                }
            }
        })
    };
    connector(Duration::ZERO);
    let mut plant_heartbeat = tokio::time::interval(Duration::from_secs(1));
    let mut last_step: Option<Instant> = None;
    let lockstep = cfg.file.links.lockstep;
    let mut dropped: u64 = 0;
    tokio::pin!(shutdown);
    info!(plant = %opts.plant, gcs = ?opts.gcs, "autopilot running");

    loop {
        let now = start.elapsed();
        let deadline = ap
            .poll_timeout()
            .map_or(now + Duration::from_secs(1), |d| d.max(now));
        let wake = tokio::time::Instant::from_std(start + deadline);
        tokio::select! {
            biased;
            _ = &mut shutdown => break,
            r = async {
                match plant.as_mut() {
                    Some(p) => p.reader.read_any_message::<MavMessage>().await,
                    None => std::future::pending().await,
                }
            } => {
                match r {
                    Ok((_, MavMessage::ODOMETRY(o))) => {
                        let received = Instant::now();
                        let act = match bridge::measurement(&o) {
                            Ok(m) => ap.handle_measurement(&m, start.elapsed()),
                            Err(e) => ap.handle_bad_measurement(e, o.time_usec),
                        };
                        if let Some(act) = act {
                            let frame = enc.frame(None, &bridge::actuator_controls(&act));
                            let p = plant.as_mut().expect("reading from it");
                            if p.writer.write_all(&frame).await.is_err() {
                                plant = None;
                                connector(Duration::from_millis(200));
                            }
                            let done = Instant::now();
                            ap.stats.latency.record((done - received).as_secs_f64() * 1e6);
                            ap.stats.steps += 1;
                            if !lockstep {
                                if let Some(prev) = last_step {
                                    let nominal = 1.0 / ap.settings_control_rate();
                                    let period = (received - prev).as_secs_f64();
                                    ap.stats.jitter.record((period - nominal).abs() * 1e6);
                                }
                                last_step = Some(received);
                            }
                        }
                    }
                    Ok(_) => {}
                    Err(MessageReadError::Parse(_)) => {}
                    Err(MessageReadError::Io(e)) => {
                        warn!("plant link closed: {e}");
                        plant = None;
                        connector(Duration::from_millis(200));
                    }
                }
            }
            ev = core_rx.recv() => {
                match ev {
                    Some(Inbound::Opened { link, tx, name }) => {
                        info!("GCS link {name} up (id {link})");
                        gcs_links.insert(link, tx);
                    }
                    Some(Inbound::Closed { link }) => {
                        gcs_links.remove(&link);
                    }
                    Some(Inbound::Frame { link, header, msg }) => {
                        let source = (header.system_id as u8, header.component_id);
                        if let Some(input) = bridge::inbound(&msg, enc.system_id, enc.component_id) {
                            ap.handle_gcs(link, source, input, start.elapsed());
                        }
                    }
                    Some(Inbound::Undecodable { .. }) => {}
                    None => break,
                }
            }
            Some(stream) = conn_rx.recv() => {
                let _ = stream.set_nodelay(true);
                let (r, mut w) = stream.into_split();
                let hb = enc.frame(None, &heartbeat());
                if w.write_all(&hb).await.is_ok() {
                    info!("plant link up");
                    plant = Some(Plant { reader: AsyncMavlinkReader::new(r), writer: w });
                } else {
                    connector(Duration::from_millis(200));
                }
            }
            _ = plant_heartbeat.tick() => {
                if let Some(p) = plant.as_mut() {
                    let hb = enc.frame(None, &heartbeat());
                    if p.writer.write_all(&hb).await.is_err() {
                        plant = None;
                        connector(Duration::from_millis(200));
                    }
                }
            }
            _ = tokio::time::sleep_until(wake) => {}
        }
        let now = start.elapsed();
        if ap.poll_timeout().is_some_and(|d| d <= now) {
            ap.handle_timeout(now);
        }
        // A new mission is on disk before its MISSION_ACK goes out (missions change
        // rarely; the write takes milliseconds).
        if let Some(stored) = ap.poll_persist_mission() {
            if let Err(e) = persist::save_mission(&opts.state_dir, &stored) {
                ap.say(
                    bridge::Severity::Error,
                    format!("Mission not saved ({e}): kept in memory only"),
                );
            }
        }
        while let Some((dest, out)) = ap.poll_transmit() {
            route(&mut enc, &gcs_links, dest, &out, &mut dropped);
        }
        if let Some(values) = ap.poll_persist() {
            params_writer.save(values);
        }
    }
    drop(params_writer);
    let report = ap.stats.report();
    info!(?report, dropped, "autopilot stopping");
    if let Some(p) = &opts.stats {
        let json = serde_json::to_string_pretty(&report)? + "\n";
        persist::write_atomic(p, json.as_bytes())?;
    }
    Ok(report)
}

/// The persisted mission, then the `--mission` file over it.
fn restore_mission(ap: &mut Autopilot, opts: &Options) -> anyhow::Result<()> {
    match persist::load_mission(&opts.state_dir) {
        Ok(Some(stored)) => {
            let n = stored.mission.items.len();
            match ap.restore_mission(stored) {
                Ok(()) => info!(
                    "mission restored from {} ({n} items)",
                    persist::mission_file(&opts.state_dir).display()
                ),
                Err(e) => warn!("persisted mission not restored: {e}"),
            }
        }
        Ok(None) => {}
        Err(e) => warn!("persisted mission not loaded: {e}"),
    }
    if let Some(path) = &opts.mission {
        let loaded = mission::files::load(path)?;
        let n = loaded.items.len();
        ap.load_mission(loaded.items, loaded.home)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        info!("mission loaded from {} ({n} items)", path.display());
    }
    Ok(())
}

fn route(
    enc: &mut Encoder,
    links: &HashMap<LinkId, mpsc::Sender<Vec<u8>>>,
    dest: Dest,
    out: &Out,
    dropped: &mut u64,
) {
    for msg in bridge::outbound(out) {
        let mut send = |id: LinkId, tx: &mpsc::Sender<Vec<u8>>| {
            if tx.try_send(enc.frame(Some(id), &msg)).is_err() {
                *dropped += 1;
            }
        };
        match dest {
            Dest::AllGcs => {
                for (id, tx) in links {
                    send(*id, tx);
                }
            }
            Dest::Link(id) => {
                if let Some(tx) = links.get(&id) {
                    send(id, tx);
                }
            }
        }
    }
}
