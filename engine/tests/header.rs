//! The committed C header must be what cbindgen generates from src/ffi/ today.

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
            "{} is out of date with src/ffi/.\nRegenerate it with:\n    cd engine && \
             VKPICK_BLESS=1 cargo test --test header\nand commit the result.\n\n--- generated:\n{generated}",
            path.display()
        );
    }
}

/// The header compiles as C (the C mode of shaders/shared/types.h) and as C++ (vkpick::gpu's
/// GLM structs), and in both VkpView is the shared View.
#[test]
fn header_compiles_as_c_and_cpp() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let shaders = root.join("../shaders");
    let source = "#include \"vkpick_engine.h\"\n\
                  _Static_assert(sizeof(VkpView) == 112, \"VkpView is View\");\n\
                  struct View *same = (VkpView *)0;\n";
    let cpp = "#include \"vkpick_engine.h\"\n\
               #include <type_traits>\n\
               static_assert(std::is_same_v<VkpView, vkpick::gpu::View>);\n\
               static_assert(std::is_same_v<VkpHit, vkpick::gpu::Hit>);\n";
    for (compiler, language, standard, text) in [
        ("cc", "c", "-std=c11", source),
        ("c++", "c++", "-std=c++20", cpp),
    ] {
        let out = std::process::Command::new(compiler)
            .args(["-fsyntax-only", "-Werror", "-x", language, standard, "-"])
            .arg(format!("-I{}", root.join("include").display()))
            .arg(format!("-I{}", shaders.display()))
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .and_then(|mut child| {
                use std::io::Write;
                child.stdin.take().unwrap().write_all(text.as_bytes())?;
                child.wait_with_output()
            })
            .unwrap_or_else(|e| panic!("cannot run {compiler}: {e}"));
        assert!(
            out.status.success(),
            "include/vkpick_engine.h does not compile as {language}:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
