//! The daemon's I/O edge: the core task owns the [`Autopilot`] and the plant link (so
//! a measurement is answered without a hop between tasks), receives ground-station
//! events from the link tasks, and routes what the core sends. [`run`] is one loop
//! over the events, each handled by a small named handler of the task's state. Not in
//! lockstep the same state and handlers run on a real-time thread instead, stepped at
//! absolute deadlines (`clocked`).

use std::collections::HashMap;
use std::future::Future;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use mavlink::dialects::common::{self as mav, MavMessage};
use tokio::sync::mpsc;
use tracing::{info, warn};

use super::config::DaemonConfig;
use super::core::Autopilot;
use super::io::{Actuation, Dest, LinkId, Out};
use super::link_guard::Signer;
use super::link_spec::GcsLink;
use super::links::{self, Ids, Inbound};
use super::persist;
use super::plant::{PlantEvent, PlantLink};
use super::signing::Counters;
use super::stats::LoopReport;
use super::tlog::{Tlog, TlogLimits};
use super::wire::outbound::Frame;
use super::wire::{self, Convention, inbound, outbound, raw, sensors, station};

mod clocked;
mod restore;

use restore::{restore_mission, restore_params};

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

struct Encoder {
    system_id: u8,
    component_id: u8,
    seq: HashMap<Option<LinkId>, u8>,
}

impl Encoder {
    /// One frame for `link` (`None`: the plant), with that link's sequence number.
    fn frame(&mut self, link: Option<LinkId>, msg: &MavMessage) -> Vec<u8> {
        let seq = self.next_seq(link);
        link::frame(self.system_id, self.component_id, seq, msg)
    }

    /// One frame of an output's message for `link`, either kind.
    fn encode(&mut self, link: Option<LinkId>, f: &Frame) -> Vec<u8> {
        match f {
            Frame::Message(m) => self.frame(link, m),
            Frame::Ack(ack) => {
                let seq = self.next_seq(link);
                link::frame_of(self.system_id, self.component_id, seq, ack)
            }
        }
    }

    fn next_seq(&mut self, link: Option<LinkId>) -> u8 {
        let seq = self.seq.entry(link).or_insert(0);
        let s = *seq;
        *seq = seq.wrapping_add(1);
        s
    }
}

/// A ground-station link as the core task sees it: where its frames go and how it
/// speaks.
struct GcsPort {
    tx: mpsc::Sender<Vec<u8>>,
    convention: Convention,
}

/// The core task's state: the core, the links, the files, the loop's timing.
struct Daemon {
    start: Instant,
    ap: Autopilot,
    enc: Encoder,
    plant: PlantLink,
    gcs: HashMap<LinkId, GcsPort>,
    params_writer: persist::ParamWriter,
    /// Every frame to and from ground stations (None: the log could not be opened).
    tlog: Option<Tlog>,
    state_dir: PathBuf,
    lockstep: bool,
    last_step: Option<Instant>,
    /// Frames dropped for a slow ground-station link.
    dropped: u64,
}

