# Builds the Rust engine (engine/) with cargo and exposes it as the imported static
# library target vkpick::engine; registers `cargo test` with ctest (as rustls-ffi's
# cmake/rust.cmake does). The engine embeds the SPIR-V compiled by shaders/.
find_program(CARGO cargo HINTS "$ENV{HOME}/.cargo/bin" REQUIRED)

set(VKPICK_ENGINE_DIR "${CMAKE_SOURCE_DIR}/engine")
# A second build tree (e.g. the sanitizer build) may point this at the first one's, so the
# engine (built the same way in both) is compiled once.
set(VKPICK_CARGO_TARGET_DIR "${CMAKE_BINARY_DIR}/cargo" CACHE PATH "cargo's target folder")
# The engine is always built optimised: debug Rust is far too slow to drive the GPU.
set(VKPICK_ENGINE_LIB "${VKPICK_CARGO_TARGET_DIR}/release/libvkpick_engine.a")

# build.rs generates the engine's GPU types from the shared headers (bindgen).
file(GLOB_RECURSE engine_sources CONFIGURE_DEPENDS "${VKPICK_ENGINE_DIR}/src/*.rs"
     "${CMAKE_SOURCE_DIR}/shaders/shared/*.h")
# The engine embeds the SPIR-V from a folder inside cargo's target folder, copied there only
# when it differs: every build tree sharing that target folder (the sanitizer build, the
# wheel's) then passes cargo the same VKPICK_SPIRV_DIR and the same files, and the engine
# is not compiled again for a folder name.
set(VKPICK_ENGINE_SPIRV_DIR "${VKPICK_CARGO_TARGET_DIR}/spirv")
set(engine_spirv "")
foreach(spv IN LISTS VKPICK_SPIRV_FILES)
  get_filename_component(name "${spv}" NAME)
  list(APPEND engine_spirv "${VKPICK_ENGINE_SPIRV_DIR}/${name}")
endforeach()
add_custom_command(
  OUTPUT ${engine_spirv}
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${VKPICK_ENGINE_SPIRV_DIR}"
  COMMAND "${CMAKE_COMMAND}" -E copy_if_different ${VKPICK_SPIRV_FILES} "${VKPICK_ENGINE_SPIRV_DIR}"
  DEPENDS ${VKPICK_SPIRV_FILES}
  COMMENT "SPIR-V for the engine"
  VERBATIM)
set(cargo_env ${CMAKE_COMMAND} -E env "VKPICK_SPIRV_DIR=${VKPICK_ENGINE_SPIRV_DIR}"
    "CARGO_TARGET_DIR=${VKPICK_CARGO_TARGET_DIR}")

add_custom_command(
  OUTPUT "${VKPICK_ENGINE_LIB}"
  COMMAND ${cargo_env} "${CARGO}" build --locked --release --quiet
          --manifest-path "${VKPICK_ENGINE_DIR}/Cargo.toml"
  DEPENDS ${engine_sources} ${engine_spirv} "${VKPICK_ENGINE_DIR}/Cargo.toml"
          "${VKPICK_ENGINE_DIR}/Cargo.lock" "${VKPICK_ENGINE_DIR}/build.rs"
  COMMENT "cargo: vkpick engine"
  USES_TERMINAL
  VERBATIM)
add_custom_target(vkpick_engine_build DEPENDS "${VKPICK_ENGINE_LIB}")
add_dependencies(vkpick_engine_build vkpick_shaders)

add_library(vkpick_engine STATIC IMPORTED GLOBAL)
set_target_properties(vkpick_engine PROPERTIES
  IMPORTED_LOCATION "${VKPICK_ENGINE_LIB}"
  # vkpick_engine.h includes shared/types.h, whose structs the ABI takes.
  INTERFACE_INCLUDE_DIRECTORIES "${VKPICK_ENGINE_DIR}/include;${CMAKE_SOURCE_DIR}/shaders"
  INTERFACE_LINK_LIBRARIES "Threads::Threads;${CMAKE_DL_LIBS};m")
add_dependencies(vkpick_engine vkpick_engine_build)
add_library(vkpick::engine ALIAS vkpick_engine)

# vkpick_add_engine_tests(NAME CACHE_ROOT ENV [cargo test arguments...]): `cargo test` as
# ctest entry NAME, with validation on, ENV (a list of VAR=value) and a pipeline cache
# folder of its own under CACHE_ROOT (the test_cache fixture empties it first).
function(vkpick_add_engine_tests name cache_root env)
  add_test(NAME ${name}
           COMMAND ${cargo_env} "${CARGO}" test --locked --release
                   --manifest-path "${VKPICK_ENGINE_DIR}/Cargo.toml" ${ARGN})
  set(environment "VKPICK_VALIDATION=1" "XDG_CACHE_HOME=${cache_root}/${name}" ${env})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${environment}"
                       FIXTURES_REQUIRED test_cache TIMEOUT 900)
endfunction()
