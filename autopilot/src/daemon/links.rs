//! Ground-station links on tokio: each link (or TCP client) is a task that decodes
//! frames into [`Inbound`] events for the core task and writes the frames the core
//! encodes for it. Each TCP client and each sender to a `udpin:` link is a link of its
//! own. Addresses are rust-mavlink strings (`link::Address`):
//! `udpin:`, `udpout:`/`udpbcast:`, `tcpin:` (any number of clients), `tcpout:` and
//! `serial:DEV:BAUD` (8N1). A link that can drop (`tcpout:`, `serial:`, and the plant
//! link) is kept open by [`reconnecting`]. Every frame in and out passes the link's
//! signing [`Guard`] ([`super::link_guard`]).

use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use link::resolve;
use mavlink::dialects::common::MavMessage;
use mavlink::error::MessageReadError;
use mavlink::{AsyncMavlinkReader, MAVLinkMessageRaw, MavHeader, MavlinkReader, Message};
use tokio::io::AsyncWriteExt;
use tokio::net::{TcpStream, UdpSocket};
use tokio::sync::mpsc;
use tracing::{info, warn};

use super::io::LinkId;
pub use super::link_bind::{Bound, bind};
use super::link_guard::{Dropped, Guard, Note, Signer};
use super::link_spec::LinkOptions;

/// Frames queued for one link; beyond this, frames for a slow link are dropped.
pub const QUEUE: usize = 4096;

/// How often a ground-station link that dropped is tried again.
const RETRY: Duration = Duration::from_secs(1);

/// What a link task tells the core task.
#[derive(Debug)]
pub enum Inbound {
    /// A link (or TCP client) is up; frames for it go to `tx`.
    Opened {
        /// Its id.
        link: LinkId,
        /// Where to send its encoded frames.
        tx: mpsc::Sender<Vec<u8>>,
        /// For logs.
        name: String,
        /// How it speaks (every client of a `tcpin:` link the same).
        options: LinkOptions,
    },
    /// A link went down.
    Closed {
        /// Its id.
        link: LinkId,
    },
    /// A decoded message.
    Frame {
        /// From which link.
        link: LinkId,
        /// Sender.
        header: MavHeader,
        /// Message.
        msg: Box<MavMessage>,
        /// The frame as received (for the telemetry log).
        raw: Vec<u8>,
    },
    /// What signing has to say to the ground stations: frames refused on a link (with
    /// their count since the last report), a key set over a trusted link.
    Signing(Note),
    /// A frame with a valid CRC whose payload did not decode (an enum value
    /// rust-mavlink does not know, such as a command number it lacks).
    Undecodable {
        /// From which link.
        link: LinkId,
        /// Sender.
        header: MavHeader,
        /// Message id.
        id: u32,
        /// Payload as received (MAVLink 2 may have trimmed its trailing zeros).
        payload: Vec<u8>,
        /// The frame as received (for the telemetry log).
        raw: Vec<u8>,
    },
}

/// Decodes one frame that passed its CRC check.
fn decoded(link: LinkId, frame: &MAVLinkMessageRaw) -> Inbound {
    let raw = match frame {
        MAVLinkMessageRaw::V1(f) => f.raw_bytes().to_vec(),
        MAVLinkMessageRaw::V2(f) => f.raw_bytes().to_vec(),
    };
    let header = MavHeader {
        system_id: frame.system_id(),
        component_id: frame.component_id(),
        sequence: frame.sequence(),
    };
    match MavMessage::parse(frame.version(), frame.message_id(), frame.payload()) {
        Ok(msg) => Inbound::Frame {
            link,
            header,
            msg: Box::new(msg),
            raw,
        },
        Err(_) => Inbound::Undecodable {
            link,
            header,
            id: frame.message_id(),
            payload: frame.payload().to_vec(),
            raw,
        },
    }
}

/// Allocates link ids.
#[derive(Debug, Clone, Default)]
pub struct Ids(Arc<AtomicU32>);