/// Runs the daemon until `shutdown` completes. `ready` receives each `listening on ...`
/// line as sockets are bound.
pub async fn run(
    cfg: DaemonConfig,
    opts: Options,
    shutdown: impl Future<Output = ()>,
    ready: mpsc::UnboundedSender<String>,
) -> anyhow::Result<LoopReport> {
    let swept = persist::prepare_state_dir(&opts.state_dir).with_context(|| {
        format!(
            "state directory {} cannot be written (--state-dir chooses another)",
            opts.state_dir.display()
        )
    })?;
    for f in swept {
        info!("removed {}, left by an interrupted write", f.display());
    }
    let signer = Signer::start(&opts.state_dir, cfg.file.mavlink.system_id)
        .map_err(|e| anyhow::anyhow!("MAVLink signing: {e}"))?;
    let mut ap = Autopilot::new(&cfg, Duration::ZERO);
    ap.set_unix_epoch(unix_us());
    restore_params(&mut ap, &opts);
    restore_mission(&mut ap, &opts)?;
    let plant = PlantLink::open(opts.plant.parse().map_err(anyhow::Error::msg)?)?;
    let (gcs_tx, mut gcs_rx) = mpsc::channel::<Inbound>(links::QUEUE);
    let ids = Ids::default();
    for g in &opts.gcs {
        let spec: GcsLink = g
            .parse()
            .map_err(|e: String| anyhow::anyhow!("GCS link {g}: {e}"))?;
        let bound = links::bind(&spec.address)
            .await
            .with_context(|| format!("GCS link {g}"))?;
        let (ids, gcs_tx, ready) = (ids.clone(), gcs_tx.clone(), ready.clone());
        let (name, signer) = (g.clone(), signer.clone());
        tokio::spawn(async move {
            let options = spec.options;
            if let Err(e) = links::serve(bound, options, ids, signer, gcs_tx, ready).await {
                warn!("GCS link {name}: {e}");
            }
        });
    }
    // The parameter writer's outcomes: a PARAM_SET is confirmed once on disk.
    let (written_tx, mut written_rx) = mpsc::unbounded_channel();
    let mut d = Daemon {
        start: Instant::now(),
        ap,
        enc: Encoder {
            system_id: cfg.file.mavlink.system_id,
            component_id: cfg.file.mavlink.component_id,
            seq: HashMap::new(),
        },
        plant,
        gcs: HashMap::new(),
        params_writer: persist::ParamWriter::new(opts.state_dir.clone(), written_tx),
        tlog: match Tlog::open(&opts.state_dir, TlogLimits::default()) {
            Ok(t) => {
                info!("telemetry log {}", t.path().display());
                Some(t)
            }
            Err(e) => {
                warn!("no telemetry log in {}: {e}", opts.state_dir.display());
                None
            }
        },
        state_dir: opts.state_dir.clone(),
        lockstep: cfg.file.links.lockstep,
        last_step: None,
        dropped: 0,
    };
    if !d.lockstep {
        let realtime = cfg.file.realtime;
        let d = clocked::run(d, gcs_rx, written_rx, shutdown, realtime).await?;
        return stop(d, &opts, &signer).await;
    }
    let mut plant_heartbeat = tokio::time::interval(Duration::from_secs(1));
    tokio::pin!(shutdown);
    info!(plant = %opts.plant, gcs = ?opts.gcs, "autopilot running");
    loop {
        let wake = d.wake();
        tokio::select! {
            biased;
            _ = &mut shutdown => break,
            ev = d.plant.next() => d.on_plant(ev).await,
            ev = gcs_rx.recv() => match ev {
                Some(ev) => d.on_gcs(ev),
                None => break,
            },
            _ = plant_heartbeat.tick() => d.on_heartbeat_tick().await,
            Some((generation, result)) = written_rx.recv() => {
                d.ap.handle_persisted(generation, result);
            }
            _ = tokio::time::sleep_until(wake) => {}
        }
        d.after_event();
        d.flush_plant().await;
    }
    stop(d, &opts, &signer).await
}

/// A clean stop: the signing timestamps saved, marked clean, then [`Daemon::finish`].
async fn stop(d: Daemon, opts: &Options, signer: &Signer) -> anyhow::Result<LoopReport> {
    signer.save(true).await;
    let counters = signer.shared.lock().counters();
    d.finish(opts, counters)
}

impl Daemon {
    /// When the core next needs [`Autopilot::handle_timeout`] (at the latest in 1 s).
    fn wake(&self) -> tokio::time::Instant {
        let now = self.start.elapsed();
        let deadline = self
            .ap
            .poll_timeout()
            .map_or(now + Duration::from_secs(1), |d| d.max(now));
        tokio::time::Instant::from_std(self.start + deadline)
    }

