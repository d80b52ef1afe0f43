#!/usr/bin/env bash
# The run command: install what is missing, build, bring the simulated stage up (lockstep pacing, recording)
# and run the paper's experiment suite through the trajectory action; the report's tables go to stdout,
# the bag, report and plots to results/. Exits 0 when every experiment succeeded and the recording is whole.
# Extra arguments go to the suite, e.g. `bash src/scripts/run.sh --round-trips 5`.
# `--learning` / `--learning-only` add the ILC rows, `--hysteresis` the open-loop loop width (experiments.yaml).
# Environment: XYSTAGE_RESULTS (default <repo>/results), XYSTAGE_ROS_PORT (ROS master port, default 11311),
# XYSTAGE_CONFIG_DIR (the stack's YAML folder, stage.launch config_dir; default the package's config/: e.g. a
# copy whose controller.yaml names a hysteresis file, for the compensated loop width).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_dependencies
build_workspace
source_workspace

results="${XYSTAGE_RESULTS:-${XYSTAGE_ROOT}/results}"
port="${XYSTAGE_ROS_PORT:-11311}"
mkdir -p "${results}"
results="$(cd "${results}" && pwd)"
bag="${results}/suite.bag"
rm -f "${bag}" "${bag}.active"
export ROS_MASTER_URI="http://localhost:${port}"

log "starting the stack (lockstep, recording to ${bag}); its log: ${results}/launch.log"
config_arg=()
[ -n "${XYSTAGE_CONFIG_DIR:-}" ] && config_arg=(config_dir:="$(cd "${XYSTAGE_CONFIG_DIR}" && pwd)")
roslaunch -p "${port}" xystage_bringup stage.launch pacing:=lockstep record:=true bag:="${bag}" "${config_arg[@]}" \
  > "${results}/launch.log" 2>&1 &
launch_pid=$!

stop_stack() {
  if kill -0 "${launch_pid}" 2>/dev/null; then
    log "shutting the stack down"
    kill -INT "${launch_pid}" 2>/dev/null || true
    for _ in $(seq 1 60); do kill -0 "${launch_pid}" 2>/dev/null || break; sleep 0.5; done
    kill -TERM "${launch_pid}" 2>/dev/null || true
  fi
  wait "${launch_pid}" 2>/dev/null || true
}
trap stop_stack EXIT

# the suite waits for the action server itself; here only for the master, and stop early if the launch died
for _ in $(seq 1 120); do
  rosnode list > /dev/null 2>&1 && break
  kill -0 "${launch_pid}" 2>/dev/null || { log "the stack did not start:"; tail -n 30 "${results}/launch.log" >&2; exit 1; }
  sleep 0.5
done

status=0
rosrun xystage_bringup experiment_suite --output "${results}" --bag "${bag}" "$@" || status=$?
if [ "${status}" -ne 0 ]; then
  log "experiment suite failed (status ${status}); last lines of ${results}/launch.log:"
  tail -n 30 "${results}/launch.log" >&2 || true
fi
exit "${status}"
