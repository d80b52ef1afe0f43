# Shared by run.sh, test.sh and build.sh: where things are, and the idempotent install and build steps.
# Source it; do not run it.
set -euo pipefail

XYSTAGE_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
XYSTAGE_BUILD="${XYSTAGE_ROOT}/build"
XYSTAGE_DEVEL="${XYSTAGE_ROOT}/devel"
# Debian's own interpreter has catkin_pkg and rospkg; a pyenv python3 earlier on PATH does not.
export PATH="/usr/bin:/bin:${PATH}"
export PYTHONNOUSERSITE=1

log() { printf '[xystage] %s\n' "$*" >&2; }

# Install the Debian packages of debian-packages.txt that are not installed yet (nothing when all are).
install_dependencies() {
  local wanted missing=()
  wanted=$(grep -v '^\s*#' "${XYSTAGE_ROOT}/src/scripts/debian-packages.txt" | grep -v '^\s*$')
  for pkg in ${wanted}; do
    dpkg-query -W -f='${Status}' "${pkg}" 2>/dev/null | grep -q 'install ok installed' || missing+=("${pkg}")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    log "all $(echo "${wanted}" | wc -l) Debian packages already installed"
    return 0
  fi
  log "installing ${#missing[@]} Debian packages: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  ${sudo} apt-get update -qq
  # With recommends: that is how the tests were verified (Debian ROS python modules such as
  # python3-tf2-ros come in as recommends of the -dev packages).
  DEBIAN_FRONTEND=noninteractive ${sudo} apt-get install -y -q "${missing[@]}"
}

# Configure (first time) and build the catkin workspace whose source space is the repository root.
# Extra arguments are passed to catkin_make (e.g. a target such as 'tests').
build_workspace() {
  cd "${XYSTAGE_ROOT}"
  # catkin writes the test environment (env_cached.sh) at configure time and puts only existing folders
  # on its PYTHONPATH: create the devel python folder first, or a fresh clone's rostests cannot import
  # the generated messages.
  mkdir -p "${XYSTAGE_BUILD}" "${XYSTAGE_DEVEL}/lib/python3/dist-packages"
  # The build and devel spaces live inside the source space: keep catkin from searching them.
  touch "${XYSTAGE_BUILD}/CATKIN_IGNORE" "${XYSTAGE_DEVEL}/CATKIN_IGNORE"
  # With ccache installed, compile through it, paths rewritten relative to the tree: a second build of the
  # same sources in another folder (the install-space test's clean clone) reuses these objects.
  if command -v ccache > /dev/null && [ -z "${CMAKE_CXX_COMPILER_LAUNCHER:-}" ]; then
    export CMAKE_C_COMPILER_LAUNCHER=ccache CMAKE_CXX_COMPILER_LAUNCHER=ccache
    export CCACHE_BASEDIR="${CCACHE_BASEDIR:-${XYSTAGE_ROOT}}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
  fi
  local jobs output
  jobs=$(nproc)
  output="${XYSTAGE_BUILD}/catkin_make.log"
  log "building in ${XYSTAGE_BUILD} (${jobs} jobs)"
  if ! run_catkin_make "${jobs}" "$@" 2>&1 | tee "${output}"; then
    # Debian 12's GCC 12 now and then segfaults in its own passes on a file it compiles the next time (seen on
    # ros::Publisher::publish<M>): that is the compiler's fault, not the sources'; one more try, then give up.
    grep -q "internal compiler error" "${output}" || return 1
    log "the compiler crashed (an internal compiler error, above): building once more"
    run_catkin_make "${jobs}" "$@"
  fi
}

run_catkin_make() {
  local jobs="$1"
  shift
  catkin_make --source "${XYSTAGE_ROOT}" --build "${XYSTAGE_BUILD}" \
    -DCATKIN_DEVEL_PREFIX="${XYSTAGE_DEVEL}" \
    -DPYTHON_EXECUTABLE=/usr/bin/python3 \
    -DCMAKE_BUILD_TYPE="${XYSTAGE_BUILD_TYPE:-RelWithDebInfo}" \
    -j"${jobs}" "$@"
}

source_workspace() {
  set +u
  # shellcheck disable=SC1091
  source "${XYSTAGE_DEVEL}/setup.bash"
  set -u
}
