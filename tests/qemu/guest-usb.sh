# SPDX-License-Identifier: MIT
# Guest side of the USB tests (run by /init, busybox sh): a FunctionFS
# gadget on dummy_hcd, its device side played by qf-tracker-sim, the host
# side qf-bridge through libusb and the guest's usbcore. Every case prints
# "CASE name PASS|FAIL detail"; the exit status is the failure count. Every
# wait is bounded (/lib.sh); a failed case prints the simulator's and the
# bridge's stderr.
. /lib.sh
CAP=/data/synth_short.pss
FILTER="--filter oneeuro"
VID=1d6b
PID=0104
G=/sys/kernel/config/usb_gadget/qf
FFS=/dev/ffs-qf
SIM_SECS=20 # one simulator run (362 frames a device at 400 frames/s: about 2 s)

# A bridge that cannot open usb: at all (built without libusb) refuses the
# link at once (exit 2, one line): stop here with that line instead of
# running every case into it. One with libusb says the device is not there
# yet and retries.
probe_done() { ! running $P || grep -q 'input' /tmp/probe.err; }
qf-bridge --in usb:$VID:$PID --out stdout --device 0 >/dev/null 2>/tmp/probe.err </dev/null &
P=$!
wait_for 5 "qf-bridge to open or refuse a usb: link" probe_done
if running $P; then
    stop_pid $P "the qf-bridge usb: probe"
    pass usb_support "qf-bridge takes usb: links: $(head -n 1 /tmp/probe.err)"
else
    wait $P
    fail usb_support "qf-bridge exited $? on a usb: link: $(cat /tmp/probe.err)"
    exit $fails
fi

mount -t configfs none /sys/kernel/config
mkdir -p $G/strings/0x409 $G/configs/c.1/strings/0x409 $G/functions/ffs.qf
echo 0x$VID >$G/idVendor
echo 0x$PID >$G/idProduct
echo qfilter >$G/strings/0x409/manufacturer
echo "tracker simulator" >$G/strings/0x409/product
echo 0001 >$G/strings/0x409/serialnumber
echo "pose stream" >$G/configs/c.1/strings/0x409/configuration
ln -s $G/functions/ffs.qf $G/configs/c.1/
mkdir -p $FFS
mount -t functionfs qf $FFS
UDC=$(ls /sys/class/udc | head -n 1)
if [ -n "$UDC" ]; then pass gadget_setup "UDC $UDC"; else
    fail gadget_setup "no UDC"
    exit 1
fi

qf-replay $FILTER --device 0 $CAP >/tmp/ref0.csv
qf-replay $FILTER --device 1 $CAP >/tmp/ref1.csv

bind_udc() { echo $UDC >$G/UDC 2>/dev/null; }
# run TAG DEVICE SIM-OPTIONS...: device side, bind the UDC, host side; the
# bridge prints device DEVICE. Fails the case TAG_run (and returns 1) if the
# endpoints never appear, the simulator does not finish in SIM_SECS or fails,
# or the bridge does not stop on SIGTERM.
run() {
    tag=$1
    dev=$2
    shift 2
    echo "" >$G/UDC 2>/dev/null
    qf-tracker-sim --out usbgadget:$FFS --rate 400 "$@" ${RUNCAP:-$CAP} 2>/tmp/$tag.sim &
    S=$!
    if ! wait_for 5 "FunctionFS endpoints of the simulator ($tag)" test -e $FFS/ep1; then
        kill -KILL $S 2>/dev/null
        fail "${tag}_run" "no $FFS/ep1"
        show /tmp/$tag.sim
        return 1
    fi
    # the endpoints appear when the descriptors are written, the function is
    # ready once the strings are too: binding in between fails (ENODEV), so
    # retry the bind for a bounded time
    if ! wait_for 5 "the UDC to bind the gadget ($tag)" bind_udc; then
        kill -KILL $S 2>/dev/null
        fail "${tag}_run" "the UDC did not bind"
        show /tmp/$tag.sim
        return 1
    fi
    qf-bridge --in usb:$VID:$PID --out stdout --device $dev --retry-max-ms 100 $FILTER \
        >/tmp/$tag.csv 2>/tmp/$tag.err &
    B=$!
    wait_pid $S $SIM_SECS "the simulator ($tag)"
    src=$?
    drain $B /tmp/$tag.err "qf-bridge ($tag) taking the last transfers"
    drc=$?
    stop_pid $B "qf-bridge ($tag)"
    brc=$?
    if [ $src != 0 ] || [ $brc != 0 ] || [ $drc != 0 ]; then
        fail "${tag}_run" "simulator rc $src, bridge rc $brc, drain rc $drc"
        show /tmp/$tag.sim /tmp/$tag.err
        return 1
    fi
}
# rows FILE: data rows of a CSV (its header not counted; 0 if absent)
rows() { [ -s "$1" ] && echo $(($(wc -l <"$1") - 1)) || echo 0; }
same() {
    if [ "$(rows "$2")" -gt 0 ] && cmp -s /tmp/$1.csv "$2"; then
        pass "$1" "$(rows "$2") rows equal qf-replay; $3"
    else
        fail "$1" "differs from qf-replay ($(rows /tmp/$1.csv) vs $(rows "$2") rows)"
        show /tmp/$1.err /tmp/$1.sim
    fi
}

