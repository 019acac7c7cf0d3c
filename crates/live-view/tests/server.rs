//! The live view's server against a Foxglove WebSocket client (tungstenite): a client that
//! does not read loses the oldest messages and blocks nothing, a vanished client leaves the
//! server publishing, a taken port is the caller's error, and an old client hears why it is
//! refused.

use std::net::{SocketAddr, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bench_host::schema::ChannelSpec;
use live_view::front::OLD_SUBPROTOCOL;
use live_view::{LiveError, LiveServer, OnRefusal};
use serde_json::Value;
use tungstenite::Message;
use tungstenite::client::IntoClientRequest as _;

fn spec(topic: &'static str) -> ChannelSpec {
    ChannelSpec {
        topic: topic.to_string(),
        schema_name: "test.Blob",
        schema_encoding: "jsonschema",
        schema: br#"{"type":"object"}"#.to_vec(),
        message_encoding: "json",
    }
}

fn quiet() -> OnRefusal {
    Arc::new(|_, _| {})
}

fn start(channels: &[ChannelSpec], backlog: usize) -> LiveServer {
    LiveServer::start("127.0.0.1:0".parse().unwrap(), channels, backlog, quiet()).unwrap()
}

type Socket = tungstenite::WebSocket<TcpStream>;

/// Connects offering `subprotocol`: the socket, or the refusal's status and body.
fn try_connect(addr: SocketAddr, subprotocol: &str) -> Result<Socket, (u16, String)> {
    let mut request = format!("ws://{addr}").into_client_request().unwrap();
    request
        .headers_mut()
        .insert("sec-websocket-protocol", subprotocol.parse().unwrap());
    let stream = TcpStream::connect(addr).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(30)))
        .unwrap();
    match tungstenite::client(request, stream) {
        Ok((socket, response)) => {
            assert_eq!(response.headers()["sec-websocket-protocol"], subprotocol);
            Ok(socket)
        }
        Err(tungstenite::HandshakeError::Failure(tungstenite::Error::Http(response))) => Err((
            response.status().as_u16(),
            String::from_utf8_lossy(response.body().as_deref().unwrap_or_default()).into_owned(),
        )),
        Err(e) => panic!("{e}"),
    }
}

/// Connects with the published protocol's subprotocol and returns the socket.
fn connect(addr: SocketAddr) -> Socket {
    try_connect(addr, "foxglove.sdk.v1").unwrap()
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
    assert_eq!(subscriptions.len(), server.channel_count());
    let subscribe = serde_json::json!({"op": "subscribe", "subscriptions": subscriptions});
    socket
        .send(Message::Text(subscribe.to_string().into()))
        .unwrap();
    let started = Instant::now();
    while !(0..server.channel_count()).all(|i| server.wanted(i)) {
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
    let server = start(&[spec("/blob")], 16);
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
    let server = start(&[spec("/a"), spec("/b")], 16);
    let mut socket = connect(server.addr());
    subscribe_all(&mut socket, &server);
    drop(socket);
    for i in 0..1000 {
        server.publish((i % 2) as usize, i, b"{}");
    }
    // An index past the channels is neither wanted nor published.
    assert!(!server.wanted(2));
    server.publish(2, 0, b"{}");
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
fn a_taken_port_is_a_bind_error_naming_the_address() {
    let first = start(&[spec("/a")], 16);
    let err = LiveServer::start(first.addr(), &[spec("/a")], 16, quiet())
        .err()
        .expect("the port is taken");
    assert!(
        matches!(err, LiveError::Bind { addr, .. } if addr == first.addr()),
        "{err:?}"
    );
    assert!(err.to_string().contains(&first.addr().to_string()), "{err}");
    first.stop();
}

/// A client that offers only the old subprotocol name gets a 400 saying why, and the
/// server's owner hears of it with the client's address.
#[test]
fn an_old_client_is_refused_with_the_reason() {
    type Heard = Vec<(Option<SocketAddr>, String)>;
    let heard: Arc<Mutex<Heard>> = Arc::default();
    let on_refusal: OnRefusal = {
        let heard = Arc::clone(&heard);
        Arc::new(move |peer, text| heard.lock().unwrap().push((peer, text.to_owned())))
    };
    let server = LiveServer::start(
        "127.0.0.1:0".parse().unwrap(),
        &[spec("/a")],
        16,
        on_refusal,
    )
    .unwrap();
    let (status, body) = try_connect(server.addr(), OLD_SUBPROTOCOL).expect_err("refused");
    assert_eq!(status, 400);
    assert!(body.contains("old name of the same protocol"), "{body}");
    let heard = heard.lock().unwrap().clone();
    assert_eq!(heard.len(), 1);
    assert_eq!(heard[0].1, body);
    assert!(heard[0].0.is_some_and(|p| p.ip().is_loopback()));
    // A current client still gets through.
    let mut socket = connect(server.addr());
    subscribe_all(&mut socket, &server);
    server.stop();
}
