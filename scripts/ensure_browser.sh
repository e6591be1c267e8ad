#!/bin/sh
# Set-up step of `make test`: the report test renders report.html in headless Chromium
# (Debian's chromium package). Installs it when it is missing and we are root; otherwise
# says in one line what to run (the browser test is then skipped with that reason).
#   LINMOTOR_CHROMIUM      the executable looked up on PATH (default: chromium)
#   LINMOTOR_DRY_RUN=1     print the commands instead of running them
#   LINMOTOR_NOT_ROOT=1    behave as a user without root
set -eu
exe="${LINMOTOR_CHROMIUM:-chromium}"
if command -v "$exe" >/dev/null 2>&1; then
    exit 0
fi
run() {
    if [ "${LINMOTOR_DRY_RUN:-0}" = 1 ]; then echo "would run: $*"; else "$@"; fi
}
if [ "$(id -u)" = 0 ] && [ "${LINMOTOR_NOT_ROOT:-0}" != 1 ]; then
    echo "installing headless Chromium for the report test (apt-get install -y chromium)"
    run apt-get update -qq
    run env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium
else
    echo "note: the report test needs Chromium: run 'sudo apt-get install -y chromium' (it is skipped until then)"
fi
