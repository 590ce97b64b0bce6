# SPDX-License-Identifier: MIT
# Guest side of the SocketCAN tests (run by /init, busybox sh). Every case
# prints "CASE name PASS|FAIL detail"; the exit status is the failure count.
# The reference is always qf-replay on the same capture with the same
# settings, run here with the same binary build. Every wait is bounded
# (/lib.sh): a simulator or canplayer run gets SIM_SECS, a bridge 5 s to
# come up and 5 s to stop.
. /lib.sh
CAP=/data/synth_short.pss
FILTER="--filter oneeuro"
RATE=400    # records per second sent by the simulator
SIM_SECS=20 # one simulator run: 724 records at 400/s, about 2 s
# candump's socket buffer: the default (~200 KiB) overflows when the guest is
# starved of CPU (a loaded host under TCG) and the recorded log then misses
# frames; 4 MiB holds a whole run (724 poses x 7 frames)
CANDUMP_RCVBUF=4194304

ip link add dev vcan0 type vcan && ip link set vcan0 mtu 72 && ip link set vcan0 up || {
    echo "CASE vcan_setup FAIL"
    exit 1
}
pass vcan_setup "mtu $(cat /sys/class/net/vcan0/mtu)"

qf-replay $FILTER --device 0 $CAP >/tmp/ref0.csv
qf-replay $FILTER --device 1 $CAP >/tmp/ref1.csv
qf-replay --filter none --device 0 $CAP >/tmp/refnone0.csv

# wait_up ERRFILE: until the bridge says its input is up (at most 5 s; a
# bridge that is not up fails the case "bridge_up" and shows its stderr)
wait_up() {
    wait_for 5 "qf-bridge input up ($1)" grep -q 'input up' "$1" || {
        fail bridge_up "$1"
        show "$1"
    }
}
# sim ARGS...: the tracker simulator in the foreground, at most SIM_SECS
sim() {
    timeout $SIM_SECS qf-tracker-sim "$@" || {
        echo "GUEST-TIMEOUT or failure: qf-tracker-sim $* (rc $?)"
        fail sim_run "qf-tracker-sim $*"
    }
}

# start_bridges TAG SETTINGS...: one bridge per device on vcan0 (CAN is a
# broadcast bus: both see every frame), output CSV of that device
start_bridges() {
    tag=$1
    shift
    qf-bridge --in can:vcan0 --out stdout --device 0 "$@" >/tmp/$tag.0.csv 2>/tmp/$tag.0.err &
    B0=$!
    qf-bridge --in can:vcan0 --out stdout --device 1 "$@" >/tmp/$tag.1.csv 2>/tmp/$tag.1.err &
    B1=$!
    wait_up /tmp/$tag.0.err
    wait_up /tmp/$tag.1.err
}
stop_bridges() {
    drain $B0 /tmp/$tag.0.err "qf-bridge device 0 ($tag) taking the last frames" ||
        fail "${tag}_drain" "device 0"
    drain $B1 /tmp/$tag.1.err "qf-bridge device 1 ($tag) taking the last frames" ||
        fail "${tag}_drain" "device 1"
    stop_pid $B0 "qf-bridge device 0"
    stop_pid $B1 "qf-bridge device 1"
}
# same TAG DEV REF: the bridge output of device DEV equals REF
# (REF must hold rows: two empty outputs are not a pass)
same() {
    if [ "$(wc -l <"$3")" -gt 1 ] && cmp -s /tmp/$1.$2.csv "$3"; then
        pass "$1_dev$2" "$(($(wc -l <"$3") - 1)) rows equal qf-replay"
    else
        fail "$1_dev$2" "differs from qf-replay ($(wc -l </tmp/$1.$2.csv) vs $(wc -l <"$3") lines)"
        show /tmp/$1.$2.err /tmp/$1.sim
    fi
}

# 1. classic CAN, two devices, fragments interleaved; candump -L records it
candump -L -r $CANDUMP_RCVBUF vcan0 >/tmp/classic.log &
CD=$!
start_bridges classic $FILTER
sim --out can:vcan0 --interleave --rate $RATE $CAP 2>/tmp/classic.sim
stop_bridges
settle /tmp/classic.log "candump recording the last frames (classic)" || fail classic_settle ""
stop_pid $CD candump
same classic 0 /tmp/ref0.csv
same classic 1 /tmp/ref1.csv

