// The STM32 ROM bootloader's USB DFU with ST's DfuSe extensions (ST AN3156; USB DFU 1.1): what
// the page's "Update firmware" does to a module held in its bootloader (BOOT0 high at reset).
// Erase only the sectors the image covers, write it in blocks, read it back and compare, then
// leave DFU mode. Every request goes through a `DfuControl` (WebUSB in the page, see
// webusb-dfu.ts; the AN3156 state-machine model in the tests), and every failure becomes a
// `DfuUpdateError` whose message says what happened and what to do.

/** DFU class requests (DFU 1.1 §3). */
export const DFU_REQUEST = { DNLOAD: 1, UPLOAD: 2, GETSTATUS: 3, CLRSTATUS: 4, GETSTATE: 5, ABORT: 6 } as const;

/** bState values (DFU 1.1 §6.1.2). */
export const DFU_STATE = {
  dfuIDLE: 2,
  dfuDNLOAD_SYNC: 3,
  dfuDNBUSY: 4,
  dfuDNLOAD_IDLE: 5,
  dfuMANIFEST_SYNC: 6,
  dfuMANIFEST: 7,
  dfuMANIFEST_WAIT_RESET: 8,
  dfuUPLOAD_IDLE: 9,
  dfuERROR: 10,
} as const;

/** bStatus values (DFU 1.1 §6.1.2), with what each means to a user. */
export const DFU_STATUS_TEXT: Record<number, string> = {
  1: 'errTARGET: the image is not for this memory',
  2: 'errFILE: the image failed the device’s checks',
  3: 'errWRITE: the flash could not be written',
  4: 'errERASE: a sector could not be erased',
  5: 'errCHECK_ERASED: a sector did not read back erased',
  6: 'errPROG: programming failed',
  7: 'errVERIFY: programmed memory failed its check',
  8: 'errADDRESS: an address outside the memory',
  9: 'errNOTDONE: the download ended early',
  10: 'errFIRMWARE: the firmware is corrupt',
  11: 'errVENDOR',
  12: 'errUSBR: an unexpected USB reset',
  13: 'errPOR: an unexpected power-on reset',
  14: 'errUNKNOWN',
  15: 'errSTALLEDPKT: the device stalled an unexpected request',
};

/** DfuSe commands, sent as DNLOAD block 0 (AN3156 §6). */
const DFUSE_SET_ADDRESS = 0x21;
const DFUSE_ERASE = 0x41;

/** One control transfer's outcome, as WebUSB gives it. */
export interface ControlResult {
  status: 'ok' | 'stall' | 'babble';
  data?: DataView;
}

/** The DFU interface's control transfers (request, wValue; wIndex is the interface). Rejects when
 * the device is gone. */
export interface DfuControl {
  out(request: number, value: number, data?: Uint8Array<ArrayBuffer>): Promise<ControlResult>;
  in(request: number, value: number, length: number): Promise<ControlResult>;
}

/** A sector of the device's memory, from the alternate setting's name (AN3156 §4). */
export interface Sector {
  address: number;
  sizeBytes: number;
  erasable: boolean;
  writable: boolean;
}

/** Parses a DfuSe memory descriptor such as `@Internal Flash  /0x08000000/04*016Kg,01*064Kg,07*128Kg`:
 * a name, then per region a start address and `count*size unit type` groups (unit K, M or a space
 * for bytes; the type letter a–g is 1–7: bit 0 readable, bit 1 erasable, bit 2 writable). */
export function parseMemoryLayout(descriptor: string): { name: string; sectors: Sector[] } {
  const m = /^@([^/]*)\/(.*)$/.exec(descriptor.trim());
  if (!m) throw new Error(`not a DfuSe memory descriptor: "${descriptor}"`);
  const sectors: Sector[] = [];
  const parts = m[2].split('/');
  for (let i = 0; i + 1 < parts.length; i += 2) {
    let address = Number.parseInt(parts[i], 16);
    if (!Number.isFinite(address)) throw new Error(`bad region address "${parts[i]}" in "${descriptor}"`);
    for (const group of parts[i + 1].split(',')) {
      const g = /^\s*(\d+)\*(\d+)\s*([ KM])([a-g])\s*$/.exec(group);
      if (!g) throw new Error(`bad sector group "${group}" in "${descriptor}"`);
      const unit = g[3] === 'K' ? 1024 : g[3] === 'M' ? 1024 * 1024 : 1;
      const sizeBytes = Number(g[2]) * unit;
      const type = g[4].charCodeAt(0) - 'a'.charCodeAt(0) + 1;
      for (let k = 0; k < Number(g[1]); k++) {
        sectors.push({ address, sizeBytes, erasable: (type & 2) !== 0, writable: (type & 4) !== 0 });
        address += sizeBytes;
      }
    }
  }
  return { name: m[1].trim(), sectors };
}

