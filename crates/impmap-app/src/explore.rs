//! `impmap explore`: serves the explorer page (issue 11) on `127.0.0.1` — the static folder
//! `tools/build-explorer` assembles (`target/explorer/`: the page, its scripts and the core
//! compiled to WebAssembly). Every computation runs in the browser; this server only sends
//! files.
//!
//! HTTP/1.1 is `hyper`'s, on one `tokio` thread: `GET` and `HEAD` of files inside the folder,
//! `Connection: close`, the right MIME type for `.wasm` (browsers refuse to stream-compile
//! WebAssembly served otherwise). What a hostile local client could exhaust is bounded:
//! - a request head longer than [`MAX_HEAD`] bytes is refused with 431 once that much has
//!   arrived, newline or not (the read buffer never grows past it);
//! - each connection has [`DEADLINE`] from its acceptance to its last response byte, however
//!   slowly its client sends or reads;
//! - at most [`MAX_CONNECTIONS`] are served at once; up to [`MAX_TURNED_AWAY`] more are
//!   answered 503 within [`BUSY_DEADLINE`], and any beyond those are closed unread;
//! - no thread is started per connection (they are tasks of the one thread), so nothing can
//!   fail to spawn;
//! - a request whose `Host` is not `127.0.0.1:PORT`, `localhost:PORT` or `[::1]:PORT` is
//!   refused with 403, so a page of another site whose name was rebound to 127.0.0.1 cannot
//!   read the explorer's files.

use crate::error::{AppError, AppResult};
use http_body_util::Full;
use hyper::body::{Bytes, Incoming};
use hyper::header::{self, HeaderValue};
use hyper::{Method, Request, Response, StatusCode};
use std::convert::Infallible;
use std::io::Write;
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::Semaphore;

/// The folder `tools/build-explorer` writes, relative to the repository.
pub const DEFAULT_DIR: &str = "target/explorer";

/// The command that builds the folder.
pub const BUILD_COMMAND: &str = "tools/build-explorer";

/// Longest request head accepted [bytes]: the read buffer's cap (`hyper`'s `max_buf_size`).
pub const MAX_HEAD: usize = 16 * 1024;

/// Time a connection may take from its acceptance to its response's last byte.
pub const DEADLINE: Duration = Duration::from_secs(10);

/// Connections served at once (a browser opens about six per host).
pub const MAX_CONNECTIONS: usize = 32;

/// Connections beyond [`MAX_CONNECTIONS`] that are still answered 503, not just closed.
pub const MAX_TURNED_AWAY: usize = 32;

/// Time a turned-away connection is given to receive its 503.
pub const BUSY_DEADLINE: Duration = Duration::from_secs(2);

/// Pause after a failed `accept` (out of file descriptors, typically) before the next one.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(50);

/// The folder to serve: `dir` when given, else `target/explorer` in the current folder, else
/// in the repository this binary was built from.
fn resolve_dir(dir: Option<&Path>) -> PathBuf {
    if let Some(d) = dir {
        return d.to_path_buf();
    }
    let here = PathBuf::from(DEFAULT_DIR);
    if here.join("index.html").is_file() {
        return here;
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(DEFAULT_DIR);
    if built.join("index.html").is_file() {
        return built;
    }
    here
}

fn io_error(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> AppError {
    let path = path.into();
    move |source| AppError::Io { path, source }
}

/// Serves the explorer until the process is stopped; prints the address first.
///
/// # Errors
/// [`AppError::Io`] when the folder has no built explorer (naming the build command), the
/// port cannot be bound or the server's runtime cannot start.
pub fn command(dir: Option<&Path>, port: u16) -> AppResult<()> {
    let dir = resolve_dir(dir);
    for file in ["index.html", "explorer.js", "pkg/impmap_wasm_bg.wasm"] {
        if !dir.join(file).is_file() {
            return Err(AppError::Io {
                path: dir.clone(),
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    format!(
                        "no built explorer here ({file} is missing); build it with `{BUILD_COMMAND}` (it writes {DEFAULT_DIR}/), then run `impmap explore` again"
                    ),
                ),
            });
        }
    }
    let root = dir.canonicalize().map_err(io_error(&dir))?;
    let at = format!("127.0.0.1:{port}");
    let listener = std::net::TcpListener::bind(("127.0.0.1", port)).map_err(io_error(&at))?;
    let addr = listener.local_addr().map_err(io_error(&at))?;
    listener.set_nonblocking(true).map_err(io_error(&at))?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(io_error(&at))?;
    let listener = {
        let _in_runtime = runtime.enter();
        tokio::net::TcpListener::from_std(listener).map_err(io_error(&at))?
    };
    println!(
        "impmap explorer: http://{addr}/  (serving {}; Ctrl-C stops)",
        dir.display()
    );
    let _ = std::io::stdout().flush();
    runtime.block_on(serve(listener, Arc::new(root), addr.port()));
    Ok(())
}

/// Accepts connections on `listener` for ever, serving files under `root` to requests whose
/// `Host` names `port` on the loopback address, within the module's limits.
async fn serve(listener: tokio::net::TcpListener, root: Arc<PathBuf>, port: u16) {
    let hosts: Arc<[String; 3]> = Arc::new(allowed_hosts(port));
    let served = Arc::new(Semaphore::new(MAX_CONNECTIONS));
    let turned_away = Arc::new(Semaphore::new(MAX_TURNED_AWAY));
    loop {
        let stream = match listener.accept().await {
            Ok((stream, _)) => stream,
            Err(_) => {
                tokio::time::sleep(ACCEPT_BACKOFF).await;
                continue;
            }
        };
        let (permit, busy, deadline) = match served.clone().try_acquire_owned() {
            Ok(p) => (p, false, DEADLINE),
            Err(_) => match turned_away.clone().try_acquire_owned() {
                Ok(p) => (p, true, BUSY_DEADLINE),
                // Beyond both allowances: closed unread.
                Err(_) => continue,
            },
        };
        let (root, hosts) = (root.clone(), hosts.clone());
        tokio::spawn(async move {
            let _permit = permit;
            let service = hyper::service::service_fn(move |req: Request<Incoming>| {
                let response = if busy {
                    text(
                        StatusCode::SERVICE_UNAVAILABLE,
                        "the explorer is serving too many connections; retry\n",
                    )
                } else {
                    respond(&req, &root, hosts.as_ref())
                };
                async move { Ok::<_, Infallible>(response) }
            });
            let connection = hyper::server::conn::http1::Builder::new()
                .timer(hyper_util::rt::TokioTimer::new())
                .header_read_timeout(deadline)
                .max_buf_size(MAX_HEAD)
                .keep_alive(false)
                .serve_connection(hyper_util::rt::TokioIo::new(stream), service);
            // Past the deadline the connection is dropped, which closes it.
            let _ = tokio::time::timeout(deadline, connection).await;
        });
    }
}

/// The `Host` values a request to the explorer on `port` may carry.
fn allowed_hosts(port: u16) -> [String; 3] {
    [
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        format!("[::1]:{port}"),
    ]
}

/// A plain-text response.
fn text(status: StatusCode, body: &'static str) -> Response<Full<Bytes>> {
    with_type(
        status,
        "text/plain; charset=utf-8",
        Bytes::from_static(body.as_bytes()),
    )
}

fn with_type(status: StatusCode, mime: &'static str, body: Bytes) -> Response<Full<Bytes>> {
    let mut r = Response::new(Full::new(body));
    *r.status_mut() = status;
    let h = r.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(mime));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    r
}

