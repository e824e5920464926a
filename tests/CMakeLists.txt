# Everything ctest runs. Validation layers are on for every test that touches the device,
# and a validation message fails the test.
find_package(GTest REQUIRED)
include(GoogleTest)
# Debian's python3, where scripts/setup installs pytest and numpy (a python3 earlier on
# PATH, e.g. from pyenv, may lack them).
if(EXISTS /usr/bin/python3 AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter)

set(test_env "VKPICK_VALIDATION=1" "VKPICK_SHARED_MESHES=${VKPICK_SHARED_MESHES}")

# The host's includes run one way: scripts/include-graph fails when two folders of host/
# include each other, directly or around a circle (docs/architecture.md, "The host's
# folders").
add_test(NAME lint.include_graph
         COMMAND "${Python3_EXECUTABLE}" "${CMAKE_SOURCE_DIR}/scripts/include-graph"
                 --root "${CMAKE_SOURCE_DIR}")

# Every test has a pipeline cache folder (XDG_CACHE_HOME) of its own, never the user's
# ~/.cache, so no cache left by another test or an earlier run changes it: each GPU test
# process makes a fresh one and removes it (tests/gpu/test_support.h), each pytest case has
# one in its tmp_path (tests/e2e/conftest.py), and each cargo entry one under
# build/test-cache, emptied before the tests run.
set(test_cache "${CMAKE_BINARY_DIR}/test-cache")
add_test(NAME test_cache.clean COMMAND "${CMAKE_COMMAND}" -E rm -rf "${test_cache}")
set_tests_properties(test_cache.clean PROPERTIES FIXTURES_SETUP test_cache)
# One pick warms Mesa's own shader cache (mesa_shader_cache_db in XDG_CACHE_HOME); each GPU
# test process starts from a copy of it (VKPICK_TEST_DRIVER_CACHE_DIR), so llvmpipe does not
# compile the shader again in each of them. vkpick's pipeline cache stays per test.
add_test(NAME test_cache.driver COMMAND $<TARGET_FILE:vkpick> pick --mesh builtin:tri --pixel 1,1)
set_tests_properties(test_cache.driver PROPERTIES ENVIRONMENT "XDG_CACHE_HOME=${test_cache}/driver"
                     FIXTURES_REQUIRED test_cache FIXTURES_SETUP test_driver_cache)

# The second run of the cast and BVH suites takes a discrete GPU's memory paths on
# whatever device this is (lavapipe's memory is unified and coherent, so they would
# never run): scene data staged through a copy, every mapping flushed and invalidated.
set(staged_env "VKPICK_FORCE_STAGED=1")
# Frames through the screen-tile bins whenever the view allows (not only when they look
# cheaper): the bins' answers against the same oracles.
set(tiles_env "VKPICK_TILES=always")

