#!/usr/bin/env bash
# The hardware image's files for programmers, each read back by a tool that is not ours
# (firmware/test.sh): the .hex converted back to binary equals the .bin; the .dfu passes
# dfu-util's dfu-suffix (ids, bcdDFU 0x011A, CRC) and dfu-prefix (no foreign prefix), parses with
# firmware_image check, carries the .bin byte for byte at 0x08000000, and a damaged copy fails both.
set -euo pipefail
cd "$(dirname "$0")/build/arm"
fail() { echo "FAIL $*"; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

arm-none-eabi-objcopy -I ihex -O binary marg-hw.hex "$tmp/from-hex.bin"
cmp -s "$tmp/from-hex.bin" marg-hw.bin || fail "marg-hw.hex does not give marg-hw.bin"
echo "ok   marg-hw.hex: the same $(stat -c %s marg-hw.bin) bytes as marg-hw.bin"

suffix=$(dfu-suffix -c marg-hw.dfu 2>&1) || fail "dfu-suffix -c marg-hw.dfu: $suffix"
for want in "Product ID:.0xDF11" "Vendor ID:.0x0483" "BCD DFU:.0x011A" "Length:..16"; do
  grep -q "$want" <<<"$suffix" || fail "dfu-suffix: no '$want' in: $suffix"
done
echo "ok   marg-hw.dfu: dfu-suffix reads 0483:df11, bcdDFU 0x011A, its CRC matches"
prefix=$(dfu-prefix -c marg-hw.dfu 2>&1) || fail "dfu-prefix -c marg-hw.dfu: $prefix"
! grep -qi "prefix with\|unknown prefix\|does not match" <<<"$prefix" || fail "dfu-prefix: $prefix"
echo "ok   marg-hw.dfu: dfu-prefix finds no TI or LPC prefix and no CRC warning"

check=$(bash ../../../scripts/run-tool.sh firmware_image check marg-hw.dfu) || fail "firmware_image check: $check"
grep -q "$(stat -c %s marg-hw.bin) bytes at 0x08000000" <<<"$check" || fail "firmware_image check: $check"
# UM0391: prefix 11 bytes, target prefix 274, element header 8, then the image.
tail -c +$((11 + 274 + 8 + 1)) marg-hw.dfu | head -c "$(stat -c %s marg-hw.bin)" | cmp -s - marg-hw.bin ||
  fail "marg-hw.dfu does not carry marg-hw.bin"
echo "ok   marg-hw.dfu: one element, marg-hw.bin byte for byte at 0x08000000"

cp marg-hw.dfu "$tmp/damaged.dfu"
printf '\x5a' | dd of="$tmp/damaged.dfu" bs=1 seek=4000 conv=notrunc 2>/dev/null
! dfu-suffix -c "$tmp/damaged.dfu" >/dev/null 2>&1 || fail "dfu-suffix accepts a damaged .dfu"
! bash ../../../scripts/run-tool.sh firmware_image check "$tmp/damaged.dfu" >/dev/null 2>&1 ||
  fail "firmware_image check accepts a damaged .dfu"
echo "ok   a damaged .dfu: refused by dfu-suffix and firmware_image check"
