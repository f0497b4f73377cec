//! The simulator process's I/O edge: sockets, wall clock, files. All decisions are
//! made by [`Session`]; this module only moves bytes and time to and from it.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use mavlink::consts::MAX_FRAME_SIZE;
use mavlink::dialects::common::MavMessage;
use mavlink::error::MessageReadError;
use mavlink::{MAVLinkMessageRaw, MavHeader, MavlinkReader, MavlinkVersion, Message as _};
use tracing::{info, warn};

use crate::bridge::{self, Inbound};
use crate::command::CommandLink;
use crate::report::{self, Anomalies, Summary};
use crate::session::{Mode, Session};
use crate::{Error, Scenario};
use link::{self, Address, Counting, LinkRead};

/// How the process runs.
#[derive(Debug, Clone)]
pub struct Options {
    /// Where to listen or connect.
    pub link: Address,
    /// Lockstep (optionally paced) or realtime.
    pub mode: Mode,
    /// Noise seed.
    pub seed: u64,
    /// Ground-truth CSV file.
    pub truth: Option<PathBuf>,
    /// Exit summary JSON file.
    pub summary: Option<PathBuf>,
    /// MAVLink system id of the simulator.
    pub system_id: u8,
    /// MAVLink component id of the simulator.
    pub component_id: u8,
    /// In lockstep, poll for the answer this long before blocking in `read` (0 = block
    /// at once). Waking a process blocked in `read` costs tens of microseconds on a
    /// virtual machine, about as much as the whole round trip; a short busy poll
    /// halves the round trip at the price of one busy core while the client computes.
    pub spin: Duration,
    /// Command link for run-time fault injection (`udpin:HOST:PORT`), see `command`.
    pub command: Option<Address>,
}

/// Longest a read blocks, so that shutdown is noticed.
const POLL: Duration = Duration::from_millis(50);
/// Resend period of an unanswered measurement on UDP in lockstep.
const UDP_RESEND: Duration = Duration::from_millis(200);

enum End {
    Disconnected,
    Finished,
    Shutdown,
}

struct Io {
    start: Instant,
    spin: Duration,
    truth: Option<BufWriter<File>>,
    anomalies: Anomalies,
    header: MavHeader,
    running: Duration,
    command: Option<CommandLink>,
    ticks: u32,
}

impl Io {
    fn now(&self) -> Duration {
        self.start.elapsed()
    }

    fn flush_truth(&mut self, session: &mut Session) -> Result<(), Error> {
        while let Some(t) = session.poll_truth() {
            if let Some(w) = &mut self.truth {
                report::write_truth(w, &t).map_err(|e| Error::Io(format!("truth file: {e}")))?;
            }
        }
        Ok(())
    }

    fn send(&mut self, w: &mut impl Write, msg: &MavMessage) -> io::Result<()> {
        let h = self.header;
        self.header.sequence = h.sequence.wrapping_add(1);
        w.write_all(&link::frame(
            h.system_id as u8,
            h.component_id,
            h.sequence,
            msg,
        ))
    }

    fn dispatch(&mut self, session: &mut Session, msg: &MavMessage, now: Duration) {
        match bridge::inbound(msg) {
            Inbound::Heartbeat => {
                if !session.is_running() {
                    info!(t = session.time(), "client heartbeat: simulation running");
                }
                session.handle_heartbeat(now);
            }
            Inbound::Controls {
                controls,
                not_finite,
                out_of_range,
            } => {
                self.anomalies.controls_not_finite += u64::from(not_finite);
                self.anomalies.controls_out_of_range += u64::from(out_of_range);
                if not_finite > 0 && self.anomalies.first("not_finite") {
                    warn!(
                        "HIL_ACTUATOR_CONTROLS with NaN or infinite controls: read as 0 (logged once)"
                    );
                }
                if out_of_range > 0 && self.anomalies.first("out_of_range") {
                    warn!("HIL_ACTUATOR_CONTROLS outside [-1, 1]: clamped (logged once)");
                }
                let before = session.stats().clone();
                session.handle_controls(&controls, now);
                self.anomalies
                    .log_ignored_controls(&before, session.stats());
            }
            Inbound::Other(name) => {
                *self.anomalies.ignored.entry(name.to_string()).or_default() += 1;
                if self.anomalies.first(name) {
                    info!("{name} is not for the simulator: ignored (logged once)");
                }
            }
        }
    }