impl Ids {
    /// The next id.
    pub fn next(&self) -> LinkId {
        self.0.fetch_add(1, Ordering::Relaxed) + 1
    }
}

/// Decodes the frames of one datagram that `admit` lets through (a link's
/// [`Guard::admit`]), with the reports of those it drops.
pub fn datagram_frames(
    buf: &[u8],
    link: LinkId,
    mut admit: impl FnMut(&MAVLinkMessageRaw) -> Result<(), Option<Inbound>>,
    out: &mut Vec<Inbound>,
) {
    let mut r = MavlinkReader::new(buf);
    loop {
        match r.read_any_raw_message::<MavMessage>() {
            Ok(frame) => match admit(&frame) {
                Ok(()) => out.push(decoded(link, &frame)),
                Err(report) => out.extend(report),
            },
            // A frame the reader itself refuses is skipped; the stream goes on.
            Err(MessageReadError::Parse(_)) => {}
            Err(MessageReadError::Io(_)) => break,
        }
    }
}

/// Passes a frame through a link's guard: what it drops may bring a report for the
/// core; a key change is applied in a task of its own, whose report follows.
fn admit(
    guard: &mut Guard,
    frame: &MAVLinkMessageRaw,
    core: &mpsc::Sender<Inbound>,
) -> Result<(), Option<Inbound>> {
    guard.admit(frame).map_err(|d| match d {
        Dropped::Refused(note) => note.map(Inbound::Signing),
        Dropped::KeyChange(change) => {
            let core = core.clone();
            tokio::spawn(async move {
                let _ = core.send(Inbound::Signing(change.apply().await)).await;
            });
            None
        }
    })
}

/// Keeps a link open until the process ends: `open` until it succeeds (every `retry`),
/// then `serve` until the link drops, then `retry` later again.
pub async fn reconnecting<T, O, OF, S, SF>(name: &str, retry: Duration, mut open: O, mut serve: S)
where
    O: FnMut() -> OF,
    OF: Future<Output = std::io::Result<T>>,
    S: FnMut(T) -> SF,
    SF: Future<Output = ()>,
{
    let mut reported = false;
    loop {
        match open().await {
            Ok(t) => {
                reported = false;
                serve(t).await;
            }
            Err(e) if !reported => {
                warn!("{name}: {e} (retrying every {} s)", retry.as_secs_f64());
                reported = true;
            }
            Err(_) => {}
        }
        tokio::time::sleep(retry).await;
    }
}

/// Serves a bound ground-station link until the process ends; `ready` receives the
/// local address of a listening link (for `listening on ...`).
pub async fn serve(
    bound: Bound,
    options: LinkOptions,
    ids: Ids,
    signer: Signer,
    core: mpsc::Sender<Inbound>,
    ready: mpsc::UnboundedSender<String>,
) -> std::io::Result<()> {
    let open = Open {
        ids,
        core,
        options,
        signer,
    };
    match bound {
        Bound::Udp(sock, peer) => match peer {
            Some(peer) => udp_out(sock, peer, &open).await,
            None => {
                let _ = ready.send(format!("udpin:{}", sock.local_addr()?));
                udp_in(sock, &open).await
            }
        },
        Bound::TcpIn(listener) => {
            let _ = ready.send(format!("tcpin:{}", listener.local_addr()?));
            loop {
                let (stream, peer) = listener.accept().await?;
                info!(%peer, "ground station connected over TCP");
                let open = open.clone();
                let _ = stream.set_nodelay(true);
                tokio::spawn(async move {
                    let (r, w) = stream.into_split();
                    serve_stream(r, w, &open, format!("tcp {peer}")).await;
                });
            }
        }
        Bound::TcpOut(a) => {
            let name = format!("tcpout {a}");
            reconnecting(
                &name,
                RETRY,
                || async { TcpStream::connect(resolve(&a)?).await },
                |stream| {
                    let _ = stream.set_nodelay(true);
                    let (r, w) = stream.into_split();
                    serve_stream(r, w, &open, name.clone())
                },
            )
            .await;
            Ok(())
        }
        Bound::Serial(dev, baud) => {
            // A radio or cable that comes and goes.
            let name = format!("serial {dev}");
            reconnecting(
                &name,
                RETRY,
                || async {
                    tokio_serial::SerialPortBuilderExt::open_native_async(tokio_serial::new(
                        &dev, baud,
                    ))
                    .map_err(std::io::Error::from)
                },
                |port| {
                    let (r, w) = tokio::io::split(port);
                    serve_stream(r, w, &open, name.clone())
                },
            )
            .await;
            Ok(())
        }
    }
}

