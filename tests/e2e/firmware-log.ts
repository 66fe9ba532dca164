// Log files written by the firmware's own code on the host: the whole device (app, simulated
// sensor, sd_log.c, the FAT32 driver) built with cc around tests/e2e/firmware/sd-log-session.c,
// logging onto a fresh mkfs.fat image that fsck.fat must find clean; mtools takes LOG00001.BIN
// out, as a user copies it off the card. One list of the firmware's sources for every e2e test
// that needs such a log (a file added to the device's links is added here once).
import { execFileSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';

const FIRMWARE_SOURCES = [
  'protocol/crc32.c',
  'protocol/cobs.c',
  'protocol/frame.c',
  'protocol/messages.c',
  'protocol/encoder.c',
  'protocol/decoder.c',
  'app/device.c',
  'app/madgwick.c',
  'app/calibration.c',
  'app/gyro_startup.c',
  'app/sd_log.c',
  'app/self_test.c',
  'drivers/flash_store.c',
  'drivers/fat32.c',
  'drivers/lsm9ds0.c',
  'drivers/rn41.c',
  'sim/sim_motion.c',
  'sim/lsm9ds0_sim.c',
  'hal/host/flash_model.c',
  'hal/host/file_block_dev.c',
].map((f) => `firmware/src/${f}`);

/** Build the logging tool into `dir`; returns its path. */
export function buildSdLogSession(dir: string): string {
  const tool = join(dir, 'sd-log-session');
  execFileSync('cc', [
    '-O1',
    '-std=c11',
    '-Ifirmware/src',
    '-DFW_HOST=1',
    '-DFW_SIMULATED=1',
    'tests/e2e/firmware/sd-log-session.c',
    ...FIRMWARE_SOURCES,
    '-lm',
    '-o',
    tool,
  ]);
  return tool;
}

/** One module's log: the firmware logs `seconds` onto a fresh FAT32 image in `dir` (with
 * `start_log_session` and this id in hex, or a plain `start_log`); returns LOG00001.BIN. */
export function firmwareLog(dir: string, tool: string, name: string, seconds: number, sessionHex?: string): Uint8Array {
  const img = join(dir, `${name}.img`);
  execFileSync('truncate', ['-s', '64M', img]);
  execFileSync('mkfs.fat', ['-F', '32', img], { stdio: 'ignore' });
  execFileSync(tool, [img, String(seconds), ...(sessionHex ? [sessionHex] : [])]);
  execFileSync('fsck.fat', ['-n', img], { stdio: 'ignore' }); // throws unless clean
  const out = join(dir, name);
  execFileSync('mcopy', ['-n', '-i', img, '::LOG00001.BIN', out]);
  return new Uint8Array(readFileSync(out));
}
