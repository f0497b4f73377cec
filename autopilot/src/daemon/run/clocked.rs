//! Not in lockstep: the core on its own thread, stepped by the real-time clock
//! ([`super::super::realtime`]) at `control_rate_hz`, while the link tasks stay on the
//! tokio runtime (whose timers have a 1 ms granularity, and whose thread a flood of
//! ground-station frames keeps busy).
//!
//! At each deadline, in this order: the measurements that came since the previous
//! deadline (ODOMETRY, or HIL_SENSOR ticks when the loop flies on the fused estimate;
//! the other sensor readings go to the navigator as they come) all go to the
//! observer, the newest one steps the law, the controls go to
//! the plant (written from this thread, no hop); then the ground-station events that
//! queued meanwhile, at most [`GCS_PER_TICK`] and only while a quarter period is left
//! before the next deadline; then the timers, the files and what the core sends, as
//! after every event in lockstep. A ground station never delays a control step: its
//! work comes after the step and stops short of the next deadline.

use std::io::Write;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc as std_mpsc;
use std::time::{Duration, Instant};

use mavlink::dialects::common::{self as mav, MavMessage};
use tokio::sync::mpsc;
use tracing::{info, warn};

use super::super::realtime::{self, RealtimeSection, Ticker};
use super::super::step::Clock;
use super::{Daemon, heartbeat};
use crate::daemon::io::{Actuation, SensorTick};
use crate::daemon::links::Inbound;
use crate::daemon::plant::{PlantEvent, PlantLink};
use crate::daemon::wire::{inbound, outbound, sensors, station};

/// Ground-station events handled at one deadline, at most.
pub(super) const GCS_PER_TICK: usize = 1024;

/// Measurements queued between the plant's reader task and the control thread: 1 s at
/// 1 kHz would not fill it at 200 Hz either. A full queue drops the measurement.
const PLANT_QUEUE: usize = 256;

/// What the plant's reader task hands the control thread, in the order it came.
#[allow(clippy::large_enum_variant)]
pub(super) enum FromPlant {
    Odometry(mav::ODOMETRY_DATA),
    Sensors(mav::HIL_SENSOR_DATA),
    Dvl(mav::VISION_SPEED_ESTIMATE_DATA),
    Fix(mav::GPS_INPUT_DATA),
    Battery(mav::BATTERY_STATUS_DATA),
    /// A new connection: the control thread writes on this clone of it.
    Connected(std::net::TcpStream),
    Closed,
}

/// Runs the core on the control thread until `shutdown` completes; returns it for
/// `finish`.
pub(super) async fn run(
    mut d: Daemon,
    gcs_rx: mpsc::Receiver<Inbound>,
    written_rx: mpsc::UnboundedReceiver<(u64, Result<(), String>)>,
    shutdown: impl std::future::Future<Output = ()>,
    settings: RealtimeSection,
) -> anyhow::Result<Daemon> {
    let (tx, rx) = std_mpsc::sync_channel(PLANT_QUEUE);
    let lost = Arc::new(AtomicU64::new(0));
    tokio::spawn(relay(d.plant.take(), tx, lost.clone()));
    let stop = Arc::new(AtomicBool::new(false));
    let (done_tx, done_rx) = tokio::sync::oneshot::channel::<()>();
    let stopping = stop.clone();
    let thread = std::thread::Builder::new()
        .name("control".into())
        .spawn(move || {
            let mut c = Clocked {
                d,
                plant_rx: rx,
                gcs_rx,
                written_rx,
                writer: None,
                plant_dropped: 0,
            };
            c.run(&settings, &stopping);
            if c.plant_dropped > 0 {
                warn!(
                    "{} frames to the plant dropped (socket full)",
                    c.plant_dropped
                );
            }
            drop(done_tx);
            c.d
        })?;
    tokio::select! {
        _ = shutdown => {}
        _ = done_rx => {}
    }
    stop.store(true, Ordering::Relaxed);
    // The control thread never waits on this runtime: it sees `stop` within a period.
    let d = thread
        .join()
        .map_err(|_| anyhow::anyhow!("the control thread panicked"))?;
    let lost = lost.load(Ordering::Relaxed);
    if lost > 0 {
        warn!("{lost} measurements dropped: the control thread fell behind");
    }
    Ok(d)
}

