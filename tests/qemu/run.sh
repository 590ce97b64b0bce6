#!/bin/sh
# SPDX-License-Identifier: MIT
# Boot a stock Debian kernel under QEMU (TCG) with a busybox initramfs and
# run one guest test suite: tests/qemu/guest-SUITE.sh. Usage:
#     tests/qemu/run.sh SUITE BUILD_DIR
# The kernel package is fetched with `apt-get download` (the version the
# linux-image-amd64 metapackage names) and cached in BUILD_DIR/qemu/. The
# guest reports through isa-debug-exit: QEMU exits 2*rc+1, so only exit 1
# (rc 0) is a pass; a panic, a hang (timeout) or a missing result fails.
# Test binaries are copied with the shared libraries ldd names. The kernel
# version is printed first, in the guest's first line and in the summary.
set -eu
suite=$1
build=$(cd "$2" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
q=$build/qemu
k=${QF_QEMU_KERNEL_DIR:-$q} # where the kernel package is cached (shared by build dirs)
mkdir -p "$q" "$k"

if ! ls "$k"/kroot/boot/vmlinuz-* >/dev/null 2>&1; then
    resolve() {
        apt-cache depends linux-image-amd64 2>/dev/null |
            sed -n 's/^ *Depends: \(linux-image-[0-9][^ ]*\)$/\1/p' | head -n 1
    }
    pkg=$(resolve)
    if [ -z "$pkg" ]; then # no package lists yet (a fresh image)
        if [ "$(id -u)" = 0 ]; then apt-get update -qq; else sudo apt-get update -qq; fi
        pkg=$(resolve)
    fi
    [ -n "$pkg" ] || { echo "qemu: cannot resolve the kernel package"; exit 1; }
    echo "qemu: fetching $pkg"
    (cd "$k" && rm -f linux-image-*.deb && apt-get download -q "$pkg")
    rm -rf "$k/kroot"
    dpkg-deb -x "$k"/linux-image-*.deb "$k/kroot"
fi
kernel=$(ls "$k"/kroot/boot/vmlinuz-* | head -n 1)
kver=${kernel##*/vmlinuz-} # printed in the summary: a later break may be a kernel update
echo "qemu $suite: kernel $kver (Debian linux-image-amd64)"
moddir=$(ls -d "$k"/kroot/lib/modules/* | head -n 1)

root=$q/root-$suite
rm -rf "$root"
mkdir -p "$root/bin" "$root/lib/modules" "$root/data" "$root/proc" "$root/sys" "$root/dev" "$root/tmp"
cp /bin/busybox "$root/bin/busybox"

copy_bin() {
    cp "$1" "$root/bin/"
    for lib in $(ldd "$1" | grep -o '/[^ ]*'); do
        mkdir -p "$root$(dirname "$lib")"
        cp -L "$lib" "$root$lib"
    done
}
case $suite in
can) modules="net/can/can net/can/can-raw drivers/net/can/dev/can-dev drivers/net/can/vcan"
     bins="$build/qf-bridge $build/qf-tracker-sim $build/qf-replay $build/qfc-dump $(command -v candump)
           $(command -v canplayer)" ;;
usb) modules="drivers/usb/common/usb-common drivers/usb/core/usbcore drivers/usb/gadget/udc/udc-core
              drivers/usb/gadget/udc/dummy_hcd fs/configfs/configfs drivers/usb/gadget/libcomposite
              drivers/usb/gadget/function/usb_f_fs"
     bins="$build/qf-bridge $build/qf-tracker-sim $build/qf-replay" ;;
*) echo "qemu: unknown suite $suite"; exit 2 ;;
esac
: >"$root/modules.order"
for m in $modules; do
    cp "$moddir/kernel/$m.ko" "$root/lib/modules/"
    basename "$m" >>"$root/modules.order"
done
for b in $bins; do copy_bin "$b"; done
cp "$repo/captures/synth_short.pss" "$root/data/"
cp "$here/init" "$root/init"
cp "$here/guest-$suite.sh" "$root/test.sh"
cp "$here/lib.sh" "$root/lib.sh"
chmod 755 "$root/init"
(cd "$root" && find . | cpio -o -H newc --quiet) >"$q/$suite.cpio"

log=$q/$suite.log
QEMU_SECS=${QEMU_SECS:-120}
t0=$(date +%s.%N)
set +e
# The guest bounds each of its own waits (tests/qemu/lib.sh) and finishes in
# well under a minute; this limit only catches a kernel that never boots or
# a guest that hangs outside them.
timeout $QEMU_SECS qemu-system-x86_64 -kernel "$kernel" -initrd "$q/$suite.cpio" -nographic -m 512 \
    -no-reboot -append 'console=ttyS0 quiet panic=-1' \
    -device isa-debug-exit,iobase=0xf4,iosize=0x04 </dev/null >"$log" 2>&1
rc=$?
set -e
t1=$(date +%s.%N)
tr -d '\r' <"$log" | grep -oE '(CASE|GUEST-[A-Z]+) .*' || true
wall=$(echo "$t0 $t1" | awk '{printf "%.1f", $2 - $1}')
init_at=$(tr -d '\r' <"$log" | sed -n 's/.*GUEST-INIT.* uptime \([0-9.]*\).*/\1/p')
echo "qemu $suite: kernel $kver, qemu exit $rc, wall ${wall} s, guest at /init after ${init_at:-?} s" |
    tee "$q/$suite.time"
[ "$rc" = 124 ] && echo "qemu $suite: FAILED: the guest did not finish within $QEMU_SECS s (log: $log)"
if [ "$rc" -ne 1 ]; then
    echo "qemu $suite: FAILED (guest rc $(( (rc - 1) / 2 )) or no result); log: $log"
    tail -n 30 "$log"
    exit 1
fi
grep -q '^GUEST-RESULT rc=0' "$log" || { echo "qemu $suite: no result line"; exit 1; }
echo "qemu $suite: passed"