# C++ unit tests of the host (camera, rays, intersection, OBJ reader, scenes, reference).
file(GLOB unit_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp")
add_executable(vkpick_unit_tests ${unit_sources})
# vkpick_service for its pure parts (the HTTP framing rules, the scene listing).
target_link_libraries(vkpick_unit_tests PRIVATE vkpick_host vkpick_service GTest::gtest_main)
# Unity files of several tests each: googletest's headers are parsed once per batch.
set_target_properties(vkpick_unit_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
# They never touch the device or its pipeline cache.
# (One environment variable: see the GPU tests below.)
gtest_discover_tests(vkpick_unit_tests TEST_PREFIX "unit." PROPERTIES ENVIRONMENT
                     "XDG_CACHE_HOME=${test_cache}/unit" DISCOVERY_TIMEOUT 60)

# The Vulkan engine against the CPU reference, ray by ray.
file(GLOB gpu_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/gpu/*_test.cpp")
add_executable(vkpick_gpu_tests ${gpu_sources})
target_link_libraries(vkpick_gpu_tests PRIVATE vkpick_host GTest::gtest_main)
set_target_properties(vkpick_gpu_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
target_compile_definitions(vkpick_gpu_tests PRIVATE
                           VKPICK_TEST_DRIVER_CACHE_DIR="${test_cache}/driver/mesa_shader_cache_db")
# CMake 3.25's gtest_discover_tests writes a list-valued property's entries as separate
# arguments, so only the first would reach ENVIRONMENT: each run gets one variable. (The
# harness turns validation on itself and finds ../shared/meshes on its own.)
gtest_discover_tests(vkpick_gpu_tests TEST_PREFIX "gpu."
                     PROPERTIES ENVIRONMENT "VKPICK_VALIDATION=1"
                     FIXTURES_REQUIRED test_driver_cache TIMEOUT 600 DISCOVERY_TIMEOUT 60)
gtest_discover_tests(vkpick_gpu_tests TEST_PREFIX "gpu.staged."
                     TEST_FILTER "BvhVsBrute.*:GpuVsReference.*"
                     PROPERTIES ENVIRONMENT "${staged_env}"
                     FIXTURES_REQUIRED test_driver_cache TIMEOUT 600 DISCOVERY_TIMEOUT 60)
# And with every frame the bins can serve cast through them (by default they take only the
# frames whose lists look short; engine/src/accel/tiles/).
gtest_discover_tests(vkpick_gpu_tests TEST_PREFIX "gpu.tiles."
                     TEST_FILTER "BvhVsBrute.*:GpuVsReference.*:DeterminismGpu.*:WatertightGpu.*"
                     PROPERTIES ENVIRONMENT "${tiles_env}"
                     FIXTURES_REQUIRED test_driver_cache TIMEOUT 600 DISCOVERY_TIMEOUT 60)

# The engine's own cargo tests, and its cast, BVH and instanced suites again on the staged
# paths (an instanced scene rewrites its instance table and top level through mappings).
vkpick_add_engine_tests(engine.cargo_test "${test_cache}" "")
vkpick_add_engine_tests(engine.cargo_test.staged "${test_cache}" "${staged_env}"
                        --test cast --test bvh --test ffi --test instances)
set_tests_properties(engine.cargo_test PROPERTIES COST 100)

# End-to-end tests of the vkpick binary (pytest).
# One ctest entry per file (e2e/test_NAME.py is e2e.NAME), so ctest runs them side by side
# (scripts/test: --parallel); every pytest session copies the driver cache the
# test_cache.driver fixture warmed instead of warming its own.
set(e2e_env "${test_env};VKPICK_BIN=$<TARGET_FILE:vkpick>;VKPICK_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
    "VKPICK_TEST_DRIVER_CACHE_DIR=${test_cache}/driver/mesa_shader_cache_db")
file(GLOB e2e_files CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_*.py")
# The Kubernetes manifests' schema test needs kubernetes-validate, which only the .venv has:
# it runs below with the .venv's python (e2e.deploy_kubernetes), not with Debian's.
list(FILTER e2e_files EXCLUDE REGEX "/test_deploy_kubernetes\\.py$")
foreach(file IN LISTS e2e_files)
  get_filename_component(stem "${file}" NAME_WE)
  string(REGEX REPLACE "^test_" "" name "${stem}")
  add_test(NAME e2e.${name} COMMAND "${Python3_EXECUTABLE}" -m pytest -q -rsP -p no:cacheprovider "${file}")
  set_tests_properties(e2e.${name} PROPERTIES TIMEOUT 900 ENVIRONMENT "${e2e_env}"
                       FIXTURES_REQUIRED test_driver_cache)
endforeach()
# The casting end-to-end tests again on the staged paths: rays, both accelerations, the
# real meshes, the service over stdio.
add_test(NAME e2e.staged
         COMMAND "${Python3_EXECUTABLE}" -m pytest -q -rs -p no:cacheprovider
                 "${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_cast.py"
                 "${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_accel.py"
                 "${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_real_mesh.py"
                 "${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_serve_stdio.py")
set_tests_properties(e2e.staged PROPERTIES TIMEOUT 900 FIXTURES_REQUIRED test_driver_cache
                     ENVIRONMENT "${e2e_env};${staged_env}")
# The float64 oracle, the accelerations and the golden outputs again with every frame
# through the bins.
add_test(NAME e2e.tiles
         COMMAND "${Python3_EXECUTABLE}" -m pytest -q -rs -p no:cacheprovider
                 "${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_float64_oracle.py"
                 "${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_accel.py"
                 "${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_golden.py")
set_tests_properties(e2e.tiles PROPERTIES TIMEOUT 900 FIXTURES_REQUIRED test_driver_cache
                     ENVIRONMENT "${e2e_env};${tiles_env}")

# The animated glTF tests again with every glTF scene cast flattened (by default a moving
# scene is cast as instances: host/scene/scene_instances.h), and with every one cast as
# instances, static ones too; each against the same flattened files, on the BVH alone
# (VKPICK_INSTANCES changes nothing else: tests/e2e/test_animation.py).
foreach(mode never always)
  set(name e2e.animation.flat)
  if(mode STREQUAL "always")
    set(name e2e.animation.instanced)
  endif()
  add_test(NAME ${name}
           COMMAND "${Python3_EXECUTABLE}" -m pytest -q -rs -p no:cacheprovider
                   "${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_animation.py"
                   "${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_animation_all.py")
  set_tests_properties(${name} PROPERTIES TIMEOUT 900 FIXTURES_REQUIRED test_driver_cache
                       ENVIRONMENT "${e2e_env};VKPICK_INSTANCES=${mode}")
endforeach()

# The Python package (tests/python, pytest under the .venv's python that built the module):
# its API against the CLI and the float64 oracle, the Dask example, and (python.wheel) the
# wheel installed into a fresh virtual environment. In CI the package must be built: the
# tests are never silently absent there.
# With --parallel, ctest starts the tests with the highest COST first (after a run, it uses
# the times it measured instead): the longest ones, in seconds on two cores, so no long
# test starts last and runs alone.
set_tests_properties(e2e.float64_oracle e2e.tiles PROPERTIES COST 120)
set_tests_properties(e2e.serve_soak PROPERTIES COST 70)  # 60 s in CI
set_tests_properties(e2e.frames e2e.queries e2e.pipeline_cache PROPERTIES COST 40)
if(VKPICK_PYTHON)
  set(python_env "${test_env};PYTHONPATH=${CMAKE_BINARY_DIR}/python;VKPICK_BIN=$<TARGET_FILE:vkpick>"
      "VKPICK_SOURCE_DIR=${CMAKE_SOURCE_DIR};VKPICK_CARGO_TARGET_DIR=${VKPICK_CARGO_TARGET_DIR}"
      "VKPICK_TEST_DRIVER_CACHE_DIR=${test_cache}/driver/mesa_shader_cache_db")
  add_test(NAME python.api
           COMMAND "${VKPICK_PYTHON_EXECUTABLE}" -m pytest -q -rs -p no:cacheprovider
                   --ignore "${CMAKE_CURRENT_SOURCE_DIR}/python/test_wheel.py"
                   "${CMAKE_CURRENT_SOURCE_DIR}/python")
  add_test(NAME python.wheel
           COMMAND "${VKPICK_PYTHON_EXECUTABLE}" -m pytest -q -rs -p no:cacheprovider
                   "${CMAKE_CURRENT_SOURCE_DIR}/python/test_wheel.py")
  set_tests_properties(python.api python.wheel PROPERTIES TIMEOUT 1200 ENVIRONMENT "${python_env}"
                       FIXTURES_REQUIRED test_driver_cache)
  set_tests_properties(python.wheel PROPERTIES COST 150)
  # The viewer page of `vkpick serve` in headless Chromium (Debian's chromium, driven by
  # Playwright from the .venv); without them it skips, which in CI is a failure.
  add_test(NAME browser.viewer
           COMMAND "${VKPICK_PYTHON_EXECUTABLE}" -m pytest -q -rs -p no:cacheprovider
                   "${CMAKE_CURRENT_SOURCE_DIR}/browser")
  set_tests_properties(browser.viewer PROPERTIES TIMEOUT 900 ENVIRONMENT "${e2e_env}"
                       FIXTURES_REQUIRED test_driver_cache)
  # deploy/kubernetes against the Kubernetes API schema (kubernetes-validate from the .venv).
  # Not in the sanitized build, which has no .venv's python (and no host code to check
  # here); in CI without a .venv, python.api below fails the run.
  add_test(NAME e2e.deploy_kubernetes
           COMMAND "${VKPICK_PYTHON_EXECUTABLE}" -m pytest -q -rs -p no:cacheprovider
                   "${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_deploy_kubernetes.py")
  set_tests_properties(e2e.deploy_kubernetes PROPERTIES TIMEOUT 300 ENVIRONMENT "${e2e_env}"
                       FIXTURES_REQUIRED test_driver_cache)
elseif("$ENV{CI}" STREQUAL "true")
  add_test(NAME python.api COMMAND sh -c
           "echo 'CI=true but the Python package was not built (no .venv: run scripts/setup)' >&2; exit 1")
  add_test(NAME browser.viewer COMMAND sh -c
           "echo 'CI=true but there is no .venv with Playwright for the viewer tests: run scripts/setup' >&2; exit 1")
endif()
