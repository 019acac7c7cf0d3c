//! `cpgwalk run --live` against `cpgwalk emulate` over a pty, watched by a small Foxglove
//! WebSocket client written here from the published protocol (tungstenite for the WebSocket):
//! it sees `serverInfo`, the advertised channels (the MCAP log's, schemas and all), subscribes,
//! and receives `messageData` whose payloads are the log's own bytes. A viewer that stops
//! reading, or vanishes, does not delay the loop.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::process::{Child, ExitStatus, Output, Stdio};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tungstenite::client::IntoClientRequest as _;
use tungstenite::{Message, WebSocket};

use crate::bench::{
    Emulator, assert_completed, example_gait, fast_bus, machine_too_loaded, read_log,
};
use crate::util::{cpgwalk, s, temp_dir};

/// A `cpgwalk run --live 127.0.0.1:0` whose stderr is read as it runs.
struct LiveRun {
    child: Child,
    stderr: Receiver<String>,
    seen: Vec<String>,
    addr: SocketAddr,
}

impl LiveRun {
    /// Starts the run and waits for the address it serves on (port 0: the system picks a free
    /// one, which the run prints).
    fn start(args: &[&str]) -> Self {
        let mut child = cpgwalk()
            .arg("run")
            .args(args)
            .args(["--live", "127.0.0.1:0"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let pipe = child.stderr.take().unwrap();
        let (tx, stderr) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(pipe).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let mut seen = Vec::new();
        let addr = loop {
            let line = stderr
                .recv_timeout(Duration::from_secs(60))
                .unwrap_or_else(|_| panic!("no live view address on stderr: {seen:?}"));
            let addr = line
                .strip_prefix("live view: ws://")
                .and_then(|rest| rest.split_whitespace().next())
                .map(|a| a.parse::<SocketAddr>().unwrap());
            seen.push(line);
            if let Some(addr) = addr {
                break addr;
            }
        };
        Self {
            child,
            stderr,
            seen,
            addr,
        }
    }

    /// Waits (at most `limit`) for the exit; returns the output and how long it took.
    fn finish(mut self, limit: Duration) -> Output {
        let started = Instant::now();
        let status: ExitStatus = loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                break status;
            }
            if started.elapsed() > limit {
                let _ = self.child.kill();
                panic!("cpgwalk run did not finish within {limit:?}");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut stdout = String::new();
        std::io::Read::read_to_string(&mut self.child.stdout.take().unwrap(), &mut stdout).unwrap();
        while let Ok(line) = self.stderr.recv_timeout(Duration::from_secs(5)) {
            self.seen.push(line);
        }
        Output {
            status,
            stdout: stdout.into_bytes(),
            stderr: self.seen.join("\n").into_bytes(),
        }
    }
}

/// A Foxglove WebSocket client: the published protocol's JSON ops and binary messageData.
struct Viewer {
    socket: WebSocket<TcpStream>,
    server_info: Value,
    /// The advertised channels by id.
    channels: BTreeMap<u64, Value>,
    /// Subscription id to topic.
    subscriptions: BTreeMap<u32, String>,
}

/// One messageData frame: topic, log time, payload.
type Received = (String, u64, Vec<u8>);

impl Viewer {
    /// Connects, offering the protocol's subprotocol, and reads serverInfo and the
    /// advertisement of the log's two channels.
    fn connect(addr: SocketAddr) -> Self {
        Self::connect_over(TcpStream::connect(addr).unwrap(), addr)
    }

    fn connect_over(stream: TcpStream, addr: SocketAddr) -> Self {
        let mut request = format!("ws://{addr}").into_client_request().unwrap();
        request
            .headers_mut()
            .insert("sec-websocket-protocol", "foxglove.sdk.v1".parse().unwrap());
        stream
            .set_read_timeout(Some(Duration::from_secs(60)))
            .unwrap();
        let (socket, response) = tungstenite::client(request, stream).unwrap();
        assert_eq!(
            response.headers()["sec-websocket-protocol"],
            "foxglove.sdk.v1"
        );
        let mut viewer = Self {
            socket,
            server_info: Value::Null,
            channels: BTreeMap::new(),
            subscriptions: BTreeMap::new(),
        };
        viewer.server_info = viewer.read_op("serverInfo");
        while viewer.channels.len() < 2 {
            let advertise = viewer.read_op("advertise");
            for channel in advertise["channels"].as_array().unwrap() {
                viewer
                    .channels
                    .insert(channel["id"].as_u64().unwrap(), channel.clone());
            }
        }
        viewer
    }

    fn read_op(&mut self, op: &str) -> Value {
        loop {
            match self.socket.read().unwrap() {
                Message::Text(text) => {
                    let value: Value = serde_json::from_str(&text).unwrap();
                    if value["op"] == op {
                        return value;
                    }
                    assert_ne!(value["op"], "status", "the server complained: {value}");
                }
                Message::Ping(_) | Message::Pong(_) => {}
                other => panic!("expected {op}, got {other:?}"),
            }
        }
    }

    /// The advertised topics.
    fn topics(&self) -> Vec<String> {
        let mut topics: Vec<String> = self
            .channels
            .values()
            .map(|c| c["topic"].as_str().unwrap().to_string())
            .collect();
        topics.sort();
        topics
    }

    /// Subscribes to every advertised channel.
    fn subscribe_all(&mut self) {
        let mut subscriptions = Vec::new();
        for (i, (id, channel)) in self.channels.iter().enumerate() {
            let sub = 10 + i as u32;
            subscriptions.push(json!({"id": sub, "channelId": id}));
            self.subscriptions
                .insert(sub, channel["topic"].as_str().unwrap().to_string());
        }
        let op = json!({"op": "subscribe", "subscriptions": subscriptions});
        self.socket
            .send(Message::Text(op.to_string().into()))
            .unwrap();
    }

    /// The next messageData, or None when the server closed the connection.
    fn next_message(&mut self) -> Option<Received> {
        loop {
            match self.socket.read() {
                Ok(Message::Binary(frame)) => {
                    assert_eq!(frame[0], 0x01, "messageData opcode");
                    let sub = u32::from_le_bytes(frame[1..5].try_into().unwrap());
                    let time = u64::from_le_bytes(frame[5..13].try_into().unwrap());
                    let topic = self.subscriptions[&sub].clone();
                    return Some((topic, time, frame[13..].to_vec()));
                }
                Ok(Message::Text(text)) => {
                    let value: Value = serde_json::from_str(&text).unwrap();
                    assert_ne!(value["op"], "status", "the server complained: {value}");
                }
                Ok(Message::Close(_)) | Err(_) => return None,
                Ok(_) => {}
            }
        }
    }

    /// Everything until the server closes the connection at the end of the run.
    fn read_to_end(&mut self) -> Vec<Received> {
        std::iter::from_fn(|| self.next_message()).collect()
    }
}

/// The log's messages per topic, in order: (log time, bytes).
fn mcap_messages(path: &Path) -> BTreeMap<String, Vec<(u64, Vec<u8>)>> {
    let bytes = std::fs::read(path).unwrap();
    let mut out: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        out.entry(message.channel.topic.clone())
            .or_default()
            .push((message.log_time, message.data.to_vec()));
    }
    out
}

/// Every message the viewer received is one of the log's, byte for byte and with its log
/// time, in the log's order (a subsequence: a viewer sees what was sent after it subscribed,
/// less what its queue dropped). Returns the number received per topic.
fn assert_same_as_the_log(received: &[Received], log: &Path) -> BTreeMap<String, usize> {
    let logged = mcap_messages(log);
    let mut next: BTreeMap<&str, usize> = BTreeMap::new();
    let mut counts = BTreeMap::new();
    for (topic, time, data) in received {
        let messages = &logged[topic];
        let at = next.entry(topic).or_default();
        let found = messages[*at..]
            .iter()
            .position(|(t, d)| t == time && d == data)
            .unwrap_or_else(|| {
                panic!(
                    "{topic} at {time} ns is not the log's next such message: {}",
                    String::from_utf8_lossy(data)
                )
            });
        *at += found + 1;
        *counts.entry(topic.clone()).or_default() += 1;
    }
    counts
}

/// The advertised channels are the MCAP log's: topics, encodings, schema names and schemas.
fn assert_advertised_the_log_channels(viewer: &Viewer, log: &Path) {
    let bytes = std::fs::read(log).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut logged: Vec<(String, String, String, String, Value)> = summary
        .channels
        .values()
        .map(|c| {
            let schema = c.schema.as_ref().unwrap();
            (
                c.topic.clone(),
                c.message_encoding.clone(),
                schema.name.clone(),
                schema.encoding.clone(),
                serde_json::from_slice(&schema.data).unwrap(),
            )
        })
        .collect();
    logged.sort_by(|a, b| a.0.cmp(&b.0));
    let mut advertised: Vec<(String, String, String, String, Value)> = viewer
        .channels
        .values()
        .map(|c| {
            (
                c["topic"].as_str().unwrap().to_string(),
                c["encoding"].as_str().unwrap().to_string(),
                c["schemaName"].as_str().unwrap().to_string(),
                c["schemaEncoding"].as_str().unwrap().to_string(),
                serde_json::from_str(c["schema"].as_str().unwrap()).unwrap(),
            )
        })
        .collect();
    advertised.sort_by(|a, b| a.0.cmp(&b.0));
    assert_eq!(advertised, logged);
}

#[test]
fn a_foxglove_client_sees_the_logs_channels_and_messages() {
    let dir = temp_dir("live-view");
    let gait = example_gait(&dir);
    let log = dir.join("run.mcap");
    let emulator = Emulator::start(&["--protocol", "firmata", "--seed", "2"]);
    let run = LiveRun::start(&[
        "--device",
        &emulator.path,
        "--params",
        s(&gait),
        "--duration",
        "2",
        "--log",
        s(&log),
    ]);
    // The server is up before the device is opened, so the viewer subscribes during the
    // handshake, before the first cycle.
    let mut viewer = Viewer::connect(run.addr);
    assert_eq!(viewer.server_info["name"], "cpgwalk run");
    assert_eq!(viewer.topics(), ["/bench/sample", "/log"]);
    viewer.subscribe_all();
    let received = viewer.read_to_end();
    let out = run.finish(Duration::from_secs(120));
    let read = read_log(&log);
    assert_completed(&out, &read, 2.0, 100.0);
    assert_advertised_the_log_channels(&viewer, &log);
    let counts = assert_same_as_the_log(&received, &log);
    // All but what was logged before the subscription arrived (nothing, on an idle machine).
    assert!(
        counts["/bench/sample"] * 10 >= read.samples.len() * 9,
        "{} of {} samples seen live",
        counts["/bench/sample"],
        read.samples.len()
    );
    let texts: Vec<String> = received
        .iter()
        .filter(|(topic, _, _)| topic == "/log")
        .map(|(_, _, data)| {
            let v: Value = serde_json::from_slice(data).unwrap();
            v["message"].as_str().unwrap().to_string()
        })
        .collect();
    assert!(texts.iter().any(|t| t.starts_with("walk:")), "{texts:?}");
    assert!(
        texts.last().unwrap().starts_with("done:"),
        "the last event reached the viewer: {texts:?}"
    );
}

/// `--live` without `--log`: the live view alone, with the same messages and a clean end.
#[test]
fn the_live_view_runs_without_a_log_file() {
    let dir = temp_dir("live-view-no-log");
    let gait = example_gait(&dir);
    let emulator = Emulator::start(&["--protocol", "firmata"]);
    let run = LiveRun::start(&[
        "--device",
        &emulator.path,
        "--params",
        s(&gait),
        "--duration",
        "1",
    ]);
    let mut viewer = Viewer::connect(run.addr);
    assert_eq!(viewer.topics(), ["/bench/sample", "/log"]);
    viewer.subscribe_all();
    let received = viewer.read_to_end();
    let out = run.finish(Duration::from_secs(120));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let samples: Vec<Value> = received
        .iter()
        .filter(|(topic, _, _)| topic == "/bench/sample")
        .map(|(_, _, data)| serde_json::from_slice(data).unwrap())
        .collect();
    assert!(
        samples.iter().any(|v| v["mode"] == "walk"),
        "walk samples seen"
    );
    assert!(
        stdout.contains("live view: ") && !stdout.contains("log: "),
        "{stdout}"
    );
    assert!(
        std::fs::read_dir(&dir)
            .unwrap()
            .all(|e| { e.unwrap().path().extension().is_none_or(|x| x != "mcap") })
    );
}

/// One viewer subscribes and then never reads; another subscribes and vanishes without a
/// close. The run still completes on time with every period accounted for, logs every cycle
/// (none dropped: the writer thread never waited on a viewer), misses no more deadlines than
/// a loaded machine explains, and the stalled viewer, when it finally reads, finds a
/// subsequence of the log. (A run this short fits in the loopback socket's buffers, so here
/// it usually finds all of it: the dropping itself is tested in `src/live.rs`, with messages
/// large enough to overflow them.)
#[test]
fn a_stalled_or_vanished_viewer_does_not_delay_the_loop() {
    // Its assertion is about missed deadlines: not beside a long real-time bench run.
    let _turn = crate::util::realtime_turn();
    let dir = temp_dir("live-view-stalled");
    let gait = example_gait(&dir);
    let cal = fast_bus(&dir);
    let log = dir.join("run.mcap");
    let emulator = Emulator::start(&["--protocol", "dynamixel", "--calibration", s(&cal)]);
    let (rate, walk_s) = (200.0, 3.0);
    let started = Instant::now();
    let run = LiveRun::start(&[
        "--device",
        &emulator.path,
        "--protocol",
        "dynamixel",
        "--calibration",
        s(&cal),
        "--params",
        s(&gait),
        "--rate",
        "200",
        "--duration",
        "3",
        "--log",
        s(&log),
    ]);
    let mut stalled = Viewer::connect(run.addr);
    stalled.subscribe_all();
    let mut vanishing = Viewer::connect(run.addr);
    vanishing.subscribe_all();
    if vanishing.next_message().is_none() {
        // Seen once in a full `cargo test` run (not alone): say what the run did.
        let out = run.finish(Duration::from_secs(120));
        panic!(
            "the vanishing viewer's connection ended before its first message; the run: {}\n\
             stdout: {}\nstderr: {}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // Dropped without a close frame: the TCP connection just ends.
    drop(vanishing);
    let out = run.finish(Duration::from_secs(120));
    let took = started.elapsed();
    let read = read_log(&log);
    assert_completed(&out, &read, walk_s, rate);
    assert_eq!(read.result["dropped_samples"], "0", "{:?}", read.result);
    // Set-up, approach (~1 s), walk, the safe ramp, and at most a second to close the stalled
    // connection: a loop held up by the viewer would take as long as the viewer stalls.
    assert!(
        took < Duration::from_secs_f64(walk_s + 30.0),
        "the run took {took:?}"
    );
    let walk: Vec<&Value> = read
        .samples
        .iter()
        .filter(|v| v["mode"] == "walk")
        .collect();
    let missed = walk.last().unwrap()["missed"].as_u64().unwrap()
        - walk.first().unwrap()["missed"].as_u64().unwrap();
    let loaded = machine_too_loaded(&read);
    eprintln!(
        "stalled-viewer run: {missed} deadlines missed of {} walk cycles{}; {}",
        walk.len(),
        if loaded { " (machine loaded)" } else { "" },
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .find(|l| l.starts_with("missed deadlines:"))
            .unwrap_or("")
    );
    assert!(
        (missed as f64) < 0.1 * walk_s * rate,
        "{missed} deadlines missed"
    );
    let received = stalled.read_to_end();
    let counts = assert_same_as_the_log(&received, &log);
    eprintln!(
        "the stalled viewer got {:?} of {} samples after the run",
        counts.get("/bench/sample"),
        read.samples.len()
    );
}

/// A taken port or an address that does not parse: exit 2 naming `--live`, before the log is
/// created or the device opened (the device here does not exist, which would be exit 1).
#[test]
fn a_taken_port_or_a_bad_address_exits_2_before_anything() {
    let dir = temp_dir("live-view-bad");
    let gait = example_gait(&dir);
    let log = dir.join("run.mcap");
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let taken = taken.local_addr().unwrap().to_string();
    for addr in [taken.as_str(), "nowhere", "127.0.0.1:99999"] {
        let out = cpgwalk()
            .args([
                "run",
                "--device",
                "/dev/nonexistent-bench",
                "--params",
                s(&gait),
            ])
            .args(["--log", s(&log), "--live", addr])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{addr}: {stderr}");
        assert!(
            stderr.starts_with("error: ") && stderr.contains("--live"),
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!log.exists(), "{addr}: the log was created");
    }
}

/// Offers only `sub` at the handshake with the server at `addr`: the server's answer (the
/// 101's subprotocol, or the refusal's status and text).
fn handshake_offering(addr: SocketAddr, sub: &str) -> Result<String, (u16, String)> {
    let mut request = format!("ws://{addr}").into_client_request().unwrap();
    request
        .headers_mut()
        .insert("sec-websocket-protocol", sub.parse().unwrap());
    let stream = TcpStream::connect(addr).unwrap();
    stream
        .set_read_timeout(Some(Duration::from_secs(60)))
        .unwrap();
    match tungstenite::client(request, stream) {
        Ok((_, response)) => Ok(response.headers()["sec-websocket-protocol"]
            .to_str()
            .unwrap()
            .to_string()),
        Err(tungstenite::HandshakeError::Failure(tungstenite::Error::Http(response))) => Err((
            response.status().as_u16(),
            String::from_utf8_lossy(response.body().as_deref().unwrap_or_default()).into_owned(),
        )),
        Err(e) => panic!("handshake: {e}"),
    }
}

/// `run --device mock --live`: the mock keeps the wall clock's pace, so a viewer connects and
/// sees the walk; a client offering only the old subprotocol name `foxglove.websocket.v1` is
/// refused with a 400 that names it, the name needed and the clients that speak each (the
/// `foxglove` crate accepts no other names), and the run's stderr says so.
#[test]
fn the_mock_keeps_the_wall_clocks_pace_for_a_viewer_and_old_clients_hear_why_not() {
    let dir = temp_dir("live-view-mock");
    let gait = example_gait(&dir);
    let started = Instant::now();
    let run = LiveRun::start(&["--device", "mock", "--params", s(&gait), "--duration", "4"]);
    let (status, text) =
        handshake_offering(run.addr, "foxglove.websocket.v1").expect_err("refused");
    assert_eq!(status, 400);
    for needed in [
        "foxglove.websocket.v1",
        "foxglove.sdk.v1",
        "Lichtblick",
        "#819",
    ] {
        assert!(text.contains(needed), "{needed}: {text}");
    }
    let mut viewer = Viewer::connect(run.addr);
    viewer.subscribe_all();
    let received = viewer.read_to_end();
    let out = run.finish(Duration::from_secs(120));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("refused a viewer"), "{stderr}");
    assert!(stderr.contains("wall clock's pace"), "{stderr}");
    // The walk's 4 s (and its ramps) took at least that long: not simulated time.
    assert!(started.elapsed() >= Duration::from_secs(4));
    let samples = received
        .iter()
        .filter(|(topic, _, _)| topic == "/bench/sample")
        .count();
    assert!(samples > 100, "{samples} samples seen live");
}

/// A non-loopback address is served, with a warning that the bench is now on the network.
#[test]
fn a_non_loopback_address_warns_that_the_bench_is_reachable() {
    let dir = temp_dir("live-view-exposed");
    let gait = example_gait(&dir);
    let out = cpgwalk()
        .args(["run", "--device", "mock", "--params", s(&gait)])
        .args(["--duration", "0.5", "--live", "0.0.0.0:0"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("the bench is now reachable from the network"),
        "{stderr}"
    );
    let quiet = cpgwalk()
        .args(["run", "--device", "mock", "--params", s(&gait)])
        .args(["--duration", "0.5", "--live", "127.0.0.1:0"])
        .output()
        .unwrap();
    assert!(!String::from_utf8_lossy(&quiet.stderr).contains("reachable from the network"));
}
