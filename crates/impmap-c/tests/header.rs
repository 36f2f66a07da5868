//! The committed C header must be exactly what cbindgen generates from this crate: a change
//! to an entry point that is not carried into `include/impmap.h` fails here.

use std::path::Path;

#[test]
fn committed_header_equals_the_generated_one() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml is readable");
    let bindings = cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut generated = Vec::new();
    bindings.write(&mut generated);
    let committed = std::fs::read(dir.join("include/impmap.h")).unwrap_or_default();
    if generated != committed {
        let fresh = Path::new(env!("CARGO_TARGET_TMPDIR")).join("impmap.h");
        std::fs::write(&fresh, &generated).expect("the generated header can be written");
        panic!(
            "include/impmap.h differs from the header cbindgen generates; the generated one is at {} (copy it over after review)",
            fresh.display()
        );
    }
}
