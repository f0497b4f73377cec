//! The plant link, owned by the core task so that a measurement is answered without a
//! hop between tasks: `tcpout:` (plant-sim's server, PX4's simulator port 4560) or
//! `tcpin:`. A task keeps it open ([`super::links::reconnecting`], every 200 ms) and
//! hands each new connection to the core task; when the core drops the connection, the
//! task opens the next one.

use std::time::Duration;

use link::{Address, resolve};
use mavlink::AsyncMavlinkReader;
use mavlink::dialects::common::MavMessage;
use mavlink::error::MessageReadError;
use tokio::io::AsyncWriteExt;
use tokio::net::tcp::{OwnedReadHalf, OwnedWriteHalf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Notify, mpsc};
use tracing::{info, warn};

use super::links::reconnecting;

/// How often a plant link that dropped is tried again.
const RETRY: Duration = Duration::from_millis(200);

/// What the plant link brings. The message is held by value, not boxed: a measurement
/// is answered without a heap allocation.
#[derive(Debug)]
#[allow(clippy::large_enum_variant)]
pub enum PlantEvent {
    /// A message.
    Message(MavMessage),
    /// A new connection (take it with [`PlantLink::connected`]).
    Connected(TcpStream),
    /// The connection dropped; the next one is on its way.
    Closed,
}

struct Connection {
    reader: AsyncMavlinkReader<OwnedReadHalf>,
    writer: OwnedWriteHalf,
}

/// The plant link as the core task sees it: connected or waiting for the next
/// connection.
pub struct PlantLink {
    connection: Option<Connection>,
    /// New connections from the task that keeps the link open.
    incoming: mpsc::Receiver<TcpStream>,
    /// Tells that task the current connection is gone.
    dropped: std::sync::Arc<Notify>,
}

impl PlantLink {
    /// Starts keeping `addr` open (`tcpout:` or `tcpin:`).
    pub fn open(addr: Address) -> anyhow::Result<PlantLink> {
        if !matches!(addr, Address::TcpOut(_) | Address::TcpIn(_)) {
            anyhow::bail!("{addr}: the plant link must be tcpout: or tcpin:");
        }
        let (tx, incoming) = mpsc::channel(1);
        let dropped = std::sync::Arc::new(Notify::new());
        let gone = dropped.clone();
        tokio::spawn(async move {
            let name = format!("plant link {addr}");
            reconnecting(
                &name,
                RETRY,
                || connect(&addr),
                |stream| {
                    let (tx, gone) = (tx.clone(), gone.clone());
                    async move {
                        if tx.send(stream).await.is_ok() {
                            gone.notified().await;
                        }
                    }
                },
            )
            .await;
        });
        Ok(PlantLink {
            connection: None,
            incoming,
            dropped,
        })
    }

    /// The next event: a message on the connection (a read error drops the
    /// connection and is returned) or, while there is none, the next connection.
    pub async fn next(&mut self) -> PlantEvent {
        let Some(c) = self.connection.as_mut() else {
            return match self.incoming.recv().await {
                Some(stream) => PlantEvent::Connected(stream),
                None => std::future::pending().await,
            };
        };
        loop {
            match c.reader.read_any_message::<MavMessage>().await {
                Ok((_, msg)) => return PlantEvent::Message(msg),
                Err(MessageReadError::Parse(_)) => continue,
                Err(e) => {
                    warn!("plant link closed: {e}");
                    self.drop_connection();
                    return PlantEvent::Closed;
                }
            }
        }
    }

    /// Takes `stream` as the connection, after writing `hello` (a HEARTBEAT) on it.
    pub async fn connected(&mut self, stream: TcpStream, hello: &[u8]) {
        let _ = stream.set_nodelay(true);
        let (r, w) = stream.into_split();
        self.connection = Some(Connection {
            reader: AsyncMavlinkReader::new(r),
            writer: w,
        });
        if self.write(hello).await {
            info!("plant link up");
        }
    }

    /// Takes the link out, leaving one that never connects in its place (not in
    /// lockstep a task on the runtime reads the link while the control thread writes).
    pub fn take(&mut self) -> PlantLink {
        let (_, incoming) = mpsc::channel(1);
        let idle = PlantLink {
            connection: None,
            incoming,
            dropped: std::sync::Arc::new(Notify::new()),
        };
        std::mem::replace(self, idle)
    }

    /// Writes one frame; a failure drops the connection (returns false).
    pub async fn write(&mut self, frame: &[u8]) -> bool {
        let Some(c) = self.connection.as_mut() else {
            return false;
        };
        if c.writer.write_all(frame).await.is_ok() {
            return true;
        }
        self.drop_connection();
        false
    }

    fn drop_connection(&mut self) {
        self.connection = None;
        self.dropped.notify_one();
    }
}

async fn connect(addr: &Address) -> std::io::Result<TcpStream> {
    match addr {
        Address::TcpOut(a) => TcpStream::connect(resolve(a)?).await,
        Address::TcpIn(a) => {
            let l = TcpListener::bind(resolve(a)?).await?;
            Ok(l.accept().await?.0)
        }
        _ => unreachable!("checked in PlantLink::open"),
    }
}
