//! The bench's log served live over the Foxglove WebSocket protocol (the `foxglove` crate's
//! `WebSocketServer`), so Foxglove shows the bench as it walks: `cpgwalk run --live`, and any
//! other program that writes a `bench_host::BenchLog`.
//!
//! The server advertises exactly the log's channels (`bench_host::schema::channels`: the same
//! topics, schemas and encodings; a two-leg run's include a channel per leg,
//! `/bench/leg/<name>`) and is fed by the log's writer thread, as the log's
//! [`LogTap`], with the very bytes it writes to the MCAP file, stamped with the same log time.
//! The control loop never touches it.
//!
//! A slow or vanished viewer cannot hold anything up: publishing only hands each message to
//! every subscribed client's bounded queue ([`BACKLOG`] messages, allocated by the crate per
//! client), and when a queue is full the crate drops its oldest message to make room
//! (`tests/server.rs`). Sending happens on the server's own thread ([`LiveServer::start`]
//! gives it a one-worker tokio runtime), where a client that does not read only fills its own
//! queue.
//!
//! The crate's server listens on a loopback port of its own; the address asked for is a
//! small [`front`] that refuses, with a reason, the clients that offer only the protocol's old
//! subprotocol name. [`address`] parses the address and warns when it is not a loopback one.

pub mod address;
pub mod front;

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

use bench_host::LogTap;
use bench_host::schema::ChannelSpec;
use foxglove::{
    ChannelBuilder, Context, FoxgloveError, PartialMetadata, RawChannel, Schema, WebSocketServer,
    WebSocketServerHandle,
};

pub use address::{BadAddress, DEFAULT_ADDR, exposure_warning, parse_addr};
pub use front::{OnRefusal, refusal};

/// Messages queued per client before the oldest are dropped: a second at 1 kHz, ten at the
/// default 100 Hz, under 1 MB of `/bench/sample` messages.
pub const BACKLOG: usize = 1024;

/// How long the end of a run waits for the clients to be sent their close frames; a client
/// that does not read is cut off after it.
pub const CLOSE_WAIT: Duration = Duration::from_secs(1);

/// How long the end of a run leaves a subscribed client's queue to go out before the server
/// stops. The SDK's connection stops sending at the stop signal and drops what is still
/// queued, which was the run's last events (`done:` or the error) on a busy machine.
pub const LINGER: Duration = Duration::from_millis(250);

/// Why the live view cannot start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The address cannot be listened on: the port is taken, or the address is not this
    /// machine's (the caller's input).
    #[error("cannot listen on {addr} ({source})")]
    Bind {
        /// The address asked for.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
    /// The server's thread or its address could not be had.
    #[error("cannot start the live view's {what}: {source}")]
    Io {
        /// `"thread"` or `"address"`.
        what: &'static str,
        /// Why.
        source: std::io::Error,
    },
    /// The `foxglove` server or a channel could not be started.
    #[error("cannot start the live view{}: {source}", topic.as_ref().map(|t| format!("'s channel {t}")).unwrap_or_default())]
    Foxglove {
        /// The channel, if it was one.
        topic: Option<String>,
        /// Why.
        source: FoxgloveError,
    },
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
    /// Binds `addr` and starts serving `channels`, with `backlog` messages queued per client;
    /// `on_refusal` hears of each viewer the [`front`] refuses.
    ///
    /// # Errors
    /// [`LiveError::Bind`] for a port that cannot be bound (taken, or not permitted); the
    /// others when the machine cannot start a thread or the server.
    pub fn start(
        addr: SocketAddr,
        channels: &[ChannelSpec],
        backlog: usize,
        on_refusal: OnRefusal,
    ) -> Result<Self, LiveError> {
        let io = |what| move |source| LiveError::Io { what, source };
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("live-view")
            .enable_all()
            .build()
            .map_err(io("thread"))?;
        let context = Context::new();
        // The address asked for is the front's; the crate's server is on a loopback port.
        let listener = runtime
            .block_on(tokio::net::TcpListener::bind(addr))
            .map_err(|source| LiveError::Bind { addr, source })?;
        let addr = listener.local_addr().map_err(io("address"))?;
        let loopback: IpAddr = match addr.ip() {
            IpAddr::V6(_) => std::net::Ipv6Addr::LOCALHOST.into(),
            IpAddr::V4(_) => std::net::Ipv4Addr::LOCALHOST.into(),
        };
        let server = WebSocketServer::new()
            .name("cpgwalk run")
            .bind(loopback.to_string(), 0)
            .context(&context)
            .message_backlog_size(backlog)
            .tokio_runtime(runtime.handle());
        let handle = runtime
            .block_on(server.start())
            .map_err(|source| LiveError::Foxglove {
                topic: None,
                source,
            })?;
        let inner = SocketAddr::new(loopback, handle.port());
        let front = runtime.spawn(front::serve(listener, inner, on_refusal));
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
                    .map_err(|source| LiveError::Foxglove {
                        topic: Some(spec.topic.clone()),
                        source,
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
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

    /// The number of channels it serves.
    pub fn channel_count(&self) -> usize {
        self.channels.len()
    }

    /// Whether any client is subscribed to channel `index` (else publishing it does nothing;
    /// an index past the channels is never wanted).
    pub fn wanted(&self, index: usize) -> bool {
        self.channels.get(index).is_some_and(|c| c.has_sinks())
    }

    /// Hands one message of channel `index` to its subscribers' queues; never blocks (an
    /// index past the channels is dropped).
    pub fn publish(&self, index: usize, log_time_ns: u64, payload: &[u8]) {
        if let Some(channel) = self.channels.get(index) {
            channel.log_with_meta(
                payload,
                PartialMetadata {
                    log_time: Some(log_time_ns),
                },
            );
        }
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
