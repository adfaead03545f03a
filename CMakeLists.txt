cmake_minimum_required(VERSION 3.25)
project(trms VERSION 0.1.0 LANGUAGES CXX)

# trms: identification, adaptive RH-LQR control, tuning and validation for the
# Twin Rotor MIMO System. See README.md.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Every executable lands in <build>/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

option(TRMS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TRMS_BUILD_BENCHMARKS "Build the Google Benchmark binary trms_bench" ON)
option(TRMS_WITH_MPI "Build MPI-distributed tuning when MPI is found" ON)
option(TRMS_FUZZ "Build the libFuzzer targets (clang; implies ASan and UBSan)" OFF)
# The Python module `trms` (python/, pybind11 + NumPy) into build/python; off
# when pybind11 or the Python headers are missing, and in the sanitizer build
# (an ASan-instrumented extension cannot be loaded into an uninstrumented
# interpreter).
option(TRMS_PYTHON "Build the Python module trms (pybind11) when pybind11 is found" ON)
if(TRMS_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/TrmsDependencies.cmake)
include(cmake/TrmsWarnings.cmake)
include(cmake/TrmsPch.cmake)

add_subdirectory(core)
add_subdirectory(identify)
add_subdirectory(control)
add_subdirectory(report)
add_subdirectory(apps)
include(cmake/TrmsPython.cmake)

if(TRMS_BUILD_TESTS OR TRMS_BUILD_BENCHMARKS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TRMS_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# ---------------------------------------------------------------------------
# Install: libraries, headers and an exported CMake package, so that another
# project can find_package(trms) and run the controller in its own loop
# (tests/consumer is such a project).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS trms_core trms_core_internal trms_identify trms_control trms_report trms_warnings EXPORT trmsTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS trms RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TRMS_PYTHON)
  install(DIRECTORY ${CMAKE_BINARY_DIR}/python/trms DESTINATION ${TRMS_PYTHON_INSTALL_DIR}
    PATTERN __pycache__ EXCLUDE)
endif()
install(DIRECTORY core/include/trms identify/include/trms control/include/trms report/include/trms DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT trmsTargets NAMESPACE trms:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trms)
configure_package_config_file(cmake/trmsConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/trmsConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trms)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/trmsConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/trmsConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/trmsConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trms)