# 1. lossless run: every frame of both devices through libusb bulk IN
run lossless 0
frames=$(stat_of /tmp/lossless.err stats frames_in)
same lossless /tmp/ref0.csv "frames_in=$frames, transfers=$(stat_of /tmp/lossless.err usb transfers)"
[ "$frames" = 724 ] && pass lossless_all_frames "724 frames of 2 devices" ||
    fail lossless_all_frames "frames_in=$frames"

# 2. unplug and re-plug mid-stream (the gadget's UDC written empty, then
# back): the bridge sees the device go, reopens it when it returns, and
# nothing is lost, so the output still equals qf-replay
run unplug 1 --unplug-at 150 --unplug-ms 700 --udc $G/UDC
rec=$(stat_of /tmp/unplug.err stats in_reconnects)
same unplug /tmp/ref1.csv "in_reconnects=$rec"
if [ "${rec:-0}" -ge 1 ] && grep -q 'input down' /tmp/unplug.err && grep -q 'unplugs=1' /tmp/unplug.sim; then
    pass unplug_recovered "the bridge saw the device go and reconnected $rec time(s) without a restart"
else
    fail unplug_recovered "in_reconnects=$rec"
    cat /tmp/unplug.err /tmp/unplug.sim
fi

# 3. transfers that are an exact multiple of the packet size: 256 frames of
# 50 bytes = 12800 bytes = 25 x 512 (high speed) per transfer, 2 transfers.
# The device side pads each with one 0x00 (port/wire/usb.h), so the host's
# 2048-byte reads complete and nothing is held back
head -n 256 $CAP >/tmp/cap256.pss
qf-replay $FILTER --device 0 /tmp/cap256.pss >/tmp/ref256.csv
RUNCAP=/tmp/cap256.pss run batched 0 --usb-batch 256
same batched /tmp/ref256.csv "$(grep -o 'usb_padded=[0-9]*' /tmp/batched.sim)"
padded_all=$(cmp -s /tmp/batched.csv /tmp/ref256.csv && echo yes)
# negative control: without the padding the last transfer ends on a packet
# boundary and the host's read waits for a ZLP that never comes, so the last
# frames do not arrive (this is why the padding exists). It counts only when
# the padded run of the same data delivered every row (above) and this one
# delivered some rows: a dead link delivers none and proves nothing.
RUNCAP=/tmp/cap256.pss run nopad 0 --usb-batch 256 --usb-no-pad
got=$(rows /tmp/nopad.csv)
want=$(rows /tmp/ref256.csv)
if [ "$padded_all" != yes ]; then
    fail zlp_needed "precondition: the padded run of the same data did not deliver all $want rows"
elif [ "$got" -gt 0 ] && [ "$got" -lt "$want" ]; then
    pass zlp_needed "unpadded: only $got of $want rows arrived (the last 12800-byte transfer never completed at the host); padded: all $want"
else
    fail zlp_needed "unpadded run delivered $got of $want rows (want some but not all)"
    show /tmp/nopad.err /tmp/nopad.sim
fi
RUNCAP=

exit $fails
