# SPDX-License-Identifier: MIT
# Shared by the guest suites (busybox sh, sourced as /lib.sh): case results,
# the bridge's statistics, and waits that are always bounded. A wait that runs
# out says what it waited for, kills what it waited on and fails the case
# that needed it; nothing in a guest waits without a limit.
fails=0
pass() { echo "CASE $1 PASS $2"; }
fail() {
    echo "CASE $1 FAIL $2"
    fails=$((fails + 1))
}
# stat_of FILE LINE KEY: a counter of the bridge's "qf-bridge: LINE ..." statistics line
stat_of() { grep "qf-bridge: $2 " "$1" | sed -n "s/.* $3=\([0-9]*\).*/\1/p" | head -n 1; }

# running PID: the process exists and is not a zombie
running() {
    s=$(sed 's/.*) //' "/proc/$1/stat" 2>/dev/null | cut -c1)
    [ -n "$s" ] && [ "$s" != Z ]
}

# wait_pid PID SECONDS WHAT: wait for a background process at most SECONDS;
# its exit status, or 124 after saying "GUEST-TIMEOUT WHAT" and killing it
wait_pid() {
    n=$(($2 * 20))
    while running "$1"; do
        if [ "$n" -le 0 ]; then
            echo "GUEST-TIMEOUT $3: still running after $2 s, killed"
            kill -KILL "$1" 2>/dev/null
            wait "$1" 2>/dev/null
            return 124
        fi
        n=$((n - 1))
        sleep 0.05
    done
    wait "$1"
}

# stop_pid PID WHAT: SIGTERM, then at most 5 s for it to exit
stop_pid() {
    kill -TERM "$1" 2>/dev/null
    wait_pid "$1" 5 "$2 to exit after SIGTERM"
}

# wait_for SECONDS WHAT TEST...: poll TEST (a command) every 50 ms until it
# holds; 1 after saying "GUEST-TIMEOUT WHAT" if it did not within SECONDS
wait_for() {
    secs=$1
    what=$2
    n=$((secs * 20))
    shift 2
    until "$@"; do
        if [ "$n" -le 0 ]; then
            echo "GUEST-TIMEOUT $what: not within $secs s"
            return 1
        fi
        n=$((n - 1))
        sleep 0.05
    done
}

# show FILE...: each file's content under a header, for a failed case
show() {
    for f in "$@"; do
        echo "--- $f"
        cat "$f" 2>/dev/null
    done
}
