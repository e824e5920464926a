# The picking service behind `vkpick serve`: protocol, the operations (ops/, one file
# each), device worker with batching, the stdio and HTTP transports in transport/
# (cpp-httplib from Debian's libcpp-httplib-dev) and the viewer page it serves at GET /.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)

add_library(vkpick_service STATIC
  protocol.cpp
  ops/fields.cpp
  ops/parse.cpp
  ops/pick.cpp
  ops/cast.cpp
  ops/select.cpp
  ops/frame.cpp
  ops/image.cpp
  ops/camera.cpp
  ops/info.cpp
  ops/health.cpp
  ops/shutdown.cpp
  ops/reload.cpp
  out_root.cpp
  device_worker.cpp
  fault_injection.cpp
  service.cpp
  shutdown.cpp
  images.cpp
  scene_listing.cpp
  transport/stdio_transport.cpp
  transport/access.cpp
  transport/connection_pool.cpp
  transport/deadline_server.cpp
  transport/http_framing.cpp
  transport/http_transport.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/viewer_files.h)
target_link_libraries(vkpick_service PUBLIC vkpick_host PkgConfig::HTTPLIB)
set_target_properties(vkpick_service PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)

# The viewer page (GET /): the files under viewer/ compiled into the binary as byte arrays,
# so serving it needs no build step of its own and never reads the filesystem.
set(viewer_files index.html viewer.css favicon.svg viewer.js api.js camera.js input.js measure.js picture.js
                 scenes.js select.js)
list(TRANSFORM viewer_files PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/viewer/" OUTPUT_VARIABLE viewer_paths)
string(REPLACE ";" "," viewer_list "${viewer_files}")
add_custom_command(
  OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/viewer_files.h"
  COMMAND "${CMAKE_COMMAND}" "-DOUT=${CMAKE_CURRENT_BINARY_DIR}/viewer_files.h"
          "-DDIR=${CMAKE_CURRENT_SOURCE_DIR}/viewer" "-DFILES=${viewer_list}"
          -P "${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake"
  DEPENDS ${viewer_paths} "${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake"
  COMMENT "Embedding the viewer page"
  VERBATIM)
target_include_directories(vkpick_service PRIVATE "${CMAKE_CURRENT_BINARY_DIR}")
