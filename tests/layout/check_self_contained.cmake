cmake_minimum_required(VERSION 3.16)
# Fails if any tracked file of the repository names the folder outside it that
# the project was once developed next to (the string is assembled below so that
# this script does not match itself). Tracked files: `git ls-files` when the
# source tree is a git checkout (or worktree), else every file under it except
# build folders.
# Usage: cmake -DSOURCE_DIR=<repo> -P check_self_contained.cmake
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "SOURCE_DIR not set")
endif()
set(_needle "../")
string(APPEND _needle "shared")

set(_files "")
find_package(Git QUIET)
if(EXISTS "${SOURCE_DIR}/.git" AND GIT_EXECUTABLE)
  execute_process(COMMAND "${GIT_EXECUTABLE}" -C "${SOURCE_DIR}" ls-files
    OUTPUT_VARIABLE _out RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "git ls-files failed in ${SOURCE_DIR}")
  endif()
  # One name a line -> CMake list (no tracked name contains ';').
  string(REPLACE "\n" ";" _files "${_out}")
  set(_how "git ls-files")
else()
  file(GLOB_RECURSE _abs LIST_DIRECTORIES false RELATIVE "${SOURCE_DIR}" "${SOURCE_DIR}/*")
  foreach(_f IN LISTS _abs)
    if(NOT _f MATCHES "^(build[^/]*|\\.git)/")
      list(APPEND _files "${_f}")
    endif()
  endforeach()
  set(_how "a walk of the source tree")
endif()

list(LENGTH _files _n)
if(_n LESS 50)
  message(FATAL_ERROR "only ${_n} files found by ${_how} in ${SOURCE_DIR}: wrong folder?")
endif()
set(_bad "")
foreach(_f IN LISTS _files)
  if(_f STREQUAL "" OR NOT EXISTS "${SOURCE_DIR}/${_f}" OR IS_DIRECTORY "${SOURCE_DIR}/${_f}")
    continue()
  endif()
  file(STRINGS "${SOURCE_DIR}/${_f}" _hits REGEX "\\.\\./shared")
  if(_hits)
    list(APPEND _bad "${_f}")
  endif()
endforeach()
if(_bad)
  string(REPLACE ";" "\n  " _list "${_bad}")
  message(FATAL_ERROR "files that name ${_needle} (the repository must stand alone):\n  ${_list}")
endif()
message(STATUS "${_n} files (${_how}): none names ${_needle}")