/// The response to `req`: 403 for a `Host` not in `hosts` (or none), 405 for a method other
/// than `GET` and `HEAD`, the file [`file_for`] names, or 404. (`hyper` sends no body for
/// `HEAD`, with the `Content-Length` of the one it would send.)
fn respond<B>(req: &Request<B>, root: &Path, hosts: &[String; 3]) -> Response<Full<Bytes>> {
    let host_ok = req
        .headers()
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .is_some_and(|h| hosts.iter().any(|a| a.eq_ignore_ascii_case(h)));
    if !host_ok {
        let message = format!(
            "this server answers only requests addressed to {}, {} or {}\n",
            hosts[0], hosts[1], hosts[2]
        );
        let mut r = with_type(
            StatusCode::FORBIDDEN,
            "text/plain; charset=utf-8",
            Bytes::from(message),
        );
        r.headers_mut()
            .insert(header::CONNECTION, HeaderValue::from_static("close"));
        return r;
    }
    if req.method() != Method::GET && req.method() != Method::HEAD {
        let mut r = text(StatusCode::METHOD_NOT_ALLOWED, "only GET and HEAD\n");
        r.headers_mut()
            .insert(header::ALLOW, HeaderValue::from_static("GET, HEAD"));
        return r;
    }
    match file_for(root, req.uri().path()).and_then(|p| std::fs::read(&p).ok().map(|b| (p, b))) {
        Some((path, body)) => with_type(StatusCode::OK, mime_type(&path), Bytes::from(body)),
        None => text(StatusCode::NOT_FOUND, "not found\n"),
    }
}

/// The MIME type of `path` by its extension.
#[must_use]
pub fn mime_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "wasm" => "application/wasm",
        "json" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "toml" | "txt" | "md" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

/// The file under `root` that the request path `target` names (`/` is `index.html`), or `None`
/// for a path that leaves the folder or names no file.
#[must_use]
pub fn file_for(root: &Path, target: &str) -> Option<PathBuf> {
    let path = target.split(['?', '#']).next().unwrap_or("");
    let decoded = percent_decode(path)?;
    let rel = decoded.trim_start_matches('/');
    let rel = if rel.is_empty() || rel.ends_with('/') {
        format!("{rel}index.html")
    } else {
        rel.to_string()
    };
    let rel = Path::new(&rel);
    if !rel.components().all(|c| matches!(c, Component::Normal(_))) {
        return None;
    }
    let full = root.join(rel).canonicalize().ok()?;
    (full.starts_with(root) && full.is_file()).then_some(full)
}

fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_stay_inside_the_folder() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().canonicalize().unwrap();
        std::fs::create_dir(root.join("pkg")).unwrap();
        std::fs::write(root.join("index.html"), "<!doctype html>").unwrap();
        std::fs::write(root.join("pkg/a b.wasm"), [0, 97, 115, 109]).unwrap();
        assert_eq!(file_for(&root, "/"), Some(root.join("index.html")));
        assert_eq!(
            file_for(&root, "/index.html?x=1#state=%7B"),
            Some(root.join("index.html"))
        );
        assert_eq!(
            file_for(&root, "/pkg/a%20b.wasm"),
            Some(root.join("pkg/a b.wasm"))
        );
        assert_eq!(file_for(&root, "/../etc/passwd"), None);
        assert_eq!(file_for(&root, "/pkg/%2e%2e/%2e%2e/x"), None);
        assert_eq!(file_for(&root, "/missing.js"), None);
        assert_eq!(file_for(&root, "/%zz"), None);
        assert_eq!(mime_type(Path::new("pkg/a.wasm")), "application/wasm");
        assert_eq!(
            mime_type(Path::new("explorer.js")),
            "text/javascript; charset=utf-8"
        );
    }
}
