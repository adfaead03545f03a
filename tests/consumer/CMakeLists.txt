# A project outside trms that uses the installed package: find_package(trms)
# and the adaptive RH-LQR in its own control loop (tests/consumer/main.cc).
# tests/CMakeLists.txt installs trms into a temporary prefix, configures and
# builds this project against it and runs it (CTest: InstalledPackageConsumer).
cmake_minimum_required(VERSION 3.16)
project(trms_consumer CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(trms REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE trms::trms_control)
