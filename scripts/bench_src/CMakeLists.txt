# The driver of scripts/bench: vkpick's Vulkan paths, the CPU reference and Embree 3 on the
# same rays in one process. Built only on request (scripts/bench builds the target
# vkpick_bench) and only where Embree is found: Embree is never a dependency of vkpick.
# The driver of scripts/bench-instances: instanced scenes (two-level BVH) against the
# flattened soup. Needs no Embree; built only on request.
add_executable(vkpick_bench_instances EXCLUDE_FROM_ALL bench_instances.cpp)
target_link_libraries(vkpick_bench_instances PRIVATE vkpick_host)
target_compile_options(vkpick_bench_instances PRIVATE -ffp-contract=off)

find_package(embree 3 CONFIG QUIET)
if(NOT embree_FOUND)
  message(STATUS "Embree 3 not found (libembree-dev): scripts/bench's driver is unavailable")
  return()
endif()
add_executable(vkpick_bench EXCLUDE_FROM_ALL bench_driver.cpp embree_caster.cpp agreement.cpp)
target_link_libraries(vkpick_bench PRIVATE vkpick_host embree)
