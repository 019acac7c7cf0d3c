//! The front on the address asked for: it reads each connection's WebSocket handshake
//! request, hands a connection that offers a subprotocol name the `foxglove` crate's server
//! accepts to that server byte for byte, and answers any other with a 400 whose text
//! ([`refusal`]) names the subprotocol it offered, the one needed and the client versions that
//! speak each.
//!
//! The crate speaks the published protocol under the subprotocol names `foxglove.sdk.v1` and
//! `foxglove.sdk.v1.1` (the Foxglove app and any current client offer them) and has no setting
//! for the names it accepts (`foxglove` 0.30, `websocket/handshake.rs`: the names are
//! constants). A client that offers only the old name of the same protocol,
//! `foxglove.websocket.v1` (Foxglove Studio before the rename, Lichtblick before its PR #819;
//! foxglove/ros-foxglove-bridge#382), would get the crate's misleading "Missing expected
//! sec-websocket-protocol header".

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use tokio::net::tcp::{OwnedReadHalf, OwnedWriteHalf};
use tokio::net::{TcpListener, TcpStream};

/// The subprotocol names the `foxglove` crate's server accepts.
pub const CURRENT_SUBPROTOCOLS: [&str; 2] = ["foxglove.sdk.v1", "foxglove.sdk.v1.1"];

/// The old name of the same protocol.
pub const OLD_SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// The longest handshake request the front reads (bytes).
const MAX_REQUEST: usize = 16 * 1024;

/// How long the front waits for a handshake request.
const REQUEST_WAIT: Duration = Duration::from_secs(10);

/// What the front is told of each refused viewer: its address (if known) and the refusal's
/// text.
pub type OnRefusal = Arc<dyn Fn(Option<SocketAddr>, &str) + Send + Sync>;

/// The subprotocols a handshake request offers (every `sec-websocket-protocol` header's
/// comma-separated names), or `None` while the request's head is not complete.
pub fn offered_subprotocols(request: &[u8]) -> Option<Vec<String>> {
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

/// Whether a client offering `offered` is handed to the crate's server.
pub fn accepted(offered: &[String]) -> bool {
    offered
        .iter()
        .any(|o| CURRENT_SUBPROTOCOLS.contains(&o.as_str()))
}

/// What the front answers a client that offers none of [`CURRENT_SUBPROTOCOLS`] (`offered`:
/// its names), for the client and for the operator.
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
async fn pipe(from: OwnedReadHalf, to: OwnedWriteHalf) {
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
async fn write_all(to: &OwnedWriteHalf, mut bytes: &[u8]) -> bool {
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
async fn front_connection(client: TcpStream, inner: SocketAddr, on_refusal: OnRefusal) {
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
    if !accepted(&offered) {
        let text = refusal(&offered);
        on_refusal(peer, &text);
        let response = format!(
            "HTTP/1.1 400 Bad Request\r\ncontent-type: text/plain; charset=utf-8\r\n\
             content-length: {}\r\nconnection: close\r\n\r\n{text}",
            text.len()
        );
        let _ = write_all(&to_client, response.as_bytes()).await;
        return;
    }
    let Ok(server) = TcpStream::connect(inner).await else {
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
pub(crate) async fn serve(listener: TcpListener, inner: SocketAddr, on_refusal: OnRefusal) {
    loop {
        if let Ok((client, _)) = listener.accept().await {
            let _ = client.set_nodelay(true);
            tokio::spawn(front_connection(client, inner, Arc::clone(&on_refusal)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_handshake_offers_the_names_of_every_subprotocol_header() {
        let partial = b"GET / HTTP/1.1\r\nSec-WebSocket-Protocol: foxglove.sdk.v1\r\n";
        assert_eq!(
            offered_subprotocols(partial),
            None,
            "the head is not complete"
        );
        let request =
            b"GET / HTTP/1.1\r\nHost: x\r\nSec-WebSocket-Protocol: a, foxglove.sdk.v1\r\n\
                        sec-websocket-protocol:b\r\n\r\nbody: c";
        let offered = offered_subprotocols(request).unwrap();
        assert_eq!(offered, ["a", "foxglove.sdk.v1", "b"]);
        assert!(accepted(&offered));
        assert_eq!(
            offered_subprotocols(b"GET / HTTP/1.1\r\nHost: x\r\n\r\n"),
            Some(vec![])
        );
        assert!(!accepted(&[]));
        assert!(!accepted(&[OLD_SUBPROTOCOL.to_string()]));
    }

    #[test]
    fn a_refusal_names_what_was_offered_and_what_is_needed() {
        let none = refusal(&[]);
        assert!(none.contains("offered no WebSocket subprotocol"), "{none}");
        assert!(none.contains("foxglove.sdk.v1"), "{none}");
        assert!(!none.contains("old name"), "{none}");
        let old = refusal(&[OLD_SUBPROTOCOL.to_string()]);
        assert!(
            old.contains("only the subprotocol foxglove.websocket.v1"),
            "{old}"
        );
        assert!(old.contains("old name of the same protocol"), "{old}");
        assert!(old.contains("PR #819"), "{old}");
    }
}