/// What a link task needs to open a link (or a TCP client) with the core.
#[derive(Clone)]
struct Open {
    ids: Ids,
    core: mpsc::Sender<Inbound>,
    options: LinkOptions,
    signer: Signer,
}

impl Open {
    /// Tells the core a link is up: its id, the queue of the frames the core sends it
    /// and its signing edge, or `None` when the core has gone.
    pub(super) async fn open(
        &self,
        name: String,
    ) -> Option<(LinkId, mpsc::Receiver<Vec<u8>>, Guard)> {
        let (tx, rx) = mpsc::channel::<Vec<u8>>(QUEUE);
        let link = self.ids.next();
        let options = self.options;
        let guard = Guard::new(self.signer.clone(), options, link, name.clone());
        let opened = Inbound::Opened {
            link,
            tx,
            name,
            options,
        };
        self.core
            .send(opened)
            .await
            .ok()
            .map(|()| (link, rx, guard))
    }
}

/// A `udpout:`/`udpbcast:` link: one peer, fixed.
async fn udp_out(sock: UdpSocket, peer: SocketAddr, open: &Open) -> std::io::Result<()> {
    let Some((link, mut rx, mut guard)) = open.open(format!("udpout {peer}")).await else {
        return Ok(());
    };
    let out = guard.writer();
    let mut buf = vec![0u8; 65_536];
    let mut events = Vec::new();
    loop {
        tokio::select! {
            r = sock.recv_from(&mut buf) => {
                let n = match r {
                    Ok((n, _)) => n,
                    // ICMP port unreachable from an earlier send: nobody listens yet.
                    Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
                    Err(e) => return Err(e),
                };
                let pass = |f: &MAVLinkMessageRaw| admit(&mut guard, f, &open.core);
                datagram_frames(&buf[..n], link, pass, &mut events);
                for e in events.drain(..) {
                    if open.core.send(e).await.is_err() {
                        return Ok(());
                    }
                }
            }
            frame = rx.recv() => {
                let Some(frame) = frame else { return Ok(()) };
                let _ = sock.send_to(&out.sign(frame), peer).await;
            }
        }
    }
}

/// A `udpin:` peer quiet this long is forgotten (its link closes).
const PEER_TIMEOUT: Duration = Duration::from_secs(30);

/// At most this many `udpin:` peers at once. Beyond them a new sender takes the place
/// of one whose frames were never taken (all refused, e.g. unsigned where signing is
/// required), else it is ignored (and logged, once) until one is forgotten.
const MAX_PEERS: usize = 16;

/// One sender of a `udpin:` link.
struct UdpPeer {
    link: LinkId,
    guard: Guard,
    heard: tokio::time::Instant,
    writer: tokio::task::JoinHandle<()>,
}

