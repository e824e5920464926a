//! The committed C header must be what cbindgen generates from src/ffi.rs today.

use std::path::Path;

#[test]
fn header_matches_cbindgen() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(root.join("cbindgen.toml")).unwrap();
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(root)
        .with_config(config)
        .generate()
        .expect("cbindgen failed to parse the crate")
        .write(&mut generated);
    let generated = String::from_utf8(generated).unwrap();
    let path = root.join("include/vkpick_engine.h");
    if std::env::var_os("VKPICK_BLESS").is_some() {
        std::fs::write(&path, &generated).unwrap();
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    if committed != generated {
        panic!(
            "{} is out of date with src/ffi.rs.\nRegenerate it with:\n    cd engine && \
             VKPICK_BLESS=1 cargo test --test header\nand commit the result.\n\n--- generated:\n{generated}",
            path.display()
        );
    }
}
