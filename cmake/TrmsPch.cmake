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