    /// Reads and handles one frame. `Ok(false)`: nothing to read (timeout or, when
    /// non-blocking, no data); `Err(())`: the link is gone.
    fn read_one<R: LinkRead>(
        &mut self,
        session: &mut Session,
        reader: &mut MavlinkReader<Counting<R>>,
        consumed: &mut u64,
    ) -> Result<bool, ()> {
        match reader.read_any_raw_message::<MavMessage>() {
            Ok(raw) => {
                let (version, payload, len) = match &raw {
                    MAVLinkMessageRaw::V1(r) => {
                        (MavlinkVersion::V1, r.payload(), r.raw_bytes().len())
                    }
                    MAVLinkMessageRaw::V2(r) => {
                        (MavlinkVersion::V2, r.payload(), r.raw_bytes().len())
                    }
                };
                let id = raw.message_id();
                *consumed += len as u64;
                match MavMessage::parse(version, id, payload) {
                    Ok(msg) => self.dispatch(session, &msg, self.now()),
                    Err(e) => {
                        self.anomalies.undecodable += 1;
                        if self.anomalies.first("undecodable") {
                            warn!("message {id} did not decode ({e}): ignored (logged once)");
                        }
                    }
                }
                if reader.get_ref().bytes > *consumed + MAX_FRAME_SIZE as u64
                    && self.anomalies.first("garbage")
                {
                    warn!("bytes that are not valid MAVLink frames were discarded (logged once)");
                }
                Ok(true)
            }
            Err(MessageReadError::Io(e))
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                Ok(false)
            }
            Err(MessageReadError::Io(e)) => {
                if e.kind() != io::ErrorKind::UnexpectedEof {
                    warn!("link error: {e}");
                }
                Err(())
            }
            Err(MessageReadError::Parse(e)) => {
                self.anomalies.undecodable += 1;
                if self.anomalies.first("undecodable") {
                    warn!("undecodable message ({e:?}): ignored (logged once)");
                }
                Ok(true)
            }
        }
    }

    /// Reads everything waiting, without blocking; true when the link is gone.
    fn drain<R: LinkRead>(
        &mut self,
        session: &mut Session,
        reader: &mut MavlinkReader<Counting<R>>,
        consumed: &mut u64,
    ) -> bool {
        loop {
            match self.read_one(session, reader, consumed) {
                Ok(true) => continue,
                Ok(false) => return false,
                Err(()) => return true,
            }
        }
    }

    /// Serves one connection until it drops, the scenario ends, or shutdown.
    ///
    /// Waiting: a deadline less than [`POLL`] away (pacing, realtime ticks) is waited
    /// for with a sleep, which is precise to tens of microseconds, then whatever arrived
    /// is read without blocking; socket read timeouts are rounded up to the kernel's
    /// tick (4 ms here) and serve only the long waits. In unpaced lockstep the answer is
    /// polled for [`Options::spin`] before blocking.
    fn serve<R: LinkRead, W: Write>(
        &mut self,
        session: &mut Session,
        reader: R,
        mut writer: W,
        shutdown: &AtomicBool,
    ) -> Result<End, Error> {
        let mut reader = MavlinkReader::new(Counting::new(reader));
        let mut consumed: u64 = 0;
        let mut blocking = None;
        let mut running_since = None;
        let ioerr = |e: io::Error| Error::Io(e.to_string());
        let end = loop {
            self.ticks = self.ticks.wrapping_add(1);
            if let Some(c) = self.command.as_mut().filter(|_| self.ticks % 16 == 0) {
                c.poll(session);
            }
            let now = self.now();
            if session.poll_timeout().is_some_and(|t| t <= now) {
                session.handle_timeout(now);
            }
            let battery = session.poll_battery().map(|b| bridge::battery_status(&b));
            if let Some(e) = battery.and_then(|b| self.send(&mut writer, &b).err()) {
                warn!("send failed: {e}");
            }
            while let Some(r) = session.poll_sensor() {
                if let Err(e) = self.send(&mut writer, &bridge::sensor_message(&r)) {
                    warn!("send failed: {e}");
                    break;
                }
            }
            // Without the ideal pose, the HIL_SENSOR just sent is the lockstep message.
            let ideal = session.ideal_pose();
            while let Some(m) = session.poll_transmit(now).filter(|_| ideal) {
                if let Err(e) = self.send(&mut writer, &bridge::odometry(&m)) {
                    warn!("send failed: {e}");
                    break;
                }
            }
            self.flush_truth(session)?;
            if session.is_running() && running_since.is_none() {
                running_since = Some(now);
            }
            if session.is_finished() {
                break End::Finished;
            }
            if shutdown.load(Ordering::Relaxed) {
                break End::Shutdown;
            }
            let short = session
                .poll_timeout()
                .map(|t| t.saturating_sub(self.now()))
                .filter(|w| *w < POLL);
            let spin = short.is_none() && !self.spin.is_zero() && session.is_awaiting_answer();
            let want_blocking = short.is_none() && !spin;
            if blocking != Some(want_blocking) {
                let link = reader.get_mut();
                link.set_nonblocking(!want_blocking).map_err(ioerr)?;
                if want_blocking {
                    link.set_timeout(Some(POLL)).map_err(ioerr)?;
                }
                blocking = Some(want_blocking);
            }
            let gone = if let Some(wait) = short {
                std::thread::sleep(wait);
                self.drain(session, &mut reader, &mut consumed)
            } else if spin {
                let until = self.now() + self.spin;
                let mut polls = 0u32;
                loop {
                    match self.read_one(session, &mut reader, &mut consumed) {
                        Ok(true) => break false,
                        Ok(false) if self.now() < until => {
                            polls += 1;
                            if polls % 16 == 0 {
                                std::thread::yield_now();
                            } else {
                                std::hint::spin_loop();
                            }
                        }
                        // Nothing within the spin window: block on the next turn.
                        Ok(false) => {
                            let link = reader.get_mut();
                            link.set_nonblocking(false).map_err(ioerr)?;
                            link.set_timeout(Some(POLL)).map_err(ioerr)?;
                            blocking = Some(true);
                            match self.read_one(session, &mut reader, &mut consumed) {
                                Ok(_) => break false,
                                Err(()) => break true,
                            }
                        }
                        Err(()) => break true,
                    }
                }
            } else {
                self.read_one(session, &mut reader, &mut consumed).is_err()
            };
            if gone {
                break End::Disconnected;
            }
        };
        let _ = writer.flush();
        self.anomalies.discarded_bytes += reader.get_ref().bytes.saturating_sub(consumed);
        if let Some(t) = running_since {
            self.running += self.now().saturating_sub(t);
        }
        Ok(end)
    }
}

