//! `cpgwalk run --live`: the bench's log served live over the Foxglove WebSocket protocol (the
//! `foxglove` crate's `WebSocketServer`), so Foxglove shows the bench as it walks.
//!
//! The server advertises exactly the log's channels (`bench_host::schema::channels`: the same
//! topics, schemas and encodings; a two-leg run's include a channel per leg,
//! `/bench/leg/<name>`) and is fed by the log's writer thread, as the log's `LogTap`, with the
//! very bytes it writes to the MCAP file, stamped with the same log time. The control loop
//! never touches it.
//!
//! A slow or vanished viewer cannot hold anything up: publishing only hands each message to
//! every subscribed client's bounded queue ([`BACKLOG`] messages, allocated by the crate per
//! client), and when a queue is full the crate drops its oldest message to make room (see the
//! test below). Sending happens on the server's own thread ([`LiveServer::start`] gives it a
//! one-worker tokio runtime), where a client that does not read only fills its own queue.
//!
//! The crate speaks the published protocol under the subprotocol names `foxglove.sdk.v1` and
//! `foxglove.sdk.v1.1` (the Foxglove app and any current client offer them) and has no setting
//! for the names it accepts (`foxglove` 0.30, `websocket/handshake.rs`: the names are
//! constants). A client that offers only the old name of the same protocol,
//! `foxglove.websocket.v1` (Foxglove Studio before the rename, Lichtblick before its PR #819;
//! foxglove/ros-foxglove-bridge#382), would get the crate's misleading "Missing expected
//! sec-websocket-protocol header". So the crate's server listens on a loopback port of its own
//! and the address asked for is a small front ([`front`]): it reads each connection's
//! handshake request, hands a connection that offers a current name to the crate's server
//! byte for byte, and answers any other with a 400 whose text names the subprotocol it offered,
//! the one needed and the client versions that speak each ([`refusal`]); the run's stderr says
//! so too.

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context as _, Result};
use foxglove::{
    ChannelBuilder, Context, FoxgloveError, PartialMetadata, RawChannel, Schema, WebSocketServer,
    WebSocketServerHandle,
};

use bench_host::LogTap;
use bench_host::schema::ChannelSpec;

use crate::failure::bad_input;

/// The address `--live` alone serves on: Foxglove's default.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// Messages queued per client before the oldest are dropped: a second at 1 kHz, ten at the
/// default 100 Hz, under 1 MB of `/bench/sample` messages.
pub const BACKLOG: usize = 1024;

/// How long the end of a run waits for the clients to be sent their close frames; a client
/// that does not read is cut off after it.
const CLOSE_WAIT: Duration = Duration::from_secs(1);

/// How long the end of a run leaves a subscribed client's queue to go out before the server
/// stops. The SDK's connection stops sending at the stop signal and drops what is still
/// queued, which was the run's last events (`done:` or the error) on a busy machine.
const LINGER: Duration = Duration::from_millis(250);

/// Parses `--live`'s value: `IP:PORT`, or `localhost:PORT`.
pub fn parse_addr(text: &str) -> Result<SocketAddr, String> {
    let text = text.trim();
    let parsed = match text.strip_prefix("localhost:") {
        Some(port) => port
            .parse::<u16>()
            .map(|p| SocketAddr::from(([127, 0, 0, 1], p)))
            .ok(),
        None => text.parse::<SocketAddr>().ok(),
    };
    parsed.ok_or_else(|| {
        format!(
            "`{text}` is not an address to serve on: expected HOST:PORT with an IP address or \
             localhost, e.g. {DEFAULT_ADDR}, 0.0.0.0:8765 or [::1]:8765"
        )
    })
}

/// The warning for serving on `addr` when it is not a loopback address (`0.0.0.0`, a LAN
/// address): anyone who can reach the port can watch the bench.
pub fn exposure_warning(addr: SocketAddr) -> Option<String> {
    (!addr.ip().is_loopback()).then(|| {
        format!(
            "warning: --live {addr}: the bench is now reachable from the network: anyone who can \
             reach this machine's port {} sees the live view (serve on 127.0.0.1:{} to keep it \
             on this machine)",
            addr.port(),
            addr.port()
        )
    })
}

