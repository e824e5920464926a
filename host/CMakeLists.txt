# The C++ host, one folder a concept (docs/architecture.md, "The host's folders"). Includes
# run one way, down this list and never back up (scripts/include-graph, the
# lint.include_graph test, checks it):
#   cli/, service/, python/   the front ends: the `vkpick` command (one file a subcommand),
#             `vkpick serve` (its own CMakeLists.txt), the Python package's native module
#   frames/   the tiled frame executor; `vkpick frames`: schedule, pictures, manifest, progress,
#             signals
#   requests/ the request layer: requests, their validators and executors, hit records,
#             what `vkpick info` reports
#   load/     opening a scene: mesh readers, builtin scenes, mesh specs, camera files
#   cast/     the casters (engine client, CPU reference), queries, a moving scene's caster
#   scene/    what is seen: meshes, scene graphs and animation, placed instances, cameras
#   io/       bytes in and out: JSON input rules, NPY and PNG writers, atomic files
#   base/     what everything needs: errors, the shortest-number text, parallel loops,
#             enum name tables
# Includes name the folder: #include "scene/camera.h".
configure_file(cli/version.h.in "${CMAKE_CURRENT_BINARY_DIR}/generated/version.h" @ONLY)

# Shared by the CLI and the tests. -ffp-contract=off: the CPU reference must round like
# the shader's `precise` arithmetic (no fused multiply-add), so both see the same edges.
# -Wno-restrict: gcc 12 reports false -Wrestrict overlaps inside std::string at -O3
# (GCC bug 105329).
set(VKPICK_HOST_FLAGS -Wall -Wextra -Wpedantic -Werror -Wno-restrict -ffp-contract=off)

find_package(ZLIB REQUIRED)  # deflate for the PNG pictures of `vkpick frames`

add_library(vkpick_host STATIC
  base/errors.cpp
  base/json_text.cpp
  io/json_input.cpp
  io/npy.cpp
  io/png_writer.cpp
  io/atomic_file.cpp
  scene/mesh.cpp
  scene/scene_origin.cpp
  scene/camera.cpp
  scene/gltf_camera.cpp
  scene/animation.cpp
  scene/scene_graph.cpp
  scene/scene_instances.cpp
  scene/scene_setup.cpp
  cast/reference.cpp
  cast/engine_client.cpp
  cast/caster.cpp
  cast/scene_caster.cpp
  load/builtin_scenes.cpp
  load/load_mesh.cpp
  load/open_scene.cpp
  load/camera_file.cpp
  load/mesh_io.cpp
  load/obj_reader.cpp
  load/ply_reader.cpp
  load/stl_reader.cpp
  requests/requests.cpp
  requests/executors.cpp
  requests/pick_output.cpp
  requests/mesh_info.cpp
  frames/false_color.cpp
  frames/frame_images.cpp
  frames/frame_schedule.cpp
  frames/frames_manifest.cpp
  frames/frame_executor.cpp
  frames/frames.cpp
  frames/progress.cpp
  frames/signals.cpp
  # Last, so that no source follows it in its unity file: after tiny_gltf.h, gcc takes
  # types holding an nlohmann::json (CameraSpec) as less visible than their fields.
  load/gltf_reader.cpp)
target_include_directories(vkpick_host PUBLIC
  "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_SOURCE_DIR}/shaders"
  "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_compile_options(vkpick_host PUBLIC ${VKPICK_HOST_FLAGS})
# Unity files of several sources each: the big headers (nlohmann/json, GLM, tinygltf)
# are parsed once per batch rather than once per file.
set_target_properties(vkpick_host PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
if(VKPICK_PYTHON)
  set_target_properties(vkpick_host PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
target_link_libraries(vkpick_host PUBLIC glm::glm nlohmann_json::nlohmann_json
                      vkpick::engine Threads::Threads ZLIB::ZLIB)

add_subdirectory(service)  # `vkpick serve`: the picking service (docs/service.md)

add_executable(vkpick
  cli/main.cpp
  cli/cli_common.cpp
  cli/cli_pick.cpp
  cli/cli_select.cpp
  cli/cli_devices.cpp
  cli/cli_serve.cpp
  cli/cli_cast.cpp
  cli/cli_info.cpp
  cli/cli_frames.cpp
  cli/cli_merge_manifests.cpp
  cli/cli_definition.cpp
  cli/cli_suggest.cpp
  cli/cli_completion.cpp
  cli/cli_manpage.cpp)
target_link_libraries(vkpick PRIVATE vkpick_host vkpick_service CLI11::CLI11)
# Every command's file includes CLI11, which is header-only here (Debian's 2.1) and costs
# about 5 s of compile per file: the commands compile as two unity files instead of ten.
set_target_properties(vkpick PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 5)
# `cmake --install build --prefix /usr/local` (scripts/demo) puts the command in
# PREFIX/bin; it is self-contained (SPIR-V embedded, engine linked in).
# (A wheel installs it into the environment's scripts instead: host/python/CMakeLists.txt.)
if(NOT SKBUILD)
  include(GNUInstallDirs)
  install(TARGETS vkpick RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
  # The manual page vkpick(1) and the bash, zsh and fish completions, which the built command
  # writes from its own command definitions (`vkpick manpage`, `vkpick completion SHELL`;
  # docs/cli.md), next to it; installed where man and the shells look.
  set(cli_generated "")
  foreach(pair "vkpick.1=manpage" "vkpick.bash=completion;bash" "vkpick.zsh=completion;zsh"
               "vkpick.fish=completion;fish")
    string(REPLACE "=" ";" pair "${pair}")
    list(POP_FRONT pair file)
    add_custom_command(
      OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/${file}"
      COMMAND "${CMAKE_COMMAND}" -P "${CMAKE_SOURCE_DIR}/cmake/write_stdout.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/${file}" "$<TARGET_FILE:vkpick>" ${pair}
      DEPENDS vkpick "${CMAKE_SOURCE_DIR}/cmake/write_stdout.cmake"
      COMMENT "Writing ${file} (vkpick ${pair})" VERBATIM)
    list(APPEND cli_generated "${CMAKE_CURRENT_BINARY_DIR}/${file}")
  endforeach()
  add_custom_target(vkpick_manpage_completions ALL DEPENDS ${cli_generated})
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/vkpick.1" DESTINATION "${CMAKE_INSTALL_MANDIR}/man1")
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/vkpick.bash" RENAME vkpick
          DESTINATION "${CMAKE_INSTALL_DATADIR}/bash-completion/completions")
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/vkpick.zsh" RENAME _vkpick
          DESTINATION "${CMAKE_INSTALL_DATADIR}/zsh/site-functions")
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/vkpick.fish"
          DESTINATION "${CMAKE_INSTALL_DATADIR}/fish/vendor_completions.d")
endif()

# The Python package's native module (host/python/, docs/python.md): linked into a shared
# object, so the host library is position-independent when it is built.
if(VKPICK_PYTHON)
  add_subdirectory(python)
  set(VKPICK_PYTHON_EXECUTABLE "${VKPICK_PYTHON_EXECUTABLE}" PARENT_SCOPE)
endif()