/// The plant link read on the runtime: measurements and battery states go to the
/// control thread as they come (dropped and counted in `lost` when its queue is full),
/// each new connection with a clone for writing.
async fn relay(mut plant: PlantLink, tx: std_mpsc::SyncSender<FromPlant>, lost: Arc<AtomicU64>) {
    loop {
        let ev = match plant.next().await {
            PlantEvent::Message(MavMessage::ODOMETRY(o)) => FromPlant::Odometry(o),
            PlantEvent::Message(MavMessage::HIL_SENSOR(h)) => FromPlant::Sensors(h),
            PlantEvent::Message(MavMessage::VISION_SPEED_ESTIMATE(v)) => FromPlant::Dvl(v),
            PlantEvent::Message(MavMessage::GPS_INPUT(g)) => FromPlant::Fix(g),
            PlantEvent::Message(MavMessage::BATTERY_STATUS(b)) => FromPlant::Battery(b),
            PlantEvent::Message(_) => continue,
            PlantEvent::Closed => FromPlant::Closed,
            PlantEvent::Connected(stream) => match split(stream) {
                Ok((stream, writer)) => {
                    // The control thread writes the HEARTBEAT that starts the plant.
                    plant.connected(stream, &[]).await;
                    FromPlant::Connected(writer)
                }
                Err(e) => {
                    warn!("plant link: {e}");
                    continue;
                }
            },
        };
        let keep = matches!(ev, FromPlant::Connected(_) | FromPlant::Closed);
        let mut ev = Some(ev);
        while let Some(e) = ev.take() {
            match tx.try_send(e) {
                Ok(()) => {}
                Err(std_mpsc::TrySendError::Full(e)) if keep => {
                    ev = Some(e);
                    tokio::time::sleep(Duration::from_millis(1)).await;
                }
                Err(std_mpsc::TrySendError::Full(_)) => {
                    lost.fetch_add(1, Ordering::Relaxed);
                }
                Err(std_mpsc::TrySendError::Disconnected(_)) => return,
            }
        }
    }
}

/// The connection for the reader, and a clone of its socket for the control thread
/// (non-blocking, as the reader's: a write that would block is dropped).
fn split(
    stream: tokio::net::TcpStream,
) -> std::io::Result<(tokio::net::TcpStream, std::net::TcpStream)> {
    let std = stream.into_std()?;
    let writer = std.try_clone()?;
    Ok((tokio::net::TcpStream::from_std(std)?, writer))
}

/// A measurement that may step the loop: the ideal pose, or a tick of the sensors.
enum Flown {
    Odometry(mav::ODOMETRY_DATA),
    Tick(SensorTick),
}

/// The control thread's state.
struct Clocked {
    d: Daemon,
    plant_rx: std_mpsc::Receiver<FromPlant>,
    gcs_rx: mpsc::Receiver<Inbound>,
    written_rx: mpsc::UnboundedReceiver<(u64, Result<(), String>)>,
    writer: Option<std::net::TcpStream>,
    /// Frames to the plant dropped because its socket would block.
    plant_dropped: u64,
}

impl Clocked {
    fn run(&mut self, settings: &RealtimeSection, stop: &AtomicBool) {
        let entered = realtime::enter(settings);
        match entered.warning() {
            Some(w) => warn!("{w}"),
            None => info!(
                "real-time control thread: {}, memory {}",
                entered
                    .fifo
                    .map_or("SCHED_OTHER".into(), |p| format!("SCHED_FIFO priority {p}")),
                if entered.locked {
                    "locked"
                } else {
                    "not locked"
                }
            ),
        }
        let mut rate = self.d.ap.settings.control_rate_hz;
        let mut ticker = Ticker::new(Duration::from_secs_f64(1.0 / rate));
        let mut heartbeat_at = Instant::now();
        while !stop.load(Ordering::Relaxed) {
            let tick = ticker.wait();
            let woke = Instant::now();
            let measured = self.control(woke);
            self.d
                .ap
                .handle_deadline(tick.lateness, tick.missed, measured);
            if !self.ground_stations(&ticker) {
                break;
            }
            while let Ok((generation, result)) = self.written_rx.try_recv() {
                self.d.ap.handle_persisted(generation, result);
            }
            if woke >= heartbeat_at {
                heartbeat_at = woke + Duration::from_secs(1);
                self.heartbeat();
            }
            self.d.after_event();
            if let Some(act) = self.d.ap.poll_plant() {
                self.write(&outbound::actuator_controls(&act));
            }
            // CTRL_RATE changed by a ground station: new deadlines from now.
            if self.d.ap.settings.control_rate_hz != rate {
                rate = self.d.ap.settings.control_rate_hz;
                ticker = Ticker::new(Duration::from_secs_f64(1.0 / rate));
            }
        }
    }

