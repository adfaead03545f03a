# The Python package trms: build/python/trms/{__init__.py, _trms*.so}.
#   PYTHONPATH=build/python /usr/bin/python3 -c "import trms"
set(TRMS_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/trms)
pybind11_add_module(_trms NO_EXTRAS
  ${CMAKE_CURRENT_SOURCE_DIR}/src/module.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/convert.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/control.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/src/stages.cc)
target_include_directories(_trms PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(_trms PRIVATE trms_cli trms_report trms_control trms_identify
  nlohmann_json::nlohmann_json trms_warnings)
trms_precompile(_trms pybind11/pybind11.h pybind11/numpy.h Eigen/Dense nlohmann/json.hpp)
set_target_properties(_trms PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${TRMS_PYTHON_DIR})
# The pure-Python part, copied next to the extension (configure_file re-runs
# when it changes).
file(GLOB _py CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/trms/*.py)
foreach(_f IN LISTS _py)
  get_filename_component(_n ${_f} NAME)
  configure_file(${_f} ${TRMS_PYTHON_DIR}/${_n} COPYONLY)
endforeach()
trms_unity(_trms 3)