/// The subprotocol names the `foxglove` crate's server accepts.
const CURRENT_SUBPROTOCOLS: [&str; 2] = ["foxglove.sdk.v1", "foxglove.sdk.v1.1"];

/// The old name of the same protocol.
const OLD_SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// The longest handshake request the front reads (bytes).
const MAX_REQUEST: usize = 16 * 1024;

/// How long the front waits for a handshake request.
const REQUEST_WAIT: Duration = Duration::from_secs(10);

/// The subprotocols a handshake request offers (every `sec-websocket-protocol` header's
/// comma-separated names), or `None` while the request's head is not complete.
fn offered_subprotocols(request: &[u8]) -> Option<Vec<String>> {
    let end = request.windows(4).position(|w| w == b"\r\n\r\n")?;
    let head = String::from_utf8_lossy(&request[..end]);
    Some(
        head.lines()
            .skip(1)
            .filter_map(|line| line.split_once(':'))
            .filter(|(name, _)| name.trim().eq_ignore_ascii_case("sec-websocket-protocol"))
            .flat_map(|(_, value)| value.split(','))
            .map(|name| name.trim().to_string())
            .filter(|name| !name.is_empty())
            .collect(),
    )
}

/// What the front answers a client that offers none of [`CURRENT_SUBPROTOCOLS`] (`offered`:
/// its names), for the client and for the run's stderr.
pub fn refusal(offered: &[String]) -> String {
    let what = if offered.is_empty() {
        "no WebSocket subprotocol".to_string()
    } else {
        format!("only the subprotocol {}", offered.join(", "))
    };
    let old = if offered.iter().any(|o| o == OLD_SUBPROTOCOL) {
        format!(
            " {OLD_SUBPROTOCOL} is the old name of the same protocol: older Foxglove Studio \
             releases and Lichtblick before its PR #819 offer only it, and the foxglove crate \
             this server is built on accepts only the new names."
        )
    } else {
        String::new()
    };
    format!(
        "this cpgwalk live view speaks the Foxglove WebSocket protocol under the subprotocol \
         name {} (or {}), and the client offered {what}.{old} Connect with a current Foxglove \
         app, a Lichtblick release with its PR #819, or any client that offers {}.",
        CURRENT_SUBPROTOCOLS[0], CURRENT_SUBPROTOCOLS[1], CURRENT_SUBPROTOCOLS[0]
    )
}

/// Copies `from` to `to` until `from` ends, with the readiness calls of tokio's `net`.
async fn pipe(from: tokio::net::tcp::OwnedReadHalf, to: tokio::net::tcp::OwnedWriteHalf) {
    let mut buf = vec![0u8; 64 * 1024];
    loop {
        if from.readable().await.is_err() {
            return;
        }
        let n = match from.try_read(&mut buf) {
            Ok(0) => return,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => continue,
            Err(_) => return,
        };
        if !write_all(&to, &buf[..n]).await {
            return;
        }
    }
}

/// Writes all of `bytes` to `to`; false when the connection is gone.
async fn write_all(to: &tokio::net::tcp::OwnedWriteHalf, mut bytes: &[u8]) -> bool {
    while !bytes.is_empty() {
        if to.writable().await.is_err() {
            return false;
        }
        match to.try_write(bytes) {
            Ok(n) => bytes = &bytes[n..],
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            Err(_) => return false,
        }
    }
    true
}

