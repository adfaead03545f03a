# Sourced by the build scripts. trms_generator DIR prints the CMake generator
# option for a build directory that does not exist yet: Ninja (scripts/setup.sh
# installs it), which schedules the compiles of every target together where
# make starts a target's units only after its dependencies are built (a clean
# build on 2 cores kept both busy for all but 11 s, against 31 s with make).
# A build directory configured before keeps its generator.
trms_generator() {
  if [ ! -f "$1/CMakeCache.txt" ] && command -v ninja >/dev/null 2>&1; then
    echo "-G Ninja"
  fi
}
