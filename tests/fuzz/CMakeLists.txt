# The libFuzzer targets, a project of its own built with clang by scripts/fuzz: each
# target compiles the host sources it exercises with -fsanitize=fuzzer,address,undefined
# (no engine, no device). Seeds are in corpus/<target>/.
cmake_minimum_required(VERSION 3.25)
project(vkpick_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): run scripts/fuzz")
endif()

find_package(glm REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)

set(root "${CMAKE_CURRENT_SOURCE_DIR}/../..")
set(host "${root}/host")
set(sanitize -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer)

# The readers and what they need, once, without libFuzzer's main.
add_library(fuzz_host STATIC
  "${host}/base/errors.cpp" "${host}/base/json_text.cpp" "${host}/io/json_input.cpp"
  "${host}/scene/mesh.cpp" "${host}/scene/camera.cpp" "${host}/scene/scene_graph.cpp"
  "${host}/scene/animation.cpp" "${host}/scene/gltf_camera.cpp" "${host}/scene/scene_instances.cpp"
  "${host}/scene/scene_setup.cpp" "${host}/scene/scene_origin.cpp" "${host}/load/mesh_io.cpp"
  "${host}/load/obj_reader.cpp"
  "${host}/load/ply_reader.cpp" "${host}/load/stl_reader.cpp" "${host}/load/gltf_reader.cpp"
  "${host}/load/builtin_scenes.cpp" "${host}/load/load_mesh.cpp" "${host}/load/open_scene.cpp"
  "${host}/load/camera_file.cpp"
  "${host}/requests/requests.cpp" "${host}/service/protocol.cpp"
  "${host}/service/ops/fields.cpp" "${host}/service/ops/parse.cpp")
# (engine/include for the engine's C types that scene_instances.h names; nothing of the
# engine is linked.)
target_include_directories(fuzz_host PUBLIC "${host}" "${root}/shaders" "${root}/engine/include")
target_compile_options(fuzz_host PUBLIC -fsanitize=fuzzer-no-link,address,undefined
                       -fno-sanitize-recover=all -fno-omit-frame-pointer -ffp-contract=off -g -O1
                       -Wall -Wextra -Wpedantic -Werror)
target_link_options(fuzz_host PUBLIC -fsanitize=address,undefined)
target_link_libraries(fuzz_host PUBLIC glm::glm nlohmann_json::nlohmann_json)

set(targets obj ply stl gltf camera service_request)
foreach(t IN LISTS targets)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE fuzz_host)
  target_compile_options(fuzz_${t} PRIVATE ${sanitize} -g -O1)
  target_link_options(fuzz_${t} PRIVATE ${sanitize})
endforeach()
