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
# stat_of FILE LINE KEY: a counter of the bridge's last "qf-bridge: LINE ..."
# statistics line (the one it prints at exit; drain's SIGUSR1 lines come before)
stat_of() { grep "qf-bridge: $2 " "$1" | sed -n "s/.* $3=\([0-9]*\).*/\1/p" | tail -n 1; }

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

# drain PID ERRLOG WHAT: once the source of a bridge has finished, wait (at
# most 15 s) until the bridge PID has taken in everything: its frames_in
# (statistics on SIGUSR1, in ERRLOG) the same over 1 s of polls. Not a fixed
# sleep: a loaded host delays the last frames by more than any fixed pause.
# 1 after saying "GUEST-TIMEOUT WHAT" if input kept arriving or the bridge died.
drain() {
    last=""
    steady=0
    n=75
    while [ "$n" -gt 0 ]; do
        kill -USR1 "$1" 2>/dev/null || { echo "GUEST-TIMEOUT $3: the bridge is gone"; return 1; }
        sleep 0.2
        now=$(stat_of "$2" stats frames_in)
        if [ -n "$now" ] && [ "$now" = "$last" ]; then
            steady=$((steady + 1))
            [ "$steady" -ge 5 ] && return 0
        else
            steady=0
            last=$now
        fi
        n=$((n - 1))
    done
    echo "GUEST-TIMEOUT $3: input still arriving after 15 s"
    return 1
}

# settle FILE WHAT: wait (at most 15 s) until FILE stops growing (1 s unchanged),
# for a recorder (candump) that writes what it receives asynchronously
settle() {
    last=""
    steady=0
    n=75
    while [ "$n" -gt 0 ]; do
        sleep 0.2
        now=$(wc -c <"$1" 2>/dev/null)
        if [ -n "$now" ] && [ "$now" = "$last" ]; then
            steady=$((steady + 1))
            [ "$steady" -ge 5 ] && return 0
        else
            steady=0
            last=$now
        fi
        n=$((n - 1))
    done
    echo "GUEST-TIMEOUT $2: still growing after 15 s"
    return 1
}

# show FILE...: each file's content under a header, for a failed case
show() {
    for f in "$@"; do
        echo "--- $f"
        cat "$f" 2>/dev/null
    done
}
