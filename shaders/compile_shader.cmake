# Compiles one shader; fails on errors and on any warning glslang prints.
# Arguments: -DGLSLANG=<glslangValidator> -DSRC=<shader> -DOUT=<spv> [-DDEFINE=<NAME>]
# (DEFINE: one preprocessor symbol, set to 1, for a variant of the shader)
get_filename_component(out_dir "${OUT}" DIRECTORY)
file(MAKE_DIRECTORY "${out_dir}")
set(define_arg "")
if(DEFINE)
  set(define_arg "-D${DEFINE}=1")
endif()
execute_process(
  COMMAND "${GLSLANG}" --target-env vulkan1.2 ${define_arg} -o "${OUT}" "${SRC}"
  RESULT_VARIABLE rc
  OUTPUT_VARIABLE out
  ERROR_VARIABLE err)
# glslang echoes the file name on success; anything else it prints is a diagnostic.
string(REPLACE "${SRC}" "" rest "${out}${err}")
string(STRIP "${rest}" rest)
if(NOT rc EQUAL 0 OR rest MATCHES "WARNING|ERROR|warning|error")
  file(REMOVE "${OUT}")
  message(FATAL_ERROR "glslang failed on ${SRC}:\n${out}${err}")
endif()