/// A `udpin:` link: each sender is a ground station of its own, as a TCP client is (its
/// own link id, so an answer goes to whoever asked and telemetry to every one), until
/// it has been quiet for [`PEER_TIMEOUT`]. A second sender therefore never takes the
/// first one's telemetry.
async fn udp_in(sock: UdpSocket, open: &Open) -> std::io::Result<()> {
    let sock = Arc::new(sock);
    let local = sock.local_addr()?;
    let mut peers: std::collections::HashMap<SocketAddr, UdpPeer> = Default::default();
    let mut full = false;
    let mut sweep = tokio::time::interval(Duration::from_secs(1));
    let mut buf = vec![0u8; 65_536];
    let mut events = Vec::new();
    loop {
        tokio::select! {
            r = sock.recv_from(&mut buf) => {
                let (n, from) = match r {
                    Ok(x) => x,
                    Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => continue,
                    Err(e) => return Err(e),
                };
                if !peers.contains_key(&from) {
                    if peers.len() >= MAX_PEERS {
                        // A sender none of whose frames was ever taken (unsigned on a
                        // link that requires signing, say) gives its place up.
                        let idle = peers.iter().find(|(_, p)| !p.guard.admitted()).map(|(a, _)| *a);
                        if let Some(a) = idle {
                            let p = peers.remove(&a).expect("found above");
                            p.writer.abort();
                            info!("udpin {local}: {a} never heard, forgotten for {from}");
                            if open.core.send(Inbound::Closed { link: p.link }).await.is_err() {
                                return Ok(());
                            }
                        }
                    }
                    if peers.len() >= MAX_PEERS {
                        if !full {
                            warn!("udpin {local}: {MAX_PEERS} stations already, {from} ignored (said once)");
                            full = true;
                        }
                        continue;
                    }
                    let name = format!("udpin {local} from {from}");
                    let Some((link, mut rx, guard)) = open.open(name.clone()).await
                    else {
                        return Ok(());
                    };
                    let s = sock.clone();
                    let out = guard.writer();
                    let writer = tokio::spawn(async move {
                        while let Some(frame) = rx.recv().await {
                            let _ = s.send_to(&out.sign(frame), from).await;
                        }
                    });
                    let heard = tokio::time::Instant::now();
                    peers.insert(from, UdpPeer { link, guard, heard, writer });
                }
                let peer = peers.get_mut(&from).expect("inserted above");
                peer.heard = tokio::time::Instant::now();
                let pass = |f: &MAVLinkMessageRaw| admit(&mut peer.guard, f, &open.core);
                datagram_frames(&buf[..n], peer.link, pass, &mut events);
                for e in events.drain(..) {
                    if open.core.send(e).await.is_err() {
                        return Ok(());
                    }
                }
            }
            _ = sweep.tick() => {
                let quiet: Vec<SocketAddr> = peers
                    .iter()
                    .filter(|(_, p)| p.heard.elapsed() > PEER_TIMEOUT)
                    .map(|(a, _)| *a)
                    .collect();
                for a in quiet {
                    let p = peers.remove(&a).expect("listed above");
                    p.writer.abort();
                    info!("udpin {local}: {a} quiet for {} s, forgotten", PEER_TIMEOUT.as_secs());
                    if open.core.send(Inbound::Closed { link: p.link }).await.is_err() {
                        return Ok(());
                    }
                }
            }
        }
    }
}

/// Serves one byte-stream link (a TCP client, a serial port) until it drops.
async fn serve_stream<R, W>(r: R, mut w: W, open: &Open, name: String)
where
    R: tokio::io::AsyncRead + Unpin,
    W: tokio::io::AsyncWrite + Unpin + Send + 'static,
{
    let Some((link, mut rx, mut guard)) = open.open(name.clone()).await else {
        return;
    };
    let core = &open.core;
    let out = guard.writer();
    let writer = tokio::spawn(async move {
        while let Some(frame) = rx.recv().await {
            if w.write_all(&out.sign(frame)).await.is_err() {
                break;
            }
        }
    });
    let mut reader = AsyncMavlinkReader::new(r);
    loop {
        let e = match reader.read_any_raw_message::<MavMessage>().await {
            Ok(frame) => match admit(&mut guard, &frame, core) {
                Ok(()) => decoded(link, &frame),
                Err(Some(report)) => report,
                Err(None) => continue,
            },
            Err(MessageReadError::Parse(_)) => continue,
            Err(MessageReadError::Io(e)) => {
                if e.kind() != std::io::ErrorKind::UnexpectedEof {
                    warn!("{name}: {e}");
                }
                break;
            }
        };
        if core.send(e).await.is_err() {
            break;
        }
    }
    writer.abort();
    let _ = core.send(Inbound::Closed { link }).await;
    info!("{name}: closed");
}
