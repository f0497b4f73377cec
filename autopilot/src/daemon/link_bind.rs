//! Binding a ground-station link at start, so that a busy port or a host that does not
//! resolve stops the daemon with the link's name.

use std::net::SocketAddr;

use link::{Address, resolve};
use tokio::net::{TcpListener, UdpSocket};

/// A ground-station link opened at start: its socket bound, its peer resolved.
#[derive(Debug)]
pub enum Bound {
    /// `udpin:` (peer learned from the sender) or `udpout:`/`udpbcast:` (fixed peer).
    Udp(UdpSocket, Option<SocketAddr>),
    /// `tcpin:`: any number of clients.
    TcpIn(TcpListener),
    /// `tcpout:`: the server's address, resolved once at start and again at each
    /// reconnection.
    TcpOut(String),
    /// `serial:DEVICE:BAUD`.
    Serial(String, u32),
}

/// Binds (or resolves) a ground-station link at start, so that a busy port or a host
/// that does not resolve stops the daemon with the link's name rather than leaving it
/// unreachable. A serial device may be absent at start (it is reopened until it comes).
pub async fn bind(addr: &Address) -> std::io::Result<Bound> {
    Ok(match addr {
        Address::UdpIn(a) => Bound::Udp(UdpSocket::bind(resolve(a)?).await?, None),
        Address::UdpOut(a) => {
            let peer = resolve(a)?;
            let any: SocketAddr = if peer.is_ipv4() {
                "0.0.0.0:0"
            } else {
                "[::]:0"
            }
            .parse()
            .expect("literal");
            let sock = UdpSocket::bind(any).await?;
            // `udpbcast:` sends to a broadcast address.
            sock.set_broadcast(true)?;
            Bound::Udp(sock, Some(peer))
        }
        Address::TcpIn(a) => Bound::TcpIn(TcpListener::bind(resolve(a)?).await?),
        Address::TcpOut(a) => {
            resolve(a)?;
            Bound::TcpOut(a.clone())
        }
        Address::Serial(dev, baud) => Bound::Serial(dev.clone(), *baud),
    })
}
