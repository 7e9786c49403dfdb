# wbc._native: the compiled tick (native/README.md).  Built by scikit-build-core from pyproject.toml
# against the C++ libraries of the pinned PyPI wheels (libpinocchio, proxsuite, eiquadprog, cmeel-boost,
# cmeel-eigen) that pip installs into the build environment.
cmake_minimum_required(VERSION 3.22...3.31)
project(wbc_native LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT COMMAND_ERROR_IS_FATAL ANY)
find_package(nanobind CONFIG REQUIRED)
# numpy's C API headers (the record of an OK tick, native/src/module.cpp): numpy >= 2 builds a module that
# also runs against numpy 1.x
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE NUMPY_INCLUDE_DIR COMMAND_ERROR_IS_FATAL ANY)

# <site-packages>/cmeel.prefix of the interpreter that runs the build (pip's isolated build environment)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE CMEEL_PREFIX ERROR_QUIET COMMAND_ERROR_IS_FATAL ANY)
message(STATUS "cmeel prefix: ${CMEEL_PREFIX}")
list(PREPEND CMAKE_PREFIX_PATH "${CMEEL_PREFIX}")

find_package(pinocchio 4.1 CONFIG REQUIRED)
find_package(eiquadprog CONFIG REQUIRED)
# proxsuite's config asks for cereal (used only by proxsuite/serialization, not included here) and the
# wheels ship none: an empty target makes its find_dependency(cereal) a no-op.
if(NOT TARGET cereal::cereal)
  add_library(cereal::cereal INTERFACE IMPORTED)
endif()
find_package(proxsuite CONFIG REQUIRED COMPONENTS proxsuite)
find_package(Boost 1.90 CONFIG QUIET)  # only for its version in the build record

# one file per task, contact and constraint in native/src/tasks/: a new file is picked up by the glob
file(GLOB WBC_NATIVE_SOURCES CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/native/src/*.cpp"
  "${CMAKE_CURRENT_SOURCE_DIR}/native/src/tasks/*.cpp")

# NOMINSIZE: nanobind would compile with -Os
nanobind_add_module(_native NB_STATIC NOMINSIZE ${WBC_NATIVE_SOURCES})
target_include_directories(_native PRIVATE "${NUMPY_INCLUDE_DIR}")
target_link_libraries(_native PRIVATE pinocchio::pinocchio_default eiquadprog::eiquadprog proxsuite::proxsuite)
# -O3 but never -march=native: Eigen's alignment must match the prebuilt libpinocchio's (it segfaults)
target_compile_options(_native PRIVATE -O3)

# load the cmeel libraries from the run-time site-packages: <site-packages>/wbc/_native*.so -> ../cmeel.prefix/lib
set(_rpath "$ORIGIN/../cmeel.prefix/lib")
if(SKBUILD_STATE STREQUAL "editable")
  # a rebuilding editable install loads the module from its build folder: point at the build env's prefix too
  list(APPEND _rpath "${CMEEL_PREFIX}/lib")
endif()
set_target_properties(_native PROPERTIES INSTALL_RPATH "${_rpath}")

install(TARGETS _native LIBRARY DESTINATION wbc)
configure_file(native/src/_build_info.py.in "${CMAKE_CURRENT_BINARY_DIR}/_native_build_info.py" @ONLY)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/_native_build_info.py" DESTINATION wbc)