    /// What the plant link brings: a measurement (ODOMETRY, or a HIL_SENSOR tick) is
    /// answered at once; the DVL and the fixes go to the navigator.
    async fn on_plant(&mut self, ev: PlantEvent) {
        let o = match ev {
            PlantEvent::Message(MavMessage::ODOMETRY(o)) => o,
            PlantEvent::Message(MavMessage::HIL_SENSOR(h)) => {
                let received = Instant::now();
                let tick = sensors::tick(&h);
                let act = self.ap.handle_sensor_tick(&tick, self.start.elapsed());
                return self.answer(act, received).await;
            }
            PlantEvent::Message(MavMessage::VISION_SPEED_ESTIMATE(v)) => {
                return self.ap.handle_dvl(&sensors::dvl(&v), self.start.elapsed());
            }
            PlantEvent::Message(MavMessage::GPS_INPUT(g)) => {
                return self.ap.handle_fix(&sensors::fix(&g), self.start.elapsed());
            }
            PlantEvent::Message(MavMessage::BATTERY_STATUS(b)) => {
                let now = self.start.elapsed();
                return self.ap.handle_battery(&station::battery(&b), now);
            }
            PlantEvent::Connected(stream) => {
                let hello = self.enc.frame(None, &heartbeat());
                return self.plant.connected(stream, &hello).await;
            }
            PlantEvent::Message(_) | PlantEvent::Closed => return,
        };
        let received = Instant::now();
        let act = match inbound::measurement(&o) {
            Ok(m) => self.ap.handle_measurement(&m, self.start.elapsed()),
            Err(e) => self.ap.handle_bad_measurement(e, o.time_usec),
        };
        self.answer(act, received).await;
    }

    /// Controls for a measurement or a tick received at `received`, if it is answered.
    async fn answer(&mut self, act: Option<Actuation>, received: Instant) {
        let Some(act) = act else { return };
        let frame = self.enc.frame(None, &outbound::actuator_controls(&act));
        self.plant.write(&frame).await;
        self.record_step(received);
    }

    /// Controls a timer of the core released (a first tick, once the source is
    /// decided).
    async fn flush_plant(&mut self) {
        if let Some(act) = self.ap.poll_plant() {
            self.answer(Some(act), Instant::now()).await;
        }
    }

    /// The loop's latency (measurement in, controls out) and, when not in lockstep,
    /// its period, for the core's telemetry.
    fn record_step(&mut self, received: Instant) {
        let period = if self.lockstep {
            None
        } else {
            self.last_step.replace(received).map(|prev| received - prev)
        };
        self.ap.handle_step_timing(received.elapsed(), period);
    }

    /// An event of a ground-station link.
    fn on_gcs(&mut self, ev: Inbound) {
        match ev {
            Inbound::Opened {
                link,
                tx,
                name,
                options,
            } => {
                info!("GCS link {name} up (id {link}, {options})");
                let convention = options.convention;
                self.gcs.insert(link, GcsPort { tx, convention });
            }
            Inbound::Closed { link } => {
                self.gcs.remove(&link);
            }
            Inbound::Signing(note) => self.ap.say(note.severity, note.text),
            Inbound::Frame {
                link,
                header,
                msg,
                raw,
            } => {
                self.log(&raw);
                let source = (header.system_id as u8, header.component_id);
                let (sys, comp) = (self.enc.system_id, self.enc.component_id);
                let conv = self
                    .gcs
                    .get(&link)
                    .map_or_else(Default::default, |p| p.convention);
                if let Some(input) = wire::decode(conv, &msg, sys, comp) {
                    self.ap
                        .handle_gcs(link, source, input, self.start.elapsed());
                }
            }
            Inbound::Undecodable {
                link,
                header,
                id,
                payload,
                raw,
            } => {
                self.log(&raw);
                let source = (header.system_id as u8, header.component_id);
                let (sys, comp) = (self.enc.system_id, self.enc.component_id);
                if let Some(input) = raw::undecodable(id, &payload, sys, comp) {
                    self.ap
                        .handle_gcs(link, source, input, self.start.elapsed());
                }
            }
        }
    }

    /// Records a frame in the telemetry log, stamped with the Unix time (us).
    fn log(&mut self, frame: &[u8]) {
        if let Some(t) = &mut self.tlog {
            t.record(unix_us(), frame);
        }
    }