export type UpdatePhase = 'prepare' | 'erase' | 'write' | 'verify' | 'leave';

export interface UpdateProgress {
  phase: UpdatePhase;
  doneBytes: number;
  totalBytes: number;
}

export class DfuUpdateError extends Error {
  constructor(
    message: string,
    readonly phase: UpdatePhase,
    /** The device was lost: it must be put back in DFU mode before a retry. */
    readonly deviceGone = false,
  ) {
    super(message);
    this.name = 'DfuUpdateError';
  }
}

export interface UpdateOptions {
  /** Bytes per DNLOAD/UPLOAD block (the DFU functional descriptor's wTransferSize). */
  transferSize: number;
  /** The memory's sectors (parseMemoryLayout of the alternate setting's name). */
  sectors: Sector[];
  /** Sectors from this address on are never erased or written (the module's calibration store). */
  protectedFrom?: number;
  onProgress?: (p: UpdateProgress) => void;
  /** Waits bwPollTimeout; replaceable in tests. */
  sleep?: (ms: number) => Promise<void>;
}

const hex = (n: number) => `0x${n.toString(16).padStart(8, '0')}`;
const u32le = (n: number) => [n & 0xff, (n >>> 8) & 0xff, (n >>> 16) & 0xff, (n >>> 24) & 0xff];

interface DfuStatus {
  status: number;
  pollTimeoutMs: number;
  state: number;
}

/** The DFU conversation with one device: each step checks the status the device reports. */
class DfuSession {
  phase: UpdatePhase = 'prepare';
  constructor(
    private readonly ctl: DfuControl,
    private readonly sleep: (ms: number) => Promise<void>,
  ) {}

  private fail(what: string, gone = false): never {
    throw new DfuUpdateError(what, this.phase, gone);
  }

  private async transfer(what: string, run: () => Promise<ControlResult>): Promise<ControlResult> {
    let r: ControlResult;
    try {
      r = await run();
    } catch (e) {
      this.fail(
        `the module disconnected during ${what} (${String((e as Error).message || e).replace(/\.$/, '')}). Its bootloader is in ROM and cannot be damaged: ` +
          'put it back in DFU mode (BOOT0 high, reset), choose it again and retry.',
        true,
      );
    }
    if (r.status !== 'ok') {
      this.fail(`the module refused ${what} (USB ${r.status}).`);
    }
    return r;
  }

  async getStatus(): Promise<DfuStatus> {
    const r = await this.transfer('GETSTATUS', () => this.ctl.in(DFU_REQUEST.GETSTATUS, 0, 6));
    const d = r.data;
    if (!d || d.byteLength < 6) this.fail(`GETSTATUS answered ${d?.byteLength ?? 0} bytes, not 6.`);
    return { status: d.getUint8(0), pollTimeoutMs: d.getUint8(1) | (d.getUint8(2) << 8) | (d.getUint8(3) << 16), state: d.getUint8(4) };
  }

  /** From any state to dfuIDLE: an error cleared, a transfer aborted. */
  async toIdle(): Promise<void> {
    let s = await this.getStatus();
    if (s.state === DFU_STATE.dfuERROR) {
      await this.transfer('CLRSTATUS', () => this.ctl.out(DFU_REQUEST.CLRSTATUS, 0));
      s = await this.getStatus();
    }
    if (s.state !== DFU_STATE.dfuIDLE) {
      await this.transfer('ABORT', () => this.ctl.out(DFU_REQUEST.ABORT, 0));
      s = await this.getStatus();
    }
    if (s.state !== DFU_STATE.dfuIDLE) this.fail(`the module stays in DFU state ${s.state}, not idle.`);
  }

  /** A DNLOAD and the GETSTATUS polls that carry it out (AN3156 §6: the command runs on the first
   * GETSTATUS, busy for bwPollTimeout, then idle again). */
  async download(block: number, data: Uint8Array<ArrayBuffer>, what: string): Promise<void> {
    await this.transfer(what, () => this.ctl.out(DFU_REQUEST.DNLOAD, block, data));
    for (let polls = 0; ; polls++) {
      const s = await this.getStatus();
      if (s.status !== 0 || s.state === DFU_STATE.dfuERROR) {
        const text = DFU_STATUS_TEXT[s.status] ?? `status ${s.status}`;
        await this.clearError();
        this.fail(`the bootloader reported ${text} during ${what}.`);
      }
      if (s.state === DFU_STATE.dfuDNLOAD_IDLE) return;
      if (s.state !== DFU_STATE.dfuDNBUSY || polls > 1000) this.fail(`unexpected DFU state ${s.state} after ${what}.`);
      await this.sleep(s.pollTimeoutMs);
    }
  }

