# The picking service behind `vkpick serve`: protocol, device worker with batching, the
# stdio and HTTP transports (cpp-httplib from Debian's libcpp-httplib-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)

add_library(vkpick_service STATIC
  protocol.cpp
  out_root.cpp
  device_worker.cpp
  fault_injection.cpp
  service.cpp
  shutdown.cpp
  stdio_transport.cpp
  access.cpp
  connection_pool.cpp
  http_transport.cpp)
target_link_libraries(vkpick_service PUBLIC vkpick_host PkgConfig::HTTPLIB)
