//! Finds the compiled pick shader. CMake compiles the GLSL (shaders/) and passes the folder
//! in VKPICK_SPIRV_DIR; the crate embeds `pick.comp.spv` from there.

use std::path::Path;

fn main() {
    println!("cargo:rerun-if-env-changed=VKPICK_SPIRV_DIR");
    let dir = match std::env::var("VKPICK_SPIRV_DIR") {
        Ok(dir) if !dir.is_empty() => dir,
        _ => fail(
            "VKPICK_SPIRV_DIR is not set. It must name the folder holding pick.comp.spv \
             (CMake sets it; by hand: glslangValidator --target-env vulkan1.2 \
             -o DIR/pick.comp.spv shaders/pick.comp)",
        ),
    };
    let spv = Path::new(&dir).join("pick.comp.spv");
    if !spv.is_file() {
        fail(&format!(
            "VKPICK_SPIRV_DIR={dir} holds no pick.comp.spv ({} is missing); \
             compile shaders/pick.comp first",
            spv.display()
        ));
    }
    println!("cargo:rerun-if-changed={}", spv.display());
}

fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    println!("cargo:warning={message}");
    std::process::exit(1);
}
