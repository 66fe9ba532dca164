// The page's DfuSe client against the AN3156 state-machine model: a whole update, the sectors it
// erases (never the calibration store), and each fault the user can meet — a stalled request, an
// error status, the module gone mid-write — with its message, then a retry that succeeds.
import { describe, expect, it } from 'vitest';
import {
  DfuUpdateError,
  parseMemoryLayout,
  type UpdateOptions,
  type UpdateProgress,
  updateFirmware,
} from '../../web/src/live/dfuse-client';
import { openDfuDevice } from '../../web/src/live/webusb-dfu';
import { DfuseDeviceModel, F405_LAYOUT, usbDeviceFor } from './dfuse-device-model';

const FLASH = 0x0800_0000;
const CALIBRATION_STORE = 0x080c_0000; // sectors 10 and 11 (docs/hardware.md)

function image(bytes: number, seed = 7): Uint8Array<ArrayBuffer> {
  const out = new Uint8Array(bytes);
  let x = seed;
  for (let i = 0; i < bytes; i++) {
    x = (x * 1103515245 + 12345) >>> 0;
    out[i] = x >>> 24;
  }
  return out;
}

/** A model on a fake clock that the client's sleep advances; sectors 10 and 11 hold a saved set. */
function rig() {
  let t = 0;
  const device = new DfuseDeviceModel(2048, () => t);
  device.memory.fill(0x5a, CALIBRATION_STORE - FLASH);
  const progress: UpdateProgress[] = [];
  const options: UpdateOptions = {
    transferSize: 2048,
    sectors: device.sectors,
    protectedFrom: CALIBRATION_STORE,
    onProgress: (p) => progress.push(p),
    sleep: async (ms) => {
      t += ms;
    },
  };
  return { device, options, progress, elapsed: () => t };
}

function flashHolds(device: DfuseDeviceModel, img: Uint8Array): boolean {
  return device.memory.subarray(0, img.length).every((b, i) => b === img[i]);
}

async function failure(p: Promise<unknown>): Promise<DfuUpdateError> {
  const e = await p.then(
    () => undefined,
    (err: unknown) => err,
  );
  expect(e).toBeInstanceOf(DfuUpdateError);
  return e as DfuUpdateError;
}

describe('DfuSe memory descriptor', () => {
  it('gives the STM32F405 sectors', () => {
    const { name, sectors } = parseMemoryLayout(F405_LAYOUT);
    expect(name).toBe('Internal Flash');
    expect(sectors).toHaveLength(12);
    expect(sectors[4]).toEqual({ address: 0x0801_0000, sizeBytes: 64 * 1024, erasable: true, writable: true });
    expect(sectors[10].address).toBe(CALIBRATION_STORE);
    expect(sectors[11].address + sectors[11].sizeBytes).toBe(0x0810_0000);
    expect(parseMemoryLayout('@Option Bytes  /0x1FFFC000/01*016 e').sectors[0]).toEqual({
      address: 0x1fffc000,
      sizeBytes: 16,
      erasable: false, // 'e' = 5: readable and writable (AN3156 §4)
      writable: true,
    });
    expect(() => parseMemoryLayout('Internal Flash')).toThrow(/not a DfuSe/);
  });
});

