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

# steady WHAT CMD...: run CMD (it prints one value) every 0.2 s until the
# value is the same over 1 s; 1 after saying "GUEST-TIMEOUT WHAT" if it is
# not within 15 s or CMD fails
steady() {
    what=$1
    shift
    last=""
    same=0
    n=75
    while [ "$n" -gt 0 ]; do
        sleep 0.2
        now=$("$@") || { echo "GUEST-TIMEOUT $what: $1 failed"; return 1; }
        if [ -n "$now" ] && [ "$now" = "$last" ]; then
            same=$((same + 1))
            [ "$same" -ge 5 ] && return 0
        else
            same=0
            last=$now
        fi
        n=$((n - 1))
    done
    echo "GUEST-TIMEOUT $what: still changing after 15 s"
    return 1
}

# frames_now PID ERRLOG: ask the bridge PID for its statistics (SIGUSR1) and
# print the frames_in it reported last
frames_now() {
    kill -USR1 "$1" 2>/dev/null || return 1
    sleep 0.05
    stat_of "$2" stats frames_in
}

# drain PID ERRLOG WHAT: once the source of a bridge has finished, wait until
# the bridge has taken in everything: its frames_in steady over 1 s (at most
# 15 s). Not a fixed sleep: a loaded host delays the last frames by more than
# any fixed pause.
drain() { steady "$3" frames_now "$1" "$2"; }

# settle FILE WHAT: wait until FILE stops growing (1 s unchanged, at most
# 15 s), for a recorder (candump) that writes what it receives asynchronously
settle() { steady "$2" wc -c "$1"; }

# show FILE...: each file's content under a header, for a failed case
show() {
    for f in "$@"; do
        echo "--- $f"
        cat "$f" 2>/dev/null
    done
}
