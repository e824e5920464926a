//! Finds the compiled pick shaders and generates the engine's GPU types.
//!
//! CMake compiles the GLSL (shaders/) and passes the folder in VKPICK_SPIRV_DIR; the crate
//! embeds `pick_bvh.comp.spv` from there.
//!
//! The structs and constants the shaders, the engine and the host share are written once,
//! in shaders/shared/types.h and bvh.h. bindgen reads their C mode and writes the Rust
//! items to OUT_DIR (types.rs, bvh.rs), which src/gpu_types.rs and src/bvh/gpu.rs include,
//! with bindgen's compile-time layout checks (Rust against clang's C layout).

use std::path::{Path, PathBuf};

const SHADERS: [&str; 3] = ["pick_bvh.comp", "pick_tiles.comp", "pick_inst.comp"];

/// (header in shaders/shared/, Rust file in OUT_DIR).
const SHARED_HEADERS: [(&str, &str); 2] = [("types.h", "types.rs"), ("bvh.h", "bvh.rs")];

fn main() {
    check_spirv();
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let shared = root.join("../shaders/shared");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    for (header, rust) in SHARED_HEADERS {
        generate(&shared, header, &out.join(rust));
    }
}

fn check_spirv() {
    println!("cargo:rerun-if-env-changed=VKPICK_SPIRV_DIR");
    let dir = match std::env::var("VKPICK_SPIRV_DIR") {
        Ok(dir) if !dir.is_empty() => dir,
        _ => fail(
            "VKPICK_SPIRV_DIR is not set. It must name the folder holding pick_bvh.comp.spv \
             (CMake sets it; by hand: glslangValidator --target-env vulkan1.2 \
             -o DIR/pick_bvh.comp.spv shaders/pick_bvh.comp)",
        ),
    };
    for shader in SHADERS {
        let spv = Path::new(&dir).join(format!("{shader}.spv"));
        if !spv.is_file() {
            fail(&format!(
                "VKPICK_SPIRV_DIR={dir} holds no {shader}.spv ({} is missing); \
                 compile shaders/{shader} first",
                spv.display()
            ));
        }
        println!("cargo:rerun-if-changed={}", spv.display());
    }
}

/// The Rust items of one shared header: only what that header itself declares (the
/// structs, typedefs and constants), deriving what the engine's code relies on.
fn generate(shared: &Path, header: &str, out: &Path) {
    let path = shared.join(header);
    println!("cargo:rerun-if-changed={}", path.display());
    let bindings = bindgen::Builder::default()
        .header(path.to_string_lossy())
        .clang_args(["-x", "c", "-std=c11"])
        .allowlist_file(format!(".*/shaders/shared/{}", header.replace('.', "\\.")))
        .derive_partialeq(true)
        .derive_eq(true)
        .parse_callbacks(Box::new(Derives))
        .layout_tests(true)
        .generate()
        .unwrap_or_else(|e| {
            fail(&format!(
                "bindgen could not read shaders/shared/{header} ({e}). bindgen needs libclang: \
                 install libclang1-14 (scripts/setup) or point LIBCLANG_PATH at the folder \
                 holding libclang.so"
            ))
        });
    bindings
        .write_to_file(out)
        .unwrap_or_else(|e| fail(&format!("cannot write {}: {e}", out.display())));
}

/// Every shared struct is plain GPU data (bytemuck's Pod and Zeroable; `Default` too except
/// for Hit, whose zero value is not a miss: Hit::MISS is).
#[derive(Debug)]
struct Derives;

impl bindgen::callbacks::ParseCallbacks for Derives {
    fn add_derives(&self, info: &bindgen::callbacks::DeriveInfo<'_>) -> Vec<String> {
        if info.kind != bindgen::callbacks::TypeKind::Struct {
            return Vec::new();
        }
        let mut derives = vec!["bytemuck::Pod".to_owned(), "bytemuck::Zeroable".to_owned()];
        if info.name != "Hit" {
            derives.push("Default".to_owned());
        }
        derives
    }
}

fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    println!("cargo:warning={message}");
    std::process::exit(1);
}
