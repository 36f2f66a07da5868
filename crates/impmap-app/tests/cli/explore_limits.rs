//! `impmap explore` under hostile clients (issue 24, high 7): a request head of many megabytes
//! without a newline, a client that trickles its head, more connections than the server holds at
//! once, and a `Host` that is not the loopback address (DNS rebinding). Every client here talks
//! to 127.0.0.1 only, with its loops bounded in count and time.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running `impmap explore --port 0` over a small fake explorer folder; killed on drop.
struct Server {
    child: Child,
    port: u16,
    _dir: tempfile::TempDir,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Server {
    fn start() -> Server {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("pkg")).unwrap();
        std::fs::write(dir.path().join("index.html"), "<!doctype html><p>explorer</p>").unwrap();
        std::fs::write(dir.path().join("explorer.js"), "export {};").unwrap();
        std::fs::write(
            dir.path().join("pkg/impmap_wasm_bg.wasm"),
            [0, b'a', b's', b'm', 1, 0, 0, 0],
        )
        .unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_impmap"))
            .args(["explore", "--dir"])
            .arg(dir.path())
            .args(["--port", "0"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("impmap explore starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let port = line
            .split("http://127.0.0.1:")
            .nth(1)
            .and_then(|rest| rest.split('/').next())
            .and_then(|p| p.parse().ok())
            .unwrap_or_else(|| panic!("no address in {line:?}"));
        Server {
            child,
            port,
            _dir: dir,
        }
    }

    fn connect(&self) -> TcpStream {
        let s = TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        s.set_write_timeout(Some(Duration::from_secs(20))).unwrap();
        s
    }

    /// Sends `request` whole and returns the whole response.
    fn ask(&self, request: &str) -> String {
        let mut s = self.connect();
        s.write_all(request.as_bytes()).unwrap();
        let mut out = Vec::new();
        let _ = s.read_to_end(&mut out);
        String::from_utf8_lossy(&out).into_owned()
    }

    fn get(&self, path: &str, host: &str) -> String {
        self.ask(&format!("GET {path} HTTP/1.1\r\nHost: {host}\r\n\r\n"))
    }

    /// The server's peak resident memory so far [kB] (Linux's `VmHWM`).
    fn peak_kb(&self) -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.child.id())).unwrap();
        status
            .lines()
            .find_map(|l| l.strip_prefix("VmHWM:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .expect("VmHWM in /proc/PID/status")
    }
}

fn status_line(response: &str) -> &str {
    response.lines().next().unwrap_or("")
}

#[test]
fn the_explorer_still_serves_its_files_with_their_types_and_refuses_what_leaves_the_folder() {
    let server = Server::start();
    let host = format!("127.0.0.1:{}", server.port);
    let page = server.get("/", &host);
    assert_eq!(status_line(&page), "HTTP/1.1 200 OK", "{page}");
    assert!(page
        .to_ascii_lowercase()
        .contains("content-type: text/html; charset=utf-8"));
    assert!(page.ends_with("<!doctype html><p>explorer</p>"), "{page}");
    let wasm = server.get("/pkg/impmap_wasm_bg.wasm", &host);
    assert!(
        wasm.to_ascii_lowercase()
            .contains("content-type: application/wasm"),
        "{wasm}"
    );
    let head = server.ask(&format!("HEAD /explorer.js HTTP/1.1\r\nHost: {host}\r\n\r\n"));
    assert_eq!(status_line(&head), "HTTP/1.1 200 OK", "{head}");
    assert!(head.to_ascii_lowercase().contains("content-length: 10"), "{head}");
    assert!(head.ends_with("\r\n\r\n"), "HEAD sends no body: {head}");
    for probe in [
        "/../index.html",
        "/pkg/%2e%2e/%2e%2e/etc/passwd",
        "/missing.js",
        "/%zz",
    ] {
        let r = server.get(probe, &host);
        assert_eq!(status_line(&r), "HTTP/1.1 404 Not Found", "{probe}: {r}");
    }
    let post = server.ask(&format!(
        "POST / HTTP/1.1\r\nHost: {host}\r\nContent-Length: 0\r\n\r\n"
    ));
    assert_eq!(status_line(&post), "HTTP/1.1 405 Method Not Allowed", "{post}");
}

#[test]
fn a_host_other_than_the_loopback_address_is_refused_against_dns_rebinding() {
    let server = Server::start();
    let port = server.port;
    for host in [
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        format!("[::1]:{port}"),
    ] {
        let r = server.get("/", &host);
        assert_eq!(status_line(&r), "HTTP/1.1 200 OK", "{host}: {r}");
    }
    for host in [
        format!("rebind.example:{port}"),
        format!("127.0.0.1:{}", port.wrapping_add(1)),
        "localhost".to_string(),
        String::new(),
    ] {
        let r = server.get("/", &host);
        assert_eq!(status_line(&r), "HTTP/1.1 403 Forbidden", "{host:?}: {r}");
        assert!(
            r.contains("127.0.0.1"),
            "the refusal names the allowed hosts: {r}"
        );
    }
    let r = server.ask("GET / HTTP/1.1\r\n\r\n");
    assert_eq!(status_line(&r), "HTTP/1.1 403 Forbidden", "no Host: {r}");
}

#[test]
fn a_head_of_many_megabytes_without_a_newline_is_refused_in_bounded_memory() {
    let server = Server::start();
    // Warm up, so the baseline includes the runtime's first allocations.
    let _ = server.get("/", &format!("127.0.0.1:{}", server.port));
    let before = server.peak_kb();
    let mut s = server.connect();
    let chunk = vec![b'a'; 1 << 20];
    let mut sent = 0usize;
    for _ in 0..64 {
        if s.write_all(&chunk).is_err() {
            break;
        }
        sent += 1;
    }
    let _ = s.shutdown(std::net::Shutdown::Write);
    let mut out = Vec::new();
    let _ = s.read_to_end(&mut out);
    let response = String::from_utf8_lossy(&out);
    let grown = server.peak_kb().saturating_sub(before);
    assert!(
        grown < 8 * 1024,
        "the server's peak memory grew by {grown} kB after {sent} MB of one head line"
    );
    assert!(
        sent < 64 || response.starts_with("HTTP/1.1 4"),
        "either the server stopped reading, or it answered 4xx: {response:?}"
    );
    if !response.is_empty() {
        assert!(status_line(&response).starts_with("HTTP/1.1 431"), "{response:?}");
    }
    // The server is still there for the next client.
    let r = server.get("/", &format!("127.0.0.1:{}", server.port));
    assert_eq!(status_line(&r), "HTTP/1.1 200 OK", "{r}");
}

#[test]
fn a_client_that_trickles_its_head_is_cut_at_the_request_deadline_and_blocks_no_one() {
    let server = Server::start();
    let host = format!("127.0.0.1:{}", server.port);
    let mut slow = server.connect();
    slow.set_read_timeout(Some(Duration::from_millis(200))).unwrap();
    let start = Instant::now();
    slow.write_all(b"GET / HTTP/1.1\r\n").unwrap();
    let mut cut = None;
    let mut buf = [0u8; 256];
    // One header byte every 200 ms, for at most 20 s.
    while start.elapsed() < Duration::from_secs(20) {
        if slow.write_all(b"X").is_err() {
            cut = Some(start.elapsed());
            break;
        }
        match slow.read(&mut buf) {
            Ok(0) => {
                cut = Some(start.elapsed());
                break;
            }
            Ok(_) => {
                cut = Some(start.elapsed());
                break;
            }
            Err(e)
                if e.kind() == std::io::ErrorKind::WouldBlock || e.kind() == std::io::ErrorKind::TimedOut => {
            }
            Err(_) => {
                cut = Some(start.elapsed());
                break;
            }
        }
        if start.elapsed() > Duration::from_secs(2) && start.elapsed() < Duration::from_millis(2400) {
            // Meanwhile another client is served at once.
            let t = Instant::now();
            let r = server.get("/", &host);
            assert_eq!(status_line(&r), "HTTP/1.1 200 OK", "{r}");
            assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
        }
    }
    let cut = cut.expect("the trickling client was never cut off in 20 s");
    assert!(
        cut >= Duration::from_secs(9) && cut < Duration::from_secs(14),
        "cut after {cut:?}; the deadline is 10 s per request"
    );
}

#[test]
fn connections_beyond_the_cap_are_turned_away_and_served_again_once_slots_free() {
    let server = Server::start();
    let host = format!("127.0.0.1:{}", server.port);
    // 32 clients that connect and send nothing hold every slot.
    let idle: Vec<TcpStream> = (0..32).map(|_| server.connect()).collect();
    std::thread::sleep(Duration::from_millis(300));
    let t = Instant::now();
    let r = server.get("/", &host);
    assert_eq!(status_line(&r), "HTTP/1.1 503 Service Unavailable", "{r}");
    assert!(
        t.elapsed() < Duration::from_secs(2),
        "turned away at once, not queued: {:?}",
        t.elapsed()
    );
    drop(idle);
    // Freed slots are taken again (bounded: 50 tries, 100 ms apart).
    let mut served = false;
    for _ in 0..50 {
        if status_line(&server.get("/", &host)) == "HTTP/1.1 200 OK" {
            served = true;
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(served, "closing the idle clients frees their slots");
}
