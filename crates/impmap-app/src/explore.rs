//! `impmap explore`: serves the explorer page (issue 11) on `127.0.0.1` — the static folder
//! `tools/build-explorer` assembles (`target/explorer/`: the page, its scripts and the core
//! compiled to WebAssembly). Every computation runs in the browser; this server only sends
//! files.
//!
//! A deliberately small HTTP/1.1 file server on the standard library: `GET` and `HEAD` of files
//! inside the folder, one thread per connection, `Connection: close`, the right MIME type for
//! `.wasm` (browsers refuse to stream-compile WebAssembly served otherwise).

use crate::error::{AppError, AppResult};
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};
use std::time::Duration;

/// The folder `tools/build-explorer` writes, relative to the repository.
pub const DEFAULT_DIR: &str = "target/explorer";

/// The command that builds the folder.
pub const BUILD_COMMAND: &str = "tools/build-explorer";

/// Longest request head accepted [bytes].
const MAX_HEAD: usize = 16 * 1024;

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

/// Serves the explorer until the process is stopped; prints the address first.
///
/// # Errors
/// [`AppError::Io`] when the folder has no built explorer (naming the build command) or the
/// port cannot be bound.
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
    let root = dir.canonicalize().map_err(|source| AppError::Io {
        path: dir.clone(),
        source,
    })?;
    let listener = TcpListener::bind(("127.0.0.1", port)).map_err(|source| AppError::Io {
        path: PathBuf::from(format!("127.0.0.1:{port}")),
        source,
    })?;
    let addr = listener.local_addr().map_err(|source| AppError::Io {
        path: PathBuf::from(format!("127.0.0.1:{port}")),
        source,
    })?;
    println!(
        "impmap explorer: http://{addr}/  (serving {}; Ctrl-C stops)",
        dir.display()
    );
    let _ = std::io::stdout().flush();
    for stream in listener.incoming() {
        let Ok(stream) = stream else { continue };
        let root = root.clone();
        std::thread::spawn(move || {
            let _ = serve(stream, &root);
        });
    }
    Ok(())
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

fn serve(stream: TcpStream, root: &Path) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    stream.set_write_timeout(Some(Duration::from_secs(30)))?;
    let mut reader = BufReader::new(stream.try_clone()?);
    let mut request_line = String::new();
    reader.read_line(&mut request_line)?;
    // Read (and ignore) the headers, bounded.
    let mut head = request_line.len();
    loop {
        let mut line = String::new();
        let n = reader.read_line(&mut line)?;
        head += n;
        if n == 0 || line == "\r\n" || line == "\n" || head > MAX_HEAD {
            break;
        }
    }
    let mut parts = request_line.split_whitespace();
    let (method, target) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    let mut out = stream;
    if method != "GET" && method != "HEAD" {
        return respond(
            &mut out,
            "405 Method Not Allowed",
            "text/plain; charset=utf-8",
            b"only GET and HEAD\n",
            true,
        );
    }
    match file_for(root, target).and_then(|p| std::fs::read(&p).ok().map(|body| (p, body))) {
        Some((path, body)) => respond(&mut out, "200 OK", mime_type(&path), &body, method == "GET"),
        None => respond(
            &mut out,
            "404 Not Found",
            "text/plain; charset=utf-8",
            b"not found\n",
            method == "GET",
        ),
    }
}

fn respond(
    out: &mut TcpStream,
    status: &str,
    mime: &str,
    body: &[u8],
    with_body: bool,
) -> std::io::Result<()> {
    write!(
        out,
        "HTTP/1.1 {status}\r\nContent-Type: {mime}\r\nContent-Length: {}\r\nCache-Control: no-cache\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    if with_body {
        out.write_all(body)?;
    }
    out.flush()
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
