# The Python package's native module, vkpick._vkpick (nanobind), over the same host library
# as the CLI. The package itself is python/vkpick/; `pip install .` builds both through
# scikit-build-core (pyproject.toml), and the normal build puts an importable copy in
# ${CMAKE_BINARY_DIR}/python for the tests.
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_VARIABLE nanobind_dir OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE nanobind_status ERROR_QUIET)
if(NOT nanobind_status EQUAL 0)
  message(FATAL_ERROR "VKPICK_PYTHON is on but ${Python_EXECUTABLE} has no nanobind "
          "(scripts/setup installs it into .venv; or pass -DVKPICK_PYTHON=OFF)")
endif()
find_package(nanobind CONFIG REQUIRED PATHS "${nanobind_dir}" NO_DEFAULT_PATH)

nanobind_add_module(_vkpick NB_STATIC NOMINSIZE module.cpp)
target_link_libraries(_vkpick PRIVATE vkpick_host)

set(package_sources "${CMAKE_SOURCE_DIR}/python/vkpick")
file(GLOB package_files CONFIGURE_DEPENDS "${package_sources}/*.py")
# py.typed marks the package as typed (PEP 561); the native module's types are in the
# stub _vkpick.pyi, which nanobind's stubgen writes from the built module.
list(APPEND package_files "${package_sources}/py.typed")
if(SKBUILD)
  set(stub_dir "${CMAKE_CURRENT_BINARY_DIR}")
else()
  set(build_package "${CMAKE_BINARY_DIR}/python/vkpick")
  set(stub_dir "${build_package}")
  set_target_properties(_vkpick PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${build_package}")
endif()
# The module imported on its own (as _vkpick, from where it was built): it needs nothing
# of the package.
nanobind_add_stub(_vkpick_stub MODULE _vkpick OUTPUT "${stub_dir}/_vkpick.pyi"
                  PYTHON_PATH "$<TARGET_FILE_DIR:_vkpick>" DEPENDS _vkpick)
if(SKBUILD)
  # The wheel: the module and its stub beside the package's Python files (wheel.packages),
  # the command in the environment's bin/.
  install(TARGETS _vkpick LIBRARY DESTINATION vkpick)
  install(FILES "${stub_dir}/_vkpick.pyi" DESTINATION vkpick)
  install(TARGETS vkpick RUNTIME DESTINATION "${SKBUILD_SCRIPTS_DIR}")
else()
  # An importable package in the build tree: PYTHONPATH=${CMAKE_BINARY_DIR}/python.
  set(copied "")
  foreach(f IN LISTS package_files)
    get_filename_component(name "${f}" NAME)
    add_custom_command(OUTPUT "${build_package}/${name}"
                       COMMAND ${CMAKE_COMMAND} -E copy_if_different "${f}" "${build_package}/${name}"
                       DEPENDS "${f}" VERBATIM)
    list(APPEND copied "${build_package}/${name}")
  endforeach()
  add_custom_target(vkpick_python_package ALL DEPENDS ${copied})
  add_dependencies(_vkpick vkpick_python_package)
endif()
set(VKPICK_PYTHON_EXECUTABLE "${Python_EXECUTABLE}" PARENT_SCOPE)
