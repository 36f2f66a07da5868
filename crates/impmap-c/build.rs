//! Gives the shared library a soname on Linux, so that programs linked against it record
//! `libimpmap_c.so` (found through their rpath or the loader's path), not the build folder.

fn main() {
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libimpmap_c.so");
    }
    println!("cargo:rerun-if-changed=build.rs");
}
