//! `cpgwalk run --live`: the flag's glue to `crates/live-view`, which serves the bench's log
//! over the Foxglove WebSocket protocol: its address parsed for clap, the server started
//! with the run's channels (a port that cannot be bound is bad input naming `--live`), and
//! the viewers it refuses reported on stderr.

use std::net::SocketAddr;
use std::sync::Arc;

use anyhow::Result;
use bench_host::schema::ChannelSpec;
use live_view::{LiveError, LiveServer};

use crate::failure::bad_input;

pub use live_view::{BACKLOG, DEFAULT_ADDR};

/// Parses `--live`'s value: `IP:PORT`, or `localhost:PORT` (clap's value parser).
pub fn parse_addr(text: &str) -> Result<SocketAddr, String> {
    live_view::parse_addr(text).map_err(|e| e.to_string())
}

/// The warning for serving on `addr` when it is not a loopback address.
pub fn exposure_warning(addr: SocketAddr) -> Option<String> {
    live_view::exposure_warning(addr).map(|w| format!("warning: --live {addr}: {w}"))
}

/// The live view on `addr`, serving `channels` with `backlog` messages queued per client.
pub fn start(addr: SocketAddr, channels: &[ChannelSpec], backlog: usize) -> Result<LiveServer> {
    let on_refusal = Arc::new(|peer: Option<SocketAddr>, text: &str| {
        eprintln!(
            "live view: refused a viewer{}: {text}",
            peer.map(|p| format!(" from {p}")).unwrap_or_default()
        );
    });
    LiveServer::start(addr, channels, backlog, on_refusal).map_err(|e| match e {
        LiveError::Bind { addr, source } => bad_input(format!(
            "--live {addr}: cannot listen there ({source}); another program (perhaps another \
             `cpgwalk run --live`) has the port, or the address is not this machine's: \
             choose another with --live HOST:PORT"
        )),
        e => e.into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_taken_port_is_bad_input_naming_the_flag() {
        let first = start("127.0.0.1:0".parse().unwrap(), &[], 16).unwrap();
        let err = start(first.addr(), &[], 16)
            .err()
            .expect("the port is taken");
        assert_eq!(crate::failure::exit_code(&err), 2);
        assert!(err.to_string().starts_with("--live 127.0.0.1:"), "{err}");
        first.stop();
    }

    #[test]
    fn the_exposure_warning_names_the_flag_and_the_address() {
        assert_eq!(exposure_warning("127.0.0.1:8765".parse().unwrap()), None);
        let w = exposure_warning("0.0.0.0:8765".parse().unwrap()).unwrap();
        assert!(
            w.starts_with("warning: --live 0.0.0.0:8765: the bench is now reachable"),
            "{w}"
        );
    }
}
