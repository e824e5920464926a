# One build for all of vkpick: shaders -> SPIR-V (glslang), the Rust engine (cargo), the
# C++ host and CLI, and the tests (ctest).
cmake_minimum_required(VERSION 3.25)
project(vkpick VERSION 0.1.0 DESCRIPTION "Headless GPU picking" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Real meshes beside the checkout (../shared/meshes); tests that need them skip without.
set(VKPICK_SHARED_MESHES "${CMAKE_SOURCE_DIR}/../shared/meshes" CACHE PATH
    "Folder of third-party test meshes (optional)")

# The Python package's native module (host/python/): on for `pip install .`
# (scikit-build-core sets SKBUILD), and for a normal build whose Python has nanobind
# (scripts/build points it at the .venv that scripts/setup makes).
option(VKPICK_PYTHON "Build the Python module vkpick._vkpick (nanobind)" ${SKBUILD})

find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(shaders)
include(cmake/engine.cmake)
add_subdirectory(host)
# scripts/bench's driver (vkpick against Embree): built only on request, only with Embree.
add_subdirectory(scripts/bench_src)

if(SKBUILD)
  set(BUILD_TESTING OFF CACHE BOOL "" FORCE)  # a wheel carries the module and the command only
endif()
include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