/// Runs the simulator until the scenario ends or `shutdown` is set. `listening` is
/// called once with the bound or connected local address.
pub fn run(
    scenario: &Scenario,
    opts: &Options,
    shutdown: &AtomicBool,
    listening: &mut dyn FnMut(SocketAddr),
) -> Result<Summary, Error> {
    let resend = matches!(opts.link, Address::UdpIn(_) | Address::UdpOut(_)).then_some(UDP_RESEND);
    let mut session = Session::new(scenario, opts.seed, opts.mode, resend);
    let truth = match &opts.truth {
        Some(p) => {
            let mut w = BufWriter::new(
                File::create(p).map_err(|e| Error::Io(format!("{}: {e}", p.display())))?,
            );
            writeln!(w, "{}", report::TRUTH_HEADER).map_err(|e| Error::Io(e.to_string()))?;
            Some(w)
        }
        None => None,
    };
    let mut io = Io {
        start: Instant::now(),
        spin: match opts.mode {
            Mode::Lockstep { speed: None } => opts.spin,
            _ => Duration::ZERO,
        },
        truth,
        anomalies: Anomalies::default(),
        header: MavHeader {
            system_id: u32::from(opts.system_id),
            component_id: opts.component_id,
            sequence: 0,
        },
        running: Duration::ZERO,
        command: None,
        ticks: 0,
    };
    let ioerr = |e: io::Error| Error::Io(e.to_string());
    if let Some(addr) = &opts.command {
        io.command = Some(CommandLink::open(addr, opts.system_id, opts.component_id)?);
    }
    let end = match &opts.link {
        Address::TcpIn(addr) => {
            let listener = TcpListener::bind(link::resolve(addr).map_err(ioerr)?)
                .map_err(|e| Error::Io(format!("tcpin:{addr}: {e}")))?;
            listening(listener.local_addr().map_err(ioerr)?);
            listener.set_nonblocking(true).map_err(ioerr)?;
            loop {
                if shutdown.load(Ordering::Relaxed) {
                    break End::Shutdown;
                }
                let stream = match listener.accept() {
                    Ok((s, peer)) => {
                        info!(%peer, t = session.time(), "client connected");
                        s
                    }
                    Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                        std::thread::sleep(Duration::from_millis(10));
                        continue;
                    }
                    Err(e) => return Err(Error::Io(format!("accept: {e}"))),
                };
                match serve_tcp(&mut io, &mut session, stream, shutdown)? {
                    End::Disconnected => {
                        info!(
                            t = session.time(),
                            "client disconnected: waiting for the next one (time paused)"
                        );
                    }
                    other => break other,
                }
            }
        }
        Address::TcpOut(addr) => {
            let target = link::resolve(addr).map_err(ioerr)?;
            let mut reported = false;
            loop {
                if shutdown.load(Ordering::Relaxed) {
                    break End::Shutdown;
                }
                let stream = match TcpStream::connect_timeout(&target, Duration::from_millis(500)) {
                    Ok(s) => s,
                    Err(_) => {
                        std::thread::sleep(Duration::from_millis(200));
                        continue;
                    }
                };
                if !reported {
                    listening(stream.local_addr().map_err(ioerr)?);
                    reported = true;
                }
                match serve_tcp(&mut io, &mut session, stream, shutdown)? {
                    End::Disconnected => info!("server went away: reconnecting (time paused)"),
                    other => break other,
                }
            }
        }
        Address::Serial(..) => {
            return Err(Error::Io(format!(
                "{}: serial links are not supported by plant-sim (use tcpin, tcpout, udpin or udpout)",
                opts.link
            )));
        }
        Address::UdpIn(addr) | Address::UdpOut(addr) => {
            let fixed = matches!(opts.link, Address::UdpOut(_));
            let (bind, peer) = if fixed {
                (
                    "0.0.0.0:0".parse().expect("literal"),
                    Some(link::resolve(addr).map_err(ioerr)?),
                )
            } else {
                (link::resolve(addr).map_err(ioerr)?, None)
            };
            let sock =
                UdpSocket::bind(bind).map_err(|e| Error::Io(format!("{}: {e}", opts.link)))?;
            listening(sock.local_addr().map_err(ioerr)?);
            let (r, w) = link::udp(sock, peer).map_err(ioerr)?;
            session.handle_connect(io.now());
            io.serve(&mut session, r, w, shutdown)?
        }
    };
    session.handle_disconnect(io.now());
    io.flush_truth(&mut session)?;
    if let Some(w) = &mut io.truth {
        w.flush()
            .map_err(|e| Error::Io(format!("truth file: {e}")))?;
    }
    let summary = Summary::of(
        &scenario.name,
        opts.mode,
        opts.seed,
        matches!(end, End::Finished),
        &session,
        io.now(),
        io.running,
        io.anomalies.clone(),
    );
    if let Some(p) = &opts.summary {
        let json = serde_json::to_string_pretty(&summary).expect("summary serializes") + "\n";
        report::write_atomic(p, json.as_bytes())
            .map_err(|e| Error::Io(format!("{}: {e}", p.display())))?;
    }
    Ok(summary)
}

fn serve_tcp(
    io: &mut Io,
    session: &mut Session,
    stream: TcpStream,
    shutdown: &AtomicBool,
) -> Result<End, Error> {
    stream
        .set_nodelay(true)
        .map_err(|e| Error::Io(e.to_string()))?;
    stream
        .set_nonblocking(false)
        .map_err(|e| Error::Io(e.to_string()))?;
    let reader = stream.try_clone().map_err(|e| Error::Io(e.to_string()))?;
    session.handle_connect(io.now());
    let end = io.serve(session, reader, stream, shutdown)?;
    if matches!(end, End::Disconnected) {
        session.handle_disconnect(io.now());
    }
    Ok(end)
}
