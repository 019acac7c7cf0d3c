//! The address the live view serves on: parsed from `HOST:PORT` text, and the warning that a
//! non-loopback address exposes the bench to the network.

use std::net::SocketAddr;

/// The address the live view serves on by default: Foxglove's default.
pub const DEFAULT_ADDR: &str = "127.0.0.1:8765";

/// Text that is not an address to serve on.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "`{0}` is not an address to serve on: expected HOST:PORT with an IP address or localhost, \
     e.g. {DEFAULT_ADDR}, 0.0.0.0:8765 or [::1]:8765"
)]
pub struct BadAddress(pub String);

/// Parses `IP:PORT`, or `localhost:PORT` (surrounding spaces ignored).
///
/// # Errors
/// [`BadAddress`]: anything else (a host name, no port, a port above 65535).
pub fn parse_addr(text: &str) -> Result<SocketAddr, BadAddress> {
    let text = text.trim();
    let parsed = match text.strip_prefix("localhost:") {
        Some(port) => port
            .parse::<u16>()
            .map(|p| SocketAddr::from(([127, 0, 0, 1], p)))
            .ok(),
        None => text.parse::<SocketAddr>().ok(),
    };
    parsed.ok_or_else(|| BadAddress(text.to_owned()))
}

/// The warning for serving on `addr` when it is not a loopback address (`0.0.0.0`, a LAN
/// address): anyone who can reach the port can watch the bench. The caller says which
/// address (and which option set it) before it.
pub fn exposure_warning(addr: SocketAddr) -> Option<String> {
    (!addr.ip().is_loopback()).then(|| {
        format!(
            "the bench is now reachable from the network: anyone who can reach this machine's \
             port {} sees the live view (serve on 127.0.0.1:{} to keep it on this machine)",
            addr.port(),
            addr.port()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
            parse_addr(" localhost:9000 ").unwrap(),
            SocketAddr::from(([127, 0, 0, 1], 9000))
        );
        assert!(parse_addr("[::1]:8765").unwrap().is_ipv6());
        for bad in ["", "8765", "127.0.0.1", "127.0.0.1:99999", "example.org:80"] {
            assert_eq!(parse_addr(bad), Err(BadAddress(bad.to_owned())), "{bad}");
        }
    }
}