    /// The control step of a deadline woken at `woke`; whether a new measurement had
    /// come (without one there is no step: the plant holds the last controls).
    fn control(&mut self, woke: Instant) -> bool {
        let mut newest: Option<Flown> = None;
        for _ in 0..PLANT_QUEUE {
            let Ok(ev) = self.plant_rx.try_recv() else {
                break;
            };
            let now = self.d.start.elapsed();
            match ev {
                FromPlant::Odometry(o) if self.d.ap.flies_odometry() => {
                    if let Some(prev) = newest.replace(Flown::Odometry(o)) {
                        self.measure(&prev, Clock::Between);
                    }
                }
                FromPlant::Odometry(o) => {
                    self.measure(&Flown::Odometry(o), Clock::Between);
                }
                FromPlant::Sensors(h) => {
                    let tick = Flown::Tick(sensors::tick(&h));
                    if !self.d.ap.flies_sensor_ticks() {
                        // Fed to the navigator (and deciding the source), not flown.
                        self.measure(&tick, Clock::Between);
                    } else if let Some(prev) = newest.replace(tick) {
                        self.measure(&prev, Clock::Between);
                    }
                }
                FromPlant::Dvl(v) => self.d.ap.handle_dvl(&sensors::dvl(&v), now),
                FromPlant::Fix(g) => self.d.ap.handle_fix(&sensors::fix(&g), now),
                FromPlant::Battery(b) => {
                    let now = self.d.start.elapsed();
                    self.d.ap.handle_battery(&station::battery(&b), now);
                }
                FromPlant::Connected(w) => {
                    let _ = w.set_nodelay(true);
                    self.writer = Some(w);
                    self.heartbeat();
                }
                FromPlant::Closed => self.writer = None,
            }
        }
        let Some(o) = newest else { return false };
        if let Some(act) = self.measure(&o, Clock::Deadline) {
            self.write(&outbound::actuator_controls(&act));
            self.d.record_step(woke);
        }
        true
    }

    fn measure(&mut self, f: &Flown, clock: Clock) -> Option<Actuation> {
        let now = self.d.start.elapsed();
        match f {
            Flown::Odometry(o) => match inbound::measurement(o) {
                Ok(m) => self.d.ap.handle_measurement_on(&m, now, clock),
                Err(e) => self.d.ap.handle_bad_measurement(e, o.time_usec),
            },
            Flown::Tick(t) => self.d.ap.handle_sensor_tick_on(t, now, clock),
        }
    }

    /// One frame to the plant, encoded on the stack (no allocation). A write that
    /// would block is dropped (the plant holds the previous controls); a failed one
    /// forgets the connection until the reader's next.
    fn write(&mut self, msg: &MavMessage) {
        let Some(w) = self.writer.as_mut() else {
            return;
        };
        let mut raw = mavlink::MAVLinkV2MessageRaw::new();
        let header = mavlink::MavHeader {
            system_id: u32::from(self.d.enc.system_id),
            component_id: self.d.enc.component_id,
            sequence: self.d.enc.next_seq(None),
        };
        raw.serialize_message(header, msg);
        match w.write(raw.raw_bytes()) {
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => self.plant_dropped += 1,
            Err(_) => self.writer = None,
        }
    }

    /// The plant's HEARTBEAT (every second, and on each connection) and the telemetry
    /// log's flush, as the lockstep loop's heartbeat tick.
    fn heartbeat(&mut self) {
        if let Some(t) = &mut self.d.tlog {
            if let Err(e) = t.flush() {
                warn!("telemetry log: {e}");
            }
        }
        self.write(&heartbeat());
    }

    /// The ground-station events queued since the last deadline, bounded (see the
    /// module header); false once every link task is gone.
    fn ground_stations(&mut self, ticker: &Ticker) -> bool {
        let keep = ticker.period() / 4;
        for _ in 0..GCS_PER_TICK {
            if ticker.remaining() <= keep {
                break;
            }
            match self.gcs_rx.try_recv() {
                Ok(ev) => self.d.on_gcs(ev),
                Err(mpsc::error::TryRecvError::Empty) => break,
                Err(mpsc::error::TryRecvError::Disconnected) => return false,
            }
        }
        true
    }
}
