# All dependencies are Debian packages (scripts/setup.sh installs them).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(SUNDIALS REQUIRED COMPONENTS cvode nvecserial sunmatrixdense sunlinsoldense)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# LAPACK (Fortran interface): ordered QZ/Schur for the CARE solver (control/src/care*.cc).
find_package(LAPACK REQUIRED)
# libmatio (MATLAB .mat v5/v7.3 logs, identify/src/mat_log.cc): Debian ships a
# pkg-config file, no CMake package.
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
if(TRMS_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(TRMS_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
if(TRMS_WITH_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
endif()

# yaml-cpp 0.7 in Debian exports the target "yaml-cpp" without a namespace.
if(TARGET yaml-cpp::yaml-cpp)
  set(TRMS_YAML_TARGET yaml-cpp::yaml-cpp)
else()
  set(TRMS_YAML_TARGET yaml-cpp)
endif()
