#!/usr/bin/env bash
# percal's start-up split (cli/main.cc): percal itself needs no OpenImageIO, the commands
# without image I/O run in it, the others run in percal-image with the same arguments and exit codes.
set -u
percal="$1"
fail() { echo "FAIL: $*"; exit 1; }

needed=$(readelf -d "$percal" | grep NEEDED) || fail "readelf -d $percal"
echo "$needed" | grep -qi openimageio && fail "percal lists OpenImageIO in DT_NEEDED:"$'\n'"$needed"
loaded=$(LD_TRACE_LOADED_OBJECTS=1 "$percal" | wc -l)
[ "$loaded" -lt 40 ] || fail "percal loads $loaded shared objects (expected < 40)"
readelf -d "$(dirname "$percal")/percal-image" | grep NEEDED | grep -qi openimageio || fail "percal-image does not link OpenImageIO"

# A command without image I/O runs in percal itself.
"$percal" camera --width 640 --height 480 --hfov 60 > /dev/null || fail "percal camera"
# An image command goes through percal-image: its help, and a bad-input exit code 2 with the message.
"$percal" crop --help | grep -q -- "--filter" || fail "percal crop --help does not list --filter"
err=$("$percal" crop /nonexistent/pano.exr --out /tmp/percal_startup_test.jpg --width 64 --height 48 --hfov 60 2>&1); rc=$?
[ "$rc" -eq 2 ] || fail "percal crop on a missing file exited $rc, expected 2 ($err)"
echo "$err" | grep -q "nonexistent/pano.exr" || fail "the crop error does not name the file: $err"
# Without percal-image next to it, an image command says so and fails.
tmp=$(mktemp -d); cp "$percal" "$tmp/percal"
err=$("$tmp/percal" crop x.exr --out y.jpg 2>&1); rc=$?
rm -rf "$tmp"
[ "$rc" -ne 0 ] && echo "$err" | grep -q "percal-image" || fail "a missing percal-image gave rc $rc: $err"
echo "startup split OK ($loaded shared objects)"
