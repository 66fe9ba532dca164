#!/usr/bin/env bash
# Put the firmware on a module (docs/hardware.md, "Flashing"):
#   npm run flash -- [--via dfu|stlink|openocd] [--dry-run]
# Builds marg-hw, finds the programmer, writes the image at 0x08000000, reads it back and
# compares. Only the sectors the image covers are erased: the calibration store (sectors 10
# and 11) survives. --dry-run prints the exact commands, touching no device.
#   dfu      the STM32F405's ROM bootloader over USB (BOOT0 high at reset; dfu-util)
#   stlink   an ST-LINK on SWD (stlink-tools: st-flash)
#   openocd  any SWD probe OpenOCD knows (OPENOCD_INTERFACE, default interface/stlink.cfg)
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
via=dfu
dry=0
while [ $# -gt 0 ]; do
  case $1 in
    --via) via=${2:-}; shift 2 ;;
    --via=*) via=${1#--via=}; shift ;;
    --dry-run) dry=1; shift ;;
    -h | --help) sed -n '2,11p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "flash: unknown argument '$1' (npm run flash -- --help)" >&2; exit 2 ;;
  esac
done
case $via in dfu | stlink | openocd) ;; *) echo "flash: --via $via: dfu, stlink or openocd" >&2; exit 2 ;; esac

bash "$repo/firmware/build.sh"
img="$repo/firmware/build/arm/marg-hw"
size=$(stat -c %s "$img.bin")
readback=$(mktemp --suffix=.bin)
trap 'rm -f "$readback"' EXIT
openocd_if=${OPENOCD_INTERFACE:-interface/stlink.cfg}

case $via in
  dfu)
    probe=(dfu-util --list)
    write=(dfu-util -d 0483:df11 -a 0 -D "$img.dfu")
    read_back=(dfu-util -d 0483:df11 -a 0 -s "0x08000000:$size" -U "$readback")
    ;;
  stlink)
    probe=(st-info --probe)
    write=(st-flash write "$img.bin" 0x08000000)
    read_back=(st-flash read "$readback" 0x08000000 "$size")
    ;;
  openocd)
    probe=(openocd -f "$openocd_if" -f target/stm32f4x.cfg -c "init; exit")
    write=(openocd -f "$openocd_if" -f target/stm32f4x.cfg -c "program $img.elf verify exit")
    read_back=(openocd -f "$openocd_if" -f target/stm32f4x.cfg -c "init; reset halt; dump_image $readback 0x08000000 $size; reset run; exit")
    ;;
esac

if [ "$dry" = 1 ]; then
  echo "flash --via $via, dry run: the commands, in order"
  show() { local what=$1; shift; printf ' %q' "$@"; echo "    # $what"; }
  show "find the device" "${probe[@]}"
  show "erase what the image covers, write it" "${write[@]}"
  show "read $size bytes back" "${read_back[@]}"
  show "the same bytes" cmp "$img.bin" "$readback"
  exit 0
fi

command -v "${probe[0]}" >/dev/null || {
  echo "flash: ${probe[0]} is not installed: bash scripts/setup.sh --test (Debian: dfu-util, stlink-tools, openocd)" >&2
  exit 1
}

no_device() {
  echo "flash: no device found through $via." >&2
  case $via in
    dfu) cat >&2 <<'TXT'
  - Enter the ROM bootloader: BOOT0 high (to 3.3 V), then reset or power-cycle the module; it
    enumerates as "STM Device in DFU Mode", USB 0483:df11 (lsusb).
  - Use a data cable to the module's USB connector, not a charge-only one. The bootloader's USB
    needs D-/D+ on PA11/PA12 (AN2606): a board that uses PA11/PA12 for the RN-41's CTS/RTS only
    (docs/hardware.md) cannot use DFU: flash it over SWD (--via stlink or --via openocd).
  - Permission: without root, add a udev rule and re-plug:
      echo 'SUBSYSTEMS=="usb", ATTRS{idVendor}=="0483", ATTRS{idProduct}=="df11", MODE="0660", TAG+="uaccess"' |
        sudo tee /etc/udev/rules.d/50-stm32-dfu.rules && sudo udevadm control --reload
TXT
      ;;
    stlink | openocd) cat >&2 <<'TXT'
  - Connect the probe to the module's SWD pads: SWDIO = PA13, SWCLK = PA14, GND, and VTref to the
    module's 3.3 V (NRST too, so the probe can connect under reset).
  - The module must be powered (battery or USB); the probe does not power it.
  - Permission: stlink-tools installs udev rules for ST-LINK/V2 and V3; re-plug the probe.
  - Another program (STM32CubeProgrammer, a debugger) may hold the probe.
TXT
      ;;
  esac
  exit 1
}

echo "flash: looking for the device (${probe[*]})"
case $via in
  dfu) "${probe[@]}" 2>/dev/null | grep -q "0483:df11" || no_device ;;
  stlink) "${probe[@]}" 2>/dev/null | grep -qi "chipid\|dev-type" || no_device ;;
  openocd) "${probe[@]}" >/dev/null 2>&1 || no_device ;;
esac
echo "flash: writing $size bytes"
"${write[@]}"
echo "flash: reading back"
"${read_back[@]}"
if cmp -s "$img.bin" "$readback"; then
  echo "flash: verified: the module holds marg-hw.bin ($size bytes)"
else
  echo "flash: VERIFY FAILED: what the module holds differs from marg-hw.bin; flash again" >&2
  exit 1
fi
case $via in
  dfu) echo "flash: now set BOOT0 low and reset the module: it starts the new firmware" ;;
  stlink) st-flash reset >/dev/null 2>&1 || echo "flash: reset the module (power-cycle) to start the new firmware" ;;
esac
echo "flash: next, pair and connect (docs/hardware.md, first start), then run the self-test and calibrate"
