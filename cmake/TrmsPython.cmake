# The Python module `trms` (python/): pybind11 and NumPy from Debian
# (pybind11-dev, python3-dev, python3-numpy; scripts/setup.sh). Built for
# Debian's interpreter /usr/bin/python3 when it exists (a pyenv or virtualenv
# python3 first on PATH may lack NumPy); -DPython_EXECUTABLE=... overrides it.
if(TRMS_PYTHON AND TRMS_FUZZ)
  message(STATUS "trms: no Python module in the sanitizer build (TRMS_FUZZ)")
  set(TRMS_PYTHON OFF)
endif()
if(TRMS_PYTHON)
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the trms module")
  endif()
  find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
  set(PYBIND11_FINDPYTHON ON)
  if(Python_FOUND)
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
  if(NOT Python_FOUND OR NOT pybind11_FOUND)
    message(STATUS "trms: pybind11 or the Python headers not found: no Python module "
                   "(scripts/setup.sh installs pybind11-dev python3-dev python3-numpy)")
    set(TRMS_PYTHON OFF)
  endif()
endif()
if(TRMS_PYTHON)
  # Static libraries linked into a shared extension must be position independent.
  set_target_properties(trms_core trms_identify trms_control trms_report trms_cli
    PROPERTIES POSITION_INDEPENDENT_CODE ON)
  set(TRMS_PYTHON_INSTALL_DIR
    "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where cmake --install puts the Python package trms (relative to the prefix)")
  add_subdirectory(python)
  message(STATUS "trms: Python module for ${Python_EXECUTABLE} (${Python_VERSION}) into ${CMAKE_BINARY_DIR}/python")
endif()
