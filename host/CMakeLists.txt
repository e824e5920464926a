# The C++ host: camera animation, meshes, the CPU reference, the backends and the CLI.
configure_file(version.h.in "${CMAKE_CURRENT_BINARY_DIR}/generated/version.h" @ONLY)

# Shared by the CLI and the tests. -ffp-contract=off: the CPU reference must round like
# the shader's `precise` arithmetic (no fused multiply-add), so both see the same edges.
# -Wno-restrict: gcc 12 reports false -Wrestrict overlaps inside std::string at -O3
# (GCC bug 105329).
set(VKPICK_HOST_FLAGS -Wall -Wextra -Wpedantic -Werror -Wno-restrict -ffp-contract=off)

add_library(vkpick_host STATIC
  camera.cpp
  mesh.cpp
  obj_reader.cpp
  builtin_scenes.cpp
  reference.cpp
  engine_client.cpp
  caster.cpp
  pick_output.cpp
  npy.cpp)
target_include_directories(vkpick_host PUBLIC
  "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_SOURCE_DIR}/shaders"
  "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_compile_options(vkpick_host PUBLIC ${VKPICK_HOST_FLAGS})
target_link_libraries(vkpick_host PUBLIC glm::glm nlohmann_json::nlohmann_json
                      vkpick::engine Threads::Threads)

add_executable(vkpick main.cpp cli_pick.cpp cli_devices.cpp cli_common.cpp)
target_link_libraries(vkpick PRIVATE vkpick_host CLI11::CLI11)
target_sources(vkpick_host PRIVATE ray_input.cpp)  # arbitrary rays as users give them
add_subdirectory(service)  # `vkpick serve`: the picking service (docs/service.md)
target_sources(vkpick PRIVATE cli_serve.cpp cli_cast.cpp)
target_link_libraries(vkpick PRIVATE vkpick_service)
target_sources(vkpick_host PRIVATE mesh_io.cpp ply_reader.cpp stl_reader.cpp gltf_reader.cpp)  # PLY, STL, glTF input (tinygltf)
target_sources(vkpick PRIVATE cli_info.cpp)  # `vkpick info`
target_sources(vkpick_host PRIVATE atomic_file.cpp png_writer.cpp false_color.cpp frame_images.cpp frame_schedule.cpp frames_manifest.cpp frames.cpp progress.cpp signals.cpp)  # `vkpick frames` (docs/frames.md)
find_package(ZLIB REQUIRED)  # deflate for the PNG pictures of `vkpick frames`
target_link_libraries(vkpick_host PUBLIC ZLIB::ZLIB)
target_sources(vkpick PRIVATE cli_frames.cpp cli_merge_manifests.cpp)  # `vkpick frames`, `vkpick merge-manifests`
