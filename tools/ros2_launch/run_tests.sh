#!/usr/bin/env bash
# Run the launch tests (launch_testing through the real launch machinery) in the environment
# tools/ros2_launch/setup.sh built. Each test file is one bring-up of the launch file.
#
# Usage: tools/ros2_launch/run_tests.sh VENV_DIR WORKSPACE_DIR TEST_FILE...
# A private ROS_DOMAIN_ID and localhost discovery; every process a test started is gone when
# this script ends (also on failure or Ctrl-C): what is left is killed and reported.
set -euo pipefail
V=$(realpath "${1:?usage: run_tests.sh VENV_DIR WORKSPACE_DIR TEST_FILE...}")
W=$(realpath "${2:?usage: run_tests.sh VENV_DIR WORKSPACE_DIR TEST_FILE...}")
shift 2
export PATH="$V/bin:$PATH" AMENT_PREFIX_PATH="$V"
set +u; . "$W/install/setup.sh"; set -u      # colcon's setup.sh reads unset variables
# the domain: ZCBF_LAUNCH_DOMAIN_ID, else one free of Fast DDS leftovers, below the ephemeral
# ports and locked (fd 9, held while this script and its children live) against other runs:
# the rules of test/domains.py, which lists the candidates
if [ -n "${ZCBF_LAUNCH_DOMAIN_ID:-}" ]; then
  ROS_DOMAIN_ID=$ZCBF_LAUNCH_DOMAIN_ID
else
  ROS_DOMAIN_ID=
  for d in $("$V/bin/python" "$(dirname "$0")/../../test/domains.py"); do
    exec 9>"/dev/shm/zcbf_assist_domain_$d.lock"
    if flock -n 9; then ROS_DOMAIN_ID=$d; break; fi
    exec 9>&-
  done
  [ -n "$ROS_DOMAIN_ID" ] || { echo "no free DDS domain in 1-101 (see test/domains.py)" >&2; exit 1; }
fi
export ROS_DOMAIN_ID
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST PYTHONUNBUFFERED=1
export ZCBF_LAUNCH_TEST_RUN="$$-$(date +%s%N)"   # marks every process this run starts
leftovers() {
  "$V/bin/python" - "$ZCBF_LAUNCH_TEST_RUN" <<'PY'
import os, signal, sys
mark = f'ZCBF_LAUNCH_TEST_RUN={sys.argv[1]}'.encode()
me = {os.getpid(), os.getppid()}
for pid in filter(str.isdigit, os.listdir('/proc')):
    try:
        with open(f'/proc/{pid}/environ', 'rb') as f:
            marked = mark in f.read().split(b'\0')
        if marked and int(pid) not in me:
            cmd = open(f'/proc/{pid}/cmdline', 'rb').read().replace(b'\0', b' ').decode()[:120]
            print(f'left running, killed: {pid} {cmd}')
            os.kill(int(pid), signal.SIGKILL)
    except (OSError, ValueError):
        pass
PY
}
# at the end, what the run's participants left in /dev/shm (only in a domain this script claimed)
remove_shm() {
  [ -n "${ZCBF_LAUNCH_DOMAIN_ID:-}" ] \
    || "$V/bin/python" "$(dirname "$0")/../../test/domains.py" --remove-leftovers "$ROS_DOMAIN_ID"
}
trap 'leftovers; remove_shm' EXIT
status=0
for test in "$@"; do
  echo "== launch_test $test (ROS_DOMAIN_ID=$ROS_DOMAIN_ID)"
  # SIGINT must reach launch and its nodes even when this script runs in the background of a
  # non-interactive shell (which starts it with SIGINT ignored): reset it before exec
  python3 -c 'import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); os.execvp(sys.argv[1], sys.argv[1:])' \
    launch_test "$test" || status=1
  left=$(leftovers)
  [ -z "$left" ] || { echo "$left"; status=1; }
done
exit $status