    /// The plant gets a HEARTBEAT every second, as PX4 sends its simulator; the
    /// telemetry log is flushed as often (a kill loses at most a second of it).
    async fn on_heartbeat_tick(&mut self) {
        if let Some(t) = &mut self.tlog {
            if let Err(e) = t.flush() {
                warn!("telemetry log: {e}");
            }
        }
        let hb = self.enc.frame(None, &heartbeat());
        self.plant.write(&hb).await;
    }

    /// After every event: timers, files, then what the core sends.
    fn after_event(&mut self) {
        let now = self.start.elapsed();
        if self.ap.poll_timeout().is_some_and(|d| d <= now) {
            self.ap.handle_timeout(now);
        }
        // A new mission is on disk before its MISSION_ACK goes out (missions change
        // rarely; the write takes milliseconds).
        if let Some(stored) = self.ap.poll_persist_mission() {
            let result = persist::save_mission(&self.state_dir, &stored);
            self.ap
                .handle_mission_persisted(result.map_err(|e| e.to_string()));
        }
        while let Some((dest, out)) = self.ap.poll_transmit() {
            let tlog = self.tlog.as_mut();
            route(
                &mut self.enc,
                &self.gcs,
                tlog,
                dest,
                &out,
                &mut self.dropped,
            );
        }
        if let Some(values) = self.ap.poll_persist() {
            self.params_writer.save(values);
        }
    }

    /// Waits for the parameter writer, reports the loop's timing (and writes it, with
    /// the signing counters, to `--stats`).
    fn finish(mut self, opts: &Options, signing: Counters) -> anyhow::Result<LoopReport> {
        drop(self.params_writer);
        if let Some(t) = &mut self.tlog {
            if let Err(e) = t.flush() {
                warn!("telemetry log: {e}");
            }
        }
        let report = self.ap.loop_report();
        info!(
            ?report,
            ?signing,
            dropped = self.dropped,
            "autopilot stopping"
        );
        if let Some(p) = &opts.stats {
            let mut stats = serde_json::to_value(report)?;
            stats["signing"] = serde_json::to_value(signing)?;
            stats["sensing"] = serde_json::to_value(self.ap.sensing_report())?;
            let json = serde_json::to_string_pretty(&stats)? + "\n";
            persist::write_atomic(p, json.as_bytes())?;
        }
        Ok(report)
    }
}

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(mav::HEARTBEAT_DATA {
        mavtype: mav::MavType::MAV_TYPE_SUBMARINE,
        autopilot: outbound::IDENTITY,
        mavlink_version: 3,
        ..Default::default()
    })
}

/// The sequence-number key of the telemetry log's own copy of each frame sent.
const TLOG_KEY: Option<LinkId> = Some(LinkId::MAX);

fn unix_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64)
}

/// Frames `out` for `dest` (every GCS link, or one) in each link's convention, and
/// once (ArduSub's) for the telemetry log whether or not a link is up.
fn route(
    enc: &mut Encoder,
    links: &HashMap<LinkId, GcsPort>,
    tlog: Option<&mut Tlog>,
    dest: Dest,
    out: &Out,
    dropped: &mut u64,
) {
    let ardusub = wire::frames(Convention::ArduSub, out);
    if let Some(t) = tlog {
        for f in &ardusub {
            t.record(unix_us(), &enc.encode(TLOG_KEY, f));
        }
    }
    let mut px4 = None;
    let mut send = |id: LinkId, port: &GcsPort| {
        let frames = match port.convention {
            Convention::ArduSub => &ardusub,
            Convention::Px4 => px4.get_or_insert_with(|| wire::frames(Convention::Px4, out)),
        };
        for f in frames {
            if port.tx.try_send(enc.encode(Some(id), f)).is_err() {
                *dropped += 1;
            }
        }
    };
    match dest {
        Dest::AllGcs => {
            for (id, port) in links {
                send(*id, port);
            }
        }
        Dest::Link(id) => {
            if let Some(port) = links.get(&id) {
                send(id, port);
            }
        }
    }
}