/// One connection at the front: its handshake request read, then handed to the crate's server
/// at `inner` (the request's bytes first, then both ways until either side closes), or
/// refused with a 400 that says why.
async fn front_connection(client: tokio::net::TcpStream, inner: SocketAddr) {
    let peer = client.peer_addr().ok();
    let (from_client, to_client) = client.into_split();
    let mut request = Vec::new();
    let mut buf = vec![0u8; 4096];
    let offered = loop {
        if let Some(offered) = offered_subprotocols(&request) {
            break offered;
        }
        if request.len() > MAX_REQUEST {
            return;
        }
        match tokio::time::timeout(REQUEST_WAIT, from_client.readable()).await {
            Ok(Ok(())) => {}
            _ => return,
        }
        match from_client.try_read(&mut buf) {
            Ok(0) => return,
            Ok(n) => request.extend_from_slice(&buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            Err(_) => return,
        }
    };
    if !offered
        .iter()
        .any(|o| CURRENT_SUBPROTOCOLS.contains(&o.as_str()))
    {
        let text = refusal(&offered);
        eprintln!(
            "live view: refused a viewer{}: {text}",
            peer.map(|p| format!(" from {p}")).unwrap_or_default()
        );
        let response = format!(
            "HTTP/1.1 400 Bad Request\r\ncontent-type: text/plain; charset=utf-8\r\n\
             content-length: {}\r\nconnection: close\r\n\r\n{text}",
            text.len()
        );
        let _ = write_all(&to_client, response.as_bytes()).await;
        return;
    }
    let Ok(server) = tokio::net::TcpStream::connect(inner).await else {
        return;
    };
    let _ = server.set_nodelay(true);
    let (from_server, to_server) = server.into_split();
    if !write_all(&to_server, &request).await {
        return;
    }
    let up = tokio::spawn(pipe(from_client, to_server));
    pipe(from_server, to_client).await;
    up.abort();
}

/// The front on `listener`: every connection to [`front_connection`].
async fn front(listener: tokio::net::TcpListener, inner: SocketAddr) {
    loop {
        if let Ok((client, _)) = listener.accept().await {
            let _ = client.set_nodelay(true);
            tokio::spawn(front_connection(client, inner));
        }
    }
}

/// A running live-view server with the log's channels.
pub struct LiveServer {
    // Field order is drop order: the channels and the server before their runtime.
    channels: Vec<Arc<RawChannel>>,
    handle: Option<WebSocketServerHandle>,
    // The server and the channels hold it only weakly.
    _context: Arc<Context>,
    addr: SocketAddr,
    front: tokio::task::JoinHandle<()>,
    runtime: tokio::runtime::Runtime,
}

impl LiveServer {
    /// Binds `addr` and starts serving `channels`, with `backlog` messages queued per client.
    /// A port that cannot be bound (taken, or not permitted) is bad input naming `--live`.
    pub fn start(addr: SocketAddr, channels: &[ChannelSpec], backlog: usize) -> Result<Self> {
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("live-view")
            .enable_all()
            .build()
            .context("cannot start the live view's thread")?;
        let context = Context::new();
        // The address asked for is the front's; the crate's server is on a loopback port.
        let listener = runtime
            .block_on(tokio::net::TcpListener::bind(addr))
            .map_err(|io| {
                bad_input(format!(
                    "--live {addr}: cannot listen there ({io}); another program (perhaps another \
                     `cpgwalk run --live`) has the port, or the address is not this machine's: \
                     choose another with --live HOST:PORT"
                ))
            })?;
        let addr = listener.local_addr().context("the live view's address")?;
        let loopback = match addr.ip() {
            IpAddr::V6(_) => "::1",
            IpAddr::V4(_) => "127.0.0.1",
        };
        let server = WebSocketServer::new()
            .name("cpgwalk run")
            .bind(loopback, 0)
            .context(&context)
            .message_backlog_size(backlog)
            .tokio_runtime(runtime.handle());
        let handle = runtime
            .block_on(server.start())
            .map_err(|e: FoxgloveError| anyhow::anyhow!("cannot start the live view: {e}"))?;
        let inner = SocketAddr::new(
            loopback.parse().context("the loopback address")?,
            handle.port(),
        );
        let front = runtime.spawn(front(listener, inner));
        let channels = channels
            .iter()
            .map(|spec| {
                ChannelBuilder::new(spec.topic.as_str())
                    .schema(Schema::new(
                        spec.schema_name,
                        spec.schema_encoding,
                        spec.schema.clone(),
                    ))
                    .message_encoding(spec.message_encoding)
                    .context(&context)
                    .build_raw()
                    .with_context(|| format!("cannot create the live channel {}", spec.topic))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            channels,
            handle: Some(handle),
            _context: context,
            addr,
            front,
            runtime,
        })
    }

    /// The address it serves on (with the port the system chose for port 0).
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// Whether any client is subscribed to channel `index` (else publishing it does nothing).
    pub fn wanted(&self, index: usize) -> bool {
        self.channels[index].has_sinks()
    }

    /// Hands one message of channel `index` to its subscribers' queues; never blocks.
    pub fn publish(&self, index: usize, log_time_ns: u64, payload: &[u8]) {
        self.channels[index].log_with_meta(
            payload,
            PartialMetadata {
                log_time: Some(log_time_ns),
            },
        );
    }

    /// Closes every connection: with a client subscribed, first leaves [`LINGER`] for the
    /// queued messages to go out; then waits up to [`CLOSE_WAIT`] for the close frames to go
    /// out, and cuts off whoever is left (a client that stopped reading).
    pub fn stop(mut self) {
        if let Some(handle) = self.handle.take() {
            if self.channels.iter().any(|c| c.has_sinks()) {
                std::thread::sleep(LINGER);
            }
            let shutdown = handle.stop();
            let _ = self
                .runtime
                .block_on(async { tokio::time::timeout(CLOSE_WAIT, shutdown.wait()).await });
        }
        self.front.abort();
    }
}

/// The log's writer feeds the live view.
impl LogTap for LiveServer {
    fn wanted(&self, index: usize) -> bool {
        LiveServer::wanted(self, index)
    }

    fn publish(&self, index: usize, log_time_ns: u64, payload: &[u8]) {
        LiveServer::publish(self, index, log_time_ns, payload);
    }

    fn close(self: Box<Self>) {
        self.stop();
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        for channel in &self.channels {
            channel.close();
        }
    }
}

#[cfg(test)]
mod tests {
    use std::net::TcpStream;
    use std::time::Instant;

    use serde_json::Value;
    use tungstenite::Message;
    use tungstenite::client::IntoClientRequest as _;

    use super::*;

    fn spec(topic: &'static str) -> ChannelSpec {
        ChannelSpec {
            topic: topic.to_string(),
            schema_name: "test.Blob",
            schema_encoding: "jsonschema",
            schema: br#"{"type":"object"}"#.to_vec(),
            message_encoding: "json",
        }
    }

    type Socket = tungstenite::WebSocket<TcpStream>;

    /// Connects with the published protocol's subprotocol and returns the socket.
    fn connect(addr: SocketAddr) -> Socket {
        let mut request = format!("ws://{addr}").into_client_request().unwrap();
        request
            .headers_mut()
            .insert("sec-websocket-protocol", "foxglove.sdk.v1".parse().unwrap());
        let stream = TcpStream::connect(addr).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(30)))
            .unwrap();
        let (socket, response) = tungstenite::client(request, stream).unwrap();
        assert_eq!(
            response.headers()["sec-websocket-protocol"],
            "foxglove.sdk.v1"
        );
        socket
    }

    fn read_json(socket: &mut Socket) -> Value {
        loop {
            match socket.read().unwrap() {
                Message::Text(t) => return serde_json::from_str(&t).unwrap(),
                Message::Ping(_) | Message::Pong(_) => {}
                other => panic!("expected a JSON message, got {other:?}"),
            }
        }
    }

    /// Reads serverInfo and advertise, subscribes to every channel, and waits until the
    /// server has the subscription.
    fn subscribe_all(socket: &mut Socket, server: &LiveServer) {
        assert_eq!(read_json(socket)["op"], "serverInfo");
        let advertise = read_json(socket);
        assert_eq!(advertise["op"], "advertise");
        let subscriptions: Vec<Value> = advertise["channels"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
            .map(|(i, c)| serde_json::json!({"id": i, "channelId": c["id"]}))
            .collect();
        let subscribe = serde_json::json!({"op": "subscribe", "subscriptions": subscriptions});
        socket
            .send(Message::Text(subscribe.to_string().into()))
            .unwrap();
        let started = Instant::now();
        while !(0..server.channels.len()).all(|i| server.wanted(i)) {
            assert!(
                started.elapsed() < Duration::from_secs(30),
                "no subscription"
            );
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// The sequence number a test message carries in its first 8 bytes.
    fn sequence(frame: &[u8]) -> u64 {
        assert_eq!(frame[0], 1, "messageData opcode");
        u64::from_le_bytes(frame[13..21].try_into().unwrap())
    }

    /// A client that subscribes and then reads nothing: publishing 2000 messages of 64 KiB
    /// (125 MiB, far beyond the socket buffers and the 16-message queue) still returns, and
    /// once the client reads it finds the newest messages, with the oldest dropped.
    #[test]
    fn a_client_that_does_not_read_loses_the_oldest_messages_and_blocks_nothing() {
        let server =
            LiveServer::start("127.0.0.1:0".parse().unwrap(), &[spec("/blob")], 16).unwrap();
        let mut socket = connect(server.addr());
        subscribe_all(&mut socket, &server);
        const COUNT: u64 = 2000;
        let publisher = std::thread::spawn(move || {
            let mut payload = vec![b' '; 64 * 1024];
            for i in 0..COUNT {
                payload[..8].copy_from_slice(&i.to_le_bytes());
                server.publish(0, i, &payload);
            }
            server
        });
        // Generous: publishing is memcpy-fast; this only catches a publisher that waits for
        // the client, which would never finish while the client does not read.
        let started = Instant::now();
        while !publisher.is_finished() {
            assert!(
                started.elapsed() < Duration::from_secs(60),
                "publishing waited for the client"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        let server = publisher.join().unwrap();
        let mut seen = Vec::new();
        while seen.last() != Some(&(COUNT - 1)) {
            match socket.read().unwrap() {
                Message::Binary(frame) => seen.push(sequence(&frame)),
                Message::Ping(_) | Message::Pong(_) | Message::Text(_) => {}
                other => panic!("unexpected {other:?}"),
            }
        }
        assert!(
            (seen.len() as u64) < COUNT,
            "{} of {COUNT} delivered: nothing was dropped",
            seen.len()
        );
        assert!(seen.windows(2).all(|w| w[0] < w[1]), "in order");
        server.stop();
    }

    /// A client that vanishes without closing leaves the server publishing and stopping.
    #[test]
    fn a_vanished_client_does_not_stop_publishing() {
        let server = LiveServer::start(
            "127.0.0.1:0".parse().unwrap(),
            &[spec("/a"), spec("/b")],
            16,
        )
        .unwrap();
        let mut socket = connect(server.addr());
        subscribe_all(&mut socket, &server);
        drop(socket);
        for i in 0..1000 {
            server.publish((i % 2) as usize, i, b"{}");
        }
        let mut second = connect(server.addr());
        subscribe_all(&mut second, &server);
        server.publish(1, 7, b"{\"x\":1}");
        let frame = loop {
            if let Message::Binary(frame) = second.read().unwrap() {
                break frame;
            }
        };
        assert_eq!(u64::from_le_bytes(frame[5..13].try_into().unwrap()), 7);
        assert_eq!(&frame[13..], b"{\"x\":1}");
        server.stop();
    }

    #[test]
    fn a_taken_port_is_bad_input() {
        let first = LiveServer::start("127.0.0.1:0".parse().unwrap(), &[spec("/a")], 16).unwrap();
        let err = LiveServer::start(first.addr(), &[spec("/a")], 16)
            .err()
            .expect("the port is taken");
        assert_eq!(crate::failure::exit_code(&err), 2);
        assert!(err.to_string().contains("--live"), "{err}");
        first.stop();
    }

    #[test]
    fn only_a_loopback_address_binds_without_a_warning() {
        for quiet in ["127.0.0.1:8765", "[::1]:8765", "localhost:9000"] {
            assert_eq!(
                exposure_warning(parse_addr(quiet).unwrap()),
                None,
                "{quiet}"
            );
        }
        for exposed in ["0.0.0.0:8765", "192.168.1.5:8765", "[::]:8765"] {
            let w = exposure_warning(parse_addr(exposed).unwrap()).expect(exposed);
            assert!(w.contains("reachable from the network"), "{w}");
        }
    }

    #[test]
    fn addresses_parse() {
        assert_eq!(
            parse_addr(DEFAULT_ADDR).unwrap(),
            SocketAddr::from(([127, 0, 0, 1], 8765))
        );
        assert_eq!(
            parse_addr("localhost:9000").unwrap(),
            SocketAddr::from(([127, 0, 0, 1], 9000))
        );
        assert!(parse_addr("[::1]:8765").unwrap().is_ipv6());
        for bad in ["", "8765", "127.0.0.1", "127.0.0.1:99999", "example.org:80"] {
            assert!(parse_addr(bad).is_err(), "{bad}");
        }
    }
}
