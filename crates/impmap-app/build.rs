//! Records the git commit the binary is built from, as `IMPMAP_GIT_COMMIT`, when `git` and a
//! repository are available; otherwise sets nothing (the summary then says `null`). Never
//! fails the build.

use std::path::PathBuf;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=IMPMAP_GIT_COMMIT");
    let Some(commit) = git(&["rev-parse", "HEAD"]) else {
        return;
    };
    if !commit.bytes().all(|b| b.is_ascii_hexdigit()) {
        return;
    }
    println!("cargo:rustc-env=IMPMAP_GIT_COMMIT={commit}");
    // Rebuild when HEAD moves: the HEAD file of this worktree and the ref it points to.
    let paths = [
        git(&["rev-parse", "--git-path", "HEAD"]),
        git(&["symbolic-ref", "-q", "HEAD"]).and_then(|r| git(&["rev-parse", "--git-path", &r])),
        git(&["rev-parse", "--git-path", "packed-refs"]),
    ];
    for p in paths.into_iter().flatten() {
        let p = PathBuf::from(p);
        if p.exists() {
            println!("cargo:rerun-if-changed={}", p.display());
        }
    }
}