# 2. CAN FD, one 48-byte frame per pose (the bridge input takes both kinds)
candump -L -r $CANDUMP_RCVBUF vcan0 >/tmp/fd.log &
CD=$!
start_bridges fd $FILTER
sim --out can:vcan0,fd --rate $RATE $CAP 2>/tmp/fd.sim
stop_bridges
settle /tmp/fd.log "candump recording the last frames (fd)" || fail fd_settle ""
stop_pid $CD candump
same fd 0 /tmp/ref0.csv
same fd 1 /tmp/ref1.csv
# (the classic log must hold frames, or "no FD frame in it" proves nothing)
if grep -q '##' /tmp/fd.log && grep -q '#' /tmp/classic.log && ! grep -q '##' /tmp/classic.log; then
    pass fd_on_the_bus "candump shows FD frames (##) only in the FD run"
else
    fail fd_on_the_bus "FD frames not where expected"
fi

# 3. lossless faults: duplicated and reordered CAN frames, bus errors and
# bus-off error frames on the bus; the output still equals qf-replay
start_bridges faults $FILTER
sim --out can:vcan0 --interleave --rate $RATE --duplicate 0.05 --reorder 0.05 \
    --bus-errors 0.05 --fault-log /tmp/faults.log $CAP 2>/tmp/faults.sim
stop_bridges
same faults 0 /tmp/ref0.csv
same faults 1 /tmp/ref1.csv
sent_err=$(grep -c '^bus_error' /tmp/faults.log)
got_err=$(stat_of /tmp/faults.0.err can error_frames)
dups=$(stat_of /tmp/faults.0.err can duplicates)
busoff=$(stat_of /tmp/faults.0.err can bus_off)
if [ "$sent_err" -gt 0 ] && [ "$got_err" = "$sent_err" ] && [ "${busoff:-0}" -gt 0 ] &&
    [ "${dups:-0}" -gt 0 ]; then
    pass faults_counted "error frames sent $sent_err counted $got_err (bus-off $busoff), duplicate fragments $dups"
else
    fail faults_counted "error frames sent $sent_err counted $got_err bus-off $busoff duplicates $dups"
fi

# 4. lost fragments: a pose missing a fragment is never emitted, every other
# pose is; identity filter, so each row depends on its own frame only
qf-bridge --in can:vcan0 --out stdout --device 0 --filter none >/tmp/lost.0.csv 2>/tmp/lost.0.err &
B0=$!
wait_up /tmp/lost.0.err
sim --out can:vcan0 --interleave --rate $RATE --drop-fragments 0.03 --seed 7 \
    --fault-log /tmp/lost.log $CAP 2>/tmp/lost.sim
drain $B0 /tmp/lost.0.err "qf-bridge (lost fragments) taking the last frames" || fail lost_drain ""
stop_pid $B0 qf-bridge
lost0=$(grep '^lost 0 ' /tmp/lost.log | uniq | wc -l)
want=$(($(wc -l </tmp/refnone0.csv) - lost0))
got=$(wc -l </tmp/lost.0.csv)
foreign_rows=$(grep -v -x -F -f /tmp/refnone0.csv /tmp/lost.0.csv | wc -l)
crc=$(stat_of /tmp/lost.0.err can crc_errors)
mism=$(stat_of /tmp/lost.0.err can mismatches)
if [ "$lost0" -gt 0 ] && [ "$got" = "$want" ] && [ "$foreign_rows" = 0 ] && [ "$crc" = 0 ] &&
    [ "$mism" = 0 ]; then
    pass lost_fragments "$lost0 poses of device 0 lost a fragment; the other $((want - 1)) rows equal qf-replay's"
else
    fail lost_fragments "lost $lost0, lines $got want $want, rows not in replay $foreign_rows, crc $crc mismatches $mism"
    grep 'qf-bridge: ' /tmp/lost.0.err
fi

