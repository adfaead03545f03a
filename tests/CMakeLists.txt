# One test binary per library (compiling Ceres/Eigen templates is the slow
# part of the build; fewer binaries keep it lean on 2 cores).
set(TRMS_SOURCE_DIR ${PROJECT_SOURCE_DIR})

if(TRMS_BUILD_TESTS)
  include(GoogleTest)
  # The MPI launcher for the distributed-tuning test (empty: built without MPI).
  set(TRMS_MPIEXEC "")
  if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
    set(TRMS_MPIEXEC "${MPIEXEC_EXECUTABLE}")
  endif()
  # The sanitizer build (TRMS_FUZZ: ASan + UBSan) runs the full identifications
  # 25-35x slower (Fit.AnglesOnlyLogsFlagTheRotorScale: 8.5 s -> > 300 s).
  set(_timeout 300)
  if(TRMS_FUZZ)
    set(_timeout 1500)
  endif()
  foreach(unit identify control cli)
    file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${unit}/*_test.cc)
    if(_srcs)
      add_executable(trms_${unit}_tests ${_srcs})
      target_link_libraries(trms_${unit}_tests PRIVATE trms_report trms_control trms_identify
        GTest::gtest GTest::gtest_main ${TRMS_YAML_TARGET} nlohmann_json::nlohmann_json trms_warnings)
      target_compile_definitions(trms_${unit}_tests PRIVATE
        TRMS_SOURCE_DIR="${TRMS_SOURCE_DIR}"
        TRMS_BINARY="$<TARGET_FILE:trms>" TRMS_MPIEXEC="${TRMS_MPIEXEC}")
      if(TRMS_FUZZ OR TRMS_SANITIZE)
        target_compile_definitions(trms_${unit}_tests PRIVATE TRMS_SANITIZED_TESTS=1)
      endif()
      add_dependencies(trms_${unit}_tests trms)
      trms_precompile(trms_${unit}_tests gtest/gtest.h Eigen/Dense nlohmann/json.hpp)
      gtest_discover_tests(trms_${unit}_tests DISCOVERY_TIMEOUT 60
        WORKING_DIRECTORY ${CMAKE_BINARY_DIR} PROPERTIES TIMEOUT ${_timeout})
    endif()
  endforeach()
  # The tests' spectra from LAPACK (spectra.h), for the identify and control tests.
  foreach(unit identify control)
    target_sources(trms_${unit}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/spectra.cc)
    target_link_libraries(trms_${unit}_tests PRIVATE LAPACK::LAPACK)
  endforeach()
  # The CARE tests' helpers (care_test_util.h), shared by the four CARE units.
  target_sources(trms_control_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/control/care_test_util.cc)
  target_include_directories(trms_control_tests PRIVATE ${PROJECT_SOURCE_DIR}/control/src)
  # Unity units of a few files each (trms_unity, cmake/TrmsPch.cmake). Units
  # of their own: the heaviest CARE and RH-LQR tests (each 15-36 s and
  # 1-1.6 GB alone), and the heap counter (it replaces malloc for the whole
  # binary).
  trms_unity(trms_cli_tests 7)
  # The CLI tests run the trms executable and read what it writes: their own
  # code does no numerics, and GoogleTest's and nlohmann/json's templates
  # optimised were half of their compile (unity unit 0: 22.3 s at -O3, 10.9 s
  # at -O0). The libraries they link stay optimised.
  target_compile_options(trms_cli_tests PRIVATE -O0)
  trms_unity(trms_identify_tests 7)
  set(_d ${CMAKE_CURRENT_SOURCE_DIR}/control)
  trms_unity(trms_control_tests 6 SKIP ${_d}/care_lyapunov_test.cc ${_d}/heap_counter_test.cc)
  # The MAT-log tests write their .mat files with matio (mat_log_test.cc).
  target_link_libraries(trms_identify_tests PRIVATE PkgConfig::MATIO)
  target_link_libraries(trms_cli_tests PRIVATE PkgConfig::MATIO)
endif()

if(TRMS_BUILD_BENCHMARKS)
  file(GLOB _bench CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cc)
  add_executable(trms_bench ${_bench})
  target_link_libraries(trms_bench PRIVATE trms_control trms_identify benchmark::benchmark
    benchmark::benchmark_main trms_warnings)
  target_compile_definitions(trms_bench PRIVATE TRMS_SOURCE_DIR="${TRMS_SOURCE_DIR}")
  # bench_lyapunov.cc times the CARE solver's private Lyapunov solves (care_impl.h).
  target_include_directories(trms_bench PRIVATE ${PROJECT_SOURCE_DIR}/control/src)
  target_link_libraries(trms_bench PRIVATE LAPACK::LAPACK)
  trms_precompile(trms_bench benchmark/benchmark.h Eigen/Dense)
  trms_unity(trms_bench 4)
endif()

# find_package(trms) from another project: install this build into a private
# prefix, then configure, build and run tests/consumer against it.
if(TRMS_BUILD_TESTS)
  set(_prefix ${CMAKE_BINARY_DIR}/consumer-test/prefix)
  set(_build ${CMAKE_BINARY_DIR}/consumer-test/build)
  set(_python "")
  if(TRMS_PYTHON)
    set(_python -DPYTHON=${Python_EXECUTABLE} -DPYTHON_DIR=${TRMS_PYTHON_INSTALL_DIR})
  endif()
  add_test(NAME InstalledPackageConsumer
    COMMAND ${CMAKE_COMMAND}
      -DBUILD_DIR=${CMAKE_BINARY_DIR} -DPREFIX=${_prefix} -DCONSUMER_BUILD=${_build}
      -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer -DCXX=${CMAKE_CXX_COMPILER}
      -DBUILD_TYPE=${CMAKE_BUILD_TYPE} -DSANITIZE=${TRMS_FUZZ}
      -DCONTROLLER=${PROJECT_SOURCE_DIR}/data/controllers/default.yaml ${_python}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
  set_tests_properties(InstalledPackageConsumer PROPERTIES TIMEOUT 600)
endif()

# The repository stands alone: no tracked file names a folder outside it.
if(TRMS_BUILD_TESTS)
  add_test(NAME SelfContainedRepository
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_self_contained.cmake)
endif()
# identify/ and control/ keep JSON/YAML out of their public headers and CLI
# flags out of their messages (report/ and apps/ hold those).
if(TRMS_BUILD_TESTS)
  add_test(NAME LibraryLayering
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_library_layering.cmake)
endif()
# The Python module's pytest suite (python/tests) against the module in
# build/python and the CLI in build/bin, with Debian's interpreter (NumPy).
if(TRMS_BUILD_TESTS AND TRMS_PYTHON)
  add_test(NAME PythonModule
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(PythonModule PROPERTIES TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;TRMS_SOURCE_DIR=${PROJECT_SOURCE_DIR};TRMS_BINARY=$<TARGET_FILE:trms>;PYTHONDONTWRITEBYTECODE=1")
endif()