describe('updateFirmware against the AN3156 model', () => {
  it('erases the sectors the image covers, writes, verifies and starts the firmware', async () => {
    const { device, options, progress, elapsed } = rig();
    device.memory.fill(0x00, 0, 40_000); // an old firmware: not erased
    const img = image(23_776);
    await updateFirmware(device, FLASH, img, options);
    expect(flashHolds(device, img)).toBe(true);
    expect(device.memory[img.length]).toBe(0xff); // the rest of sector 1 erased
    expect(device.erases).toBe(2); // sectors 0 and 1 (16 KB each)
    expect(device.memory.subarray(CALIBRATION_STORE - FLASH).every((b) => b === 0x5a)).toBe(true);
    expect(device.started).toBe(true);
    expect(elapsed()).toBeGreaterThanOrEqual(2 * device.eraseMs); // it waited out bwPollTimeout
    const phases = [...new Set(progress.map((p) => p.phase))];
    expect(phases).toEqual(['prepare', 'erase', 'write', 'verify', 'leave']);
    expect(progress.at(-1)).toEqual({ phase: 'leave', doneBytes: img.length, totalBytes: img.length });
  });

  it('refuses an image that would reach the calibration store, touching nothing', async () => {
    const { device, options } = rig();
    const e = await failure(updateFirmware(device, FLASH, image(0x000c_0001), options));
    expect(e.message).toMatch(/calibration store/);
    expect(device.log).toHaveLength(0);
  });

  it('a stalled request: says which, and a retry succeeds', async () => {
    const { device, options } = rig();
    device.faults.stallRequest = 40; // somewhere in the writes
    const e = await failure(updateFirmware(device, FLASH, image(23_776), options));
    expect(e.message).toMatch(/refused .*\(USB stall\)/);
    expect(e.deviceGone).toBe(false);
    const img = image(23_776);
    await updateFirmware(device, FLASH, img, options);
    expect(flashHolds(device, img)).toBe(true);
  });

  it('an error status: names it and the block, and a retry succeeds', async () => {
    const { device, options } = rig();
    device.faults.errorAtBlock = { block: 5, status: 0x03 };
    const e = await failure(updateFirmware(device, FLASH, image(23_776), options));
    expect(e.phase).toBe('write');
    expect(e.message).toMatch(/errWRITE.*block 4 of 12/);
    const img = image(23_776);
    await updateFirmware(device, FLASH, img, options);
    expect(flashHolds(device, img)).toBe(true);
  });

  it('the module gone mid-write: says what to do, and a retry after it is back succeeds', async () => {
    const { device, options } = rig();
    device.faults.goneAtBlock = 7;
    const e = await failure(updateFirmware(device, FLASH, image(23_776), options));
    expect(e.deviceGone).toBe(true);
    expect(e.message).toMatch(/disconnected during the write of block 6 .*BOOT0 high/);
    device.reconnect();
    const img = image(23_776);
    await updateFirmware(device, FLASH, img, options);
    expect(flashHolds(device, img)).toBe(true);
    expect(device.started).toBe(true);
  });

  it('a read-back that differs is reported, not taken for success', async () => {
    const { device, options } = rig();
    const img = image(5000);
    // A bit that flips after it was written and checked: only the read-back can see it.
    const realIn = device.in.bind(device);
    device.in = async (request, value, length) => {
      if (request === 2 && value === 3) device.memory[2048 + 100] ^= 0x01;
      return realIn(request, value, length);
    };
    const e = await failure(updateFirmware(device, FLASH, img, options));
    expect(e.message).toMatch(/reads back different .*0x08000864/);
    expect(e.phase).toBe('verify');
  });
});

describe('openDfuDevice (WebUSB)', () => {
  it('finds the internal flash, its sectors and wTransferSize, and updates through it', async () => {
    let t = 0;
    const model = new DfuseDeviceModel(1024, () => t);
    const usb = usbDeviceFor(model);
    const dfu = await openDfuDevice(usb);
    expect(usb.state.alternate).toBe(0);
    expect(dfu.memoryName).toBe('Internal Flash');
    expect(dfu.transferSize).toBe(1024);
    expect(dfu.sectors).toHaveLength(12);
    const img = image(5000);
    await updateFirmware(dfu.control, FLASH, img, {
      transferSize: dfu.transferSize,
      sectors: dfu.sectors,
      sleep: async (ms) => {
        t += ms;
      },
    });
    expect(flashHolds(model, img)).toBe(true);
    await dfu.close();
  });

  it('a USB device without the bootloader interface is named and refused', async () => {
    const usb = usbDeviceFor(new DfuseDeviceModel());
    await usb.selectConfiguration(1);
    usb.configuration?.interfaces[0].alternates.forEach((a) => {
      a.interfaceClass = 0xff;
    });
    await expect(openDfuDevice(usb)).rejects.toThrow(/STM32 {2}BOOTLOADER has no DFU interface .*bootloader\?/);
  });
});
