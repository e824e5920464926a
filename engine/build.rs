//! Finds the compiled pick shaders. CMake compiles the GLSL (shaders/) and passes the folder
//! in VKPICK_SPIRV_DIR; the crate embeds `pick.comp.spv` and `pick_bvh.comp.spv` from there.

use std::path::Path;

const SHADERS: [&str; 2] = ["pick.comp", "pick_bvh.comp"];

fn main() {
    println!("cargo:rerun-if-env-changed=VKPICK_SPIRV_DIR");
    let dir = match std::env::var("VKPICK_SPIRV_DIR") {
        Ok(dir) if !dir.is_empty() => dir,
        _ => fail(
            "VKPICK_SPIRV_DIR is not set. It must name the folder holding pick.comp.spv and \
             pick_bvh.comp.spv (CMake sets it; by hand, for each NAME: glslangValidator \
             --target-env vulkan1.2 -o DIR/NAME.spv shaders/NAME)",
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

fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    println!("cargo:warning={message}");
    std::process::exit(1);
}
