# GLSL -> SPIR-V with glslangValidator at build time. Any warning fails the build.
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

set(VKPICK_SPIRV_DIR "${CMAKE_BINARY_DIR}/spirv" CACHE INTERNAL "Compiled SPIR-V")
file(GLOB VKPICK_SHADER_HEADERS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/shared/*.h"
     "${CMAKE_CURRENT_SOURCE_DIR}/shared/*.glsl"
     "${CMAKE_CURRENT_SOURCE_DIR}/*.glsl")
set(VKPICK_SHADERS pick_bvh.comp pick_tiles.comp)

set(spirv_outputs "")
foreach(shader IN LISTS VKPICK_SHADERS)
  set(out "${VKPICK_SPIRV_DIR}/${shader}.spv")
  add_custom_command(
    OUTPUT "${out}"
    COMMAND "${CMAKE_COMMAND}" -DGLSLANG=${GLSLANG_VALIDATOR}
            -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/${shader} -DOUT=${out}
            -P "${CMAKE_CURRENT_SOURCE_DIR}/compile_shader.cmake"
    DEPENDS "${shader}" ${VKPICK_SHADER_HEADERS} compile_shader.cmake
    COMMENT "glslang: ${shader}"
    VERBATIM)
  list(APPEND spirv_outputs "${out}")
endforeach()
# pick_bvh.comp a second time with INSTANCED: the two-level traversal of instanced scenes
# (docs/architecture.md, "Two-level BVH"), a pipeline of its own so the flat one is the
# same SPIR-V as without it.
set(out "${VKPICK_SPIRV_DIR}/pick_inst.comp.spv")
add_custom_command(
  OUTPUT "${out}"
  COMMAND "${CMAKE_COMMAND}" -DGLSLANG=${GLSLANG_VALIDATOR}
          -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/pick_bvh.comp -DOUT=${out} -DDEFINE=INSTANCED
          -P "${CMAKE_CURRENT_SOURCE_DIR}/compile_shader.cmake"
  DEPENDS pick_bvh.comp ${VKPICK_SHADER_HEADERS} compile_shader.cmake
  COMMENT "glslang: pick_bvh.comp (INSTANCED)"
  VERBATIM)
list(APPEND spirv_outputs "${out}")
add_custom_target(vkpick_shaders DEPENDS ${spirv_outputs})
set(VKPICK_SPIRV_FILES ${spirv_outputs} CACHE INTERNAL "")
