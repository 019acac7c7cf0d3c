//! `cpgwalk run --live`: the bench's log served live over the Foxglove WebSocket protocol (the
//! `foxglove` crate's `WebSocketServer`), so Foxglove shows the bench as it walks.
//!
//! The server advertises exactly the log's channels ([`crate::bench_log::channels`]: the same
//! topics, schemas and encodings; a two-leg run's include a channel per leg,
//! `/bench/leg/<name>`) and is fed by the log's writer thread with the very bytes it writes to
//! the MCAP file, stamped with the same log time. The control loop never touches it.
//!
//! A slow or vanished viewer cannot hold anything up: publishing only hands each message to
//! every subscribed client's bounded queue ([`BACKLOG`] messages, allocated by the crate per
//! client), and when a queue is full the crate drops its oldest message to make room (see the
//! test below). Sending happens on the server's own thread ([`LiveServer::start`] gives it a
//! one-worker tokio runtime), where a client that does not read only fills its own queue.
//!
//! The crate speaks the published protocol under the subprotocol name `foxglove.sdk.v1` (the
//! Foxglove app and any current client offer it); a client that offers only the old name
//! `foxglove.websocket.v1` is refused at the handshake.

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{Context as _, Result};
use foxglove::{
    ChannelBuilder, Context, FoxgloveError, PartialMetadata, RawChannel, Schema, WebSocketServer,
    WebSocketServerHandle,
};

use crate::bench_log::ChannelSpec;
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

/// A running live-view server with the log's channels.
pub struct LiveServer {
    // Field order is drop order: the channels and the server before their runtime.
    channels: Vec<Arc<RawChannel>>,
    handle: Option<WebSocketServerHandle>,
    // The server and the channels hold it only weakly.
    _context: Arc<Context>,
    addr: SocketAddr,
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
        let host = match addr.ip() {
            IpAddr::V4(ip) => ip.to_string(),
            IpAddr::V6(ip) => format!("[{ip}]"),
        };
        let server = WebSocketServer::new()
            .name("cpgwalk run")
            .bind(host, addr.port())
            .context(&context)
            .message_backlog_size(backlog)
            .tokio_runtime(runtime.handle());
        let handle = runtime.block_on(server.start()).map_err(|e| match e {
            FoxgloveError::Bind(io) => bad_input(format!(
                "--live {addr}: cannot listen there ({io}); another program (perhaps another \
                 `cpgwalk run --live`) has the port, or the address is not this machine's: \
                 choose another with --live HOST:PORT"
            )),
            other => anyhow::anyhow!("cannot start the live view on {addr}: {other}"),
        })?;
        let addr = SocketAddr::new(addr.ip(), handle.port());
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