  /** Leaves dfuERROR so that a retry on the same device starts clean; a failure here changes nothing. */
  private async clearError(): Promise<void> {
    try {
      await this.ctl.out(DFU_REQUEST.CLRSTATUS, 0);
    } catch {
      /* the device is gone: the next request says so */
    }
  }

  async setAddress(address: number): Promise<void> {
    await this.download(0, new Uint8Array([DFUSE_SET_ADDRESS, ...u32le(address)]), `set address ${hex(address)}`);
  }

  async eraseSector(address: number): Promise<void> {
    await this.download(0, new Uint8Array([DFUSE_ERASE, ...u32le(address)]), `erase of the sector at ${hex(address)}`);
  }

  async upload(block: number, length: number, what: string): Promise<Uint8Array> {
    const r = await this.transfer(what, () => this.ctl.in(DFU_REQUEST.UPLOAD, block, length));
    const d = r.data;
    if (!d) return new Uint8Array();
    return new Uint8Array(d.buffer, d.byteOffset, d.byteLength);
  }
}

/** Writes `image` at `address` and verifies it; then the device leaves DFU mode and starts it.
 * Resolves when the image is in flash and read back equal. */
export async function updateFirmware(
  ctl: DfuControl,
  address: number,
  image: Uint8Array<ArrayBuffer>,
  options: UpdateOptions,
): Promise<void> {
  const sleep = options.sleep ?? ((ms: number) => new Promise<void>((r) => setTimeout(r, ms)));
  const progress = (phase: UpdatePhase, doneBytes: number) => options.onProgress?.({ phase, doneBytes, totalBytes: image.length });
  const end = address + image.length;
  if (image.length === 0) throw new DfuUpdateError('the image is empty.', 'prepare');
  const covered = options.sectors.filter((s) => s.address < end && s.address + s.sizeBytes > address);
  const coveredEnd = covered.length ? covered[covered.length - 1].address + covered[covered.length - 1].sizeBytes : 0;
  if (!covered.length || covered[0].address > address || coveredEnd < end) {
    throw new DfuUpdateError(`the image (${hex(address)}–${hex(end)}) does not fit this memory.`, 'prepare');
  }
  if (covered.some((s) => !s.erasable || !s.writable)) {
    throw new DfuUpdateError('the image covers sectors the bootloader cannot erase or write.', 'prepare');
  }
  if (options.protectedFrom !== undefined && end > options.protectedFrom) {
    throw new DfuUpdateError(
      `the image (${hex(address)}–${hex(end)}) reaches the calibration store at ${hex(options.protectedFrom)}: not a firmware image for this module.`,
      'prepare',
    );
  }
  const size = options.transferSize;
  const s = new DfuSession(ctl, sleep);
  progress('prepare', 0);
  await s.toIdle();

  s.phase = 'erase';
  let erased = 0;
  for (const sector of covered) {
    await s.eraseSector(sector.address);
    erased += sector.sizeBytes;
    progress('erase', Math.min(image.length, erased));
  }

  // Blocks from 2 on land at the address pointer + (block − 2) × wTransferSize (AN3156 §6.2).
  s.phase = 'write';
  await s.setAddress(address);
  for (let at = 0, block = 2; at < image.length; at += size, block++) {
    await s.download(block, image.subarray(at, at + size), `the write of block ${block - 1} of ${Math.ceil(image.length / size)}`);
    progress('write', Math.min(image.length, at + size));
  }

  s.phase = 'verify';
  await s.setAddress(address);
  await s.toIdle(); // UPLOAD starts from dfuIDLE
  for (let at = 0, block = 2; at < image.length; at += size, block++) {
    const want = image.subarray(at, at + size);
    const got = await s.upload(block, want.length, `the read-back of block ${block - 1}`);
    const bad = want.findIndex((b, i) => got[i] !== b);
    if (got.length < want.length || bad >= 0) {
      const where = address + at + (bad >= 0 ? bad : got.length);
      throw new DfuUpdateError(`the flash reads back different from the image at ${hex(where)}: update again.`, 'verify');
    }
    progress('verify', Math.min(image.length, at + size));
  }

  // Leave: the address pointer at the image, then a zero-length DNLOAD; the device manifests and
  // starts the firmware, dropping off the bus (AN3156 §6.3).
  s.phase = 'leave';
  await s.toIdle();
  await s.setAddress(address);
  await ctl.out(DFU_REQUEST.DNLOAD, 0, new Uint8Array()).catch(() => undefined);
  await ctl.in(DFU_REQUEST.GETSTATUS, 0, 6).catch(() => undefined); // the device may be gone already: done
  progress('leave', image.length);
}
