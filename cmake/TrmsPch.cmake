# Precompiled headers. A translation unit of trms spends 1-2 s of its compile
# time parsing each of Eigen, CLI11, nlohmann/json, yaml-cpp, Ceres and
# GoogleTest (measured with -fsyntax-only, g++ 12): the same headers in about
# 90 units. Each target below parses them once. TRMS_PCH=OFF builds without.
option(TRMS_PCH "Precompile the heavy third-party headers per target" ON)

# trms_precompile(<target> <header>...): the headers are system headers the
# target already includes, so a unit sees nothing it could not see before.
function(trms_precompile target)
  if(TRMS_PCH)
    set(_headers)
    foreach(h IN LISTS ARGN)
      list(APPEND _headers "<${h}>")
    endforeach()
    target_precompile_headers(${target} PRIVATE ${_headers})
  endif()
endfunction()

# Unity builds. Even with the headers precompiled, a unit spends most of its
# time instantiating the same templates (GoogleTest's and GoogleMock's,
# nlohmann/json's parser, Eigen's expressions) as its neighbours: -ftime-report
# puts 63 % of a CARE test unit in template instantiation. Compiled together,
# the 13 CLI test files took 33 s in two units instead of 86 s in thirteen
# (g++ 12, -O3). trms_unity(<target> <batch>) compiles the target's sources in
# groups of <batch>; a unit listed after SKIP keeps a unit of its own (the
# heavy explicit instantiations, split for memory). Every test file's helpers
# sit in a namespace named after the file, so that they do not collide.
# TRMS_UNITY=OFF builds every file on its own.
option(TRMS_UNITY "Compile each target's sources in a few unity units" ON)

function(trms_unity target batch)
  if(TRMS_UNITY)
    cmake_parse_arguments(_u "" "" "SKIP" ${ARGN})
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${batch})
    if(_u_SKIP)
      set_source_files_properties(${_u_SKIP} TARGET_DIRECTORY ${target}
        PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
    endif()
  endif()
endfunction()
