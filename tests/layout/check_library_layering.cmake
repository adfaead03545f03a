cmake_minimum_required(VERSION 3.16)
# The numerical libraries (identify/, control/) keep reporting out:
#  - their public headers include neither nlohmann_json, yaml-cpp nor matio (the JSON
#    and YAML formats live in report/ and in the readers' .cc files);
#  - their messages name options by field (`budget`), never by a CLI flag
#    ("--budget"): the CLI (apps/) adds its flags.
# Usage: cmake -DSOURCE_DIR=<repo> -P check_library_layering.cmake
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "SOURCE_DIR not set")
endif()
set(_bad "")
file(GLOB _headers "${SOURCE_DIR}/identify/include/trms/*.h" "${SOURCE_DIR}/control/include/trms/*.h")
list(LENGTH _headers _nh)
if(_nh LESS 10)
  message(FATAL_ERROR "only ${_nh} public headers found under ${SOURCE_DIR}: wrong folder?")
endif()
foreach(_h IN LISTS _headers)
  file(STRINGS "${_h}" _hits REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"](nlohmann/|yaml-cpp/|matio)")
  foreach(_l IN LISTS _hits)
    list(APPEND _bad "${_h}: ${_l}")
  endforeach()
endforeach()
file(GLOB _sources "${SOURCE_DIR}/identify/src/*.cc" "${SOURCE_DIR}/identify/src/*.h"
     "${SOURCE_DIR}/control/src/*.cc" "${SOURCE_DIR}/control/src/*.h")
foreach(_s IN LISTS _sources)
  # A string literal that contains --word.
  file(STRINGS "${_s}" _hits REGEX "\"[^\"]*--[a-z][^\"]*\"")
  foreach(_l IN LISTS _hits)
    list(APPEND _bad "${_s}: names a CLI flag: ${_l}")
  endforeach()
endforeach()
if(_bad)
  string(REPLACE ";" "\n  " _list "${_bad}")
  message(FATAL_ERROR "layering broken:\n  ${_list}")
endif()
list(LENGTH _sources _ns)
message(STATUS "${_nh} public headers without nlohmann/yaml-cpp, ${_ns} library sources without CLI flags")