# 5. a candump -L log is a capture for qf-replay
for tag in classic fd; do
    for d in 0 1; do
        qf-replay $FILTER --device $d /tmp/$tag.log >/tmp/candump_$tag.$d.csv 2>/tmp/candump_$tag.err
        if cmp -s /tmp/candump_$tag.$d.csv /tmp/ref$d.csv; then
            pass "candump_${tag}_dev$d" "qf-replay of the candump -L log equals qf-replay of the capture"
        else
            fail "candump_${tag}_dev$d" "$(wc -l </tmp/candump_$tag.$d.csv) vs $(wc -l </tmp/ref$d.csv) lines, $(wc -l </tmp/$tag.log) frames logged; $(head -c 200 /tmp/candump_$tag.err)"
        fi
    done
done

# 6. canplayer replays the log onto the bus, the bridge filters it
start_bridges player $FILTER
timeout $SIM_SECS canplayer -I /tmp/classic.log || fail canplayer_run "rc $?"
stop_bridges
same player 0 /tmp/ref0.csv
same player 1 /tmp/ref1.csv

# 7. the interface goes down and up mid-stream: the bridge survives it
qf-bridge --in can:vcan0 --out stdout --device 0 --filter none >/tmp/down.0.csv 2>/tmp/down.0.err &
B0=$!
wait_up /tmp/down.0.err
timeout $SIM_SECS qf-tracker-sim --out can:vcan0 --rate 200 $CAP 2>/tmp/down.sim &
S=$!
sleep 0.6
ip link set vcan0 down
sleep 0.3
ip link set vcan0 up
wait_pid $S $SIM_SECS "the simulator (iface down/up)" || fail sim_run "iface down/up"
drain $B0 /tmp/down.0.err "qf-bridge (iface down/up) taking the last frames" || fail down_drain ""
stop_pid $B0 qf-bridge
# frames sent while the interface is down are lost (the guard may reject
# the first one after the gap); the stream carries on to the capture's end
rows=$(wc -l </tmp/down.0.csv)
lost=$(stat_of /tmp/down.0.err stats lost)
if [ "$rows" -gt 100 ] && [ "${lost:-0}" -gt 0 ] &&
    [ "$(tail -n 1 /tmp/down.0.csv)" = "$(tail -n 1 /tmp/refnone0.csv)" ]; then
    pass iface_down_up "$((rows - 1)) rows, $lost poses lost while down, last row equals qf-replay's; $(grep -o 'net_down=[0-9]*' /tmp/down.0.err)"
else
    fail iface_down_up "rows $rows lost $lost"
    cat /tmp/down.0.err /tmp/down.sim
fi

# 8. the bridge's CAN output: filtered frames onto a second bus (CAN FD),
# recorded by candump -L and read back by the C capture reader (qfc-dump):
# every device's filtered quaternions and times are qf-replay's
ip link add dev vcan1 type vcan && ip link set vcan1 mtu 72 && ip link set vcan1 up
candump -L -r $CANDUMP_RCVBUF vcan1 >/tmp/out.log &
CD=$!
qf-bridge --in can:vcan0 --out can:vcan1,fd $FILTER 2>/tmp/bout.err &
B0=$!
wait_up /tmp/bout.err
sim --out can:vcan0 --interleave --rate $RATE $CAP 2>/tmp/bout.sim
drain $B0 /tmp/bout.err "qf-bridge (CAN output) taking the last frames" || fail bout_drain ""
stop_pid $B0 qf-bridge
settle /tmp/out.log "candump recording the bridge's last frames" || fail bout_settle ""
stop_pid $CD candump
qfc-dump --format candump /tmp/out.log >/tmp/out.dump
for d in 0 1; do
    awk -F, -v d=$d 'NR > 1 && $2 == d { print $1 "," $3 "," $4 "," $5 "," $6 }' /tmp/out.dump >/tmp/out.$d
    awk -F, 'NR > 1 { t = $1; sub(/\./, "", t); sub(/^0+/, "", t); print t "," $2 "," $3 "," $4 "," $5 }' \
        /tmp/ref$d.csv >/tmp/want.$d
    if [ -s /tmp/want.$d ] && cmp -s /tmp/out.$d /tmp/want.$d; then
        pass "bridge_out_can_fd_dev$d" "$(wc -l </tmp/out.$d) filtered poses on vcan1 equal qf-replay's"
    else
        fail "bridge_out_can_fd_dev$d" "$(wc -l </tmp/out.$d) vs $(wc -l </tmp/want.$d) rows"
        head -n 3 /tmp/out.$d /tmp/want.$d
        cat /tmp/bout.err
    fi
done

exit $fails
