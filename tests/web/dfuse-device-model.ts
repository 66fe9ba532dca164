// The STM32F405's ROM bootloader in DFU mode, as ST AN3156 and USB DFU 1.1 describe its state
// machine: written from the documents, not from the client, so the client's tests
// (dfuse-client.test.ts) check the client against the protocol. Internal flash 1 MB in the
// F405's sectors (4 × 16 KB, 64 KB, 7 × 128 KB), NOR semantics (a write only clears bits), erase
// and write busy for their bwPollTimeout on a clock the test advances. Faults on demand, each
// once: a stalled request, an error status at a block, the device gone at a block.
import {
  type ControlResult,
  DFU_REQUEST,
  DFU_STATE,
  type DfuControl,
  parseMemoryLayout,
  type Sector,
} from '../../web/src/live/dfuse-client';

export const F405_LAYOUT = '@Internal Flash  /0x08000000/04*016Kg,01*064Kg,07*128Kg';
const ERR = { TARGET: 0x01, PROG: 0x06, VERIFY: 0x07, ADDRESS: 0x08, STALLEDPKT: 0x0f } as const;

export interface DfuseFaults {
  /** The n-th control request from now (1-based) is stalled. */
  stallRequest?: number;
  /** The DNLOAD of this write block (2 = the first) reports this bStatus. */
  errorAtBlock?: { block: number; status: number };
  /** The device drops off the bus on the DNLOAD of this write block. */
  goneAtBlock?: number;
}

type Pending =
  | { kind: 'address'; address: number }
  | { kind: 'erase'; address: number }
  | { kind: 'write'; block: number; data: Uint8Array }
  | { kind: 'leave' };

export class DfuseDeviceModel implements DfuControl {
  readonly sectors: Sector[] = parseMemoryLayout(F405_LAYOUT).sectors;
  readonly memory = new Uint8Array(1024 * 1024).fill(0xff);
  readonly base = 0x0800_0000;
  state: number = DFU_STATE.dfuIDLE;
  status = 0;
  pointer = 0x0800_0000;
  connected = true;
  /** The firmware was started (manifestation after leave). */
  started = false;
  faults: DfuseFaults = {};
  readonly log: string[] = [];
  erases = 0;
  private pending?: Pending;
  private busyUntilMs = 0;
  private requests = 0;

  constructor(
    readonly transferSize = 2048,
    /** The model's clock, ms; the test's sleep advances it. */
    readonly now: () => number = () => 0,
    readonly eraseMs = 30,
    readonly writeMs = 2,
  ) {}

  /** The device back on the bus after a reset into the bootloader (BOOT0 still high). */
  reconnect(): void {
    this.connected = true;
    this.started = false;
    this.state = DFU_STATE.dfuIDLE;
    this.status = 0;
    this.pending = undefined;
  }

  private gone(): never {
    throw new DOMException('The device was disconnected.', 'NetworkError');
  }

  private stall(): ControlResult {
    this.state = DFU_STATE.dfuERROR;
    this.status = ERR.STALLEDPKT;
    return { status: 'stall' };
  }

  private faultStall(): boolean {
    this.requests++;
    if (this.faults.stallRequest !== undefined && this.requests === this.faults.stallRequest) {
      this.faults.stallRequest = undefined;
      return true;
    }
    return false;
  }

  private sectorAt(address: number): Sector | undefined {
    return this.sectors.find((s) => address >= s.address && address < s.address + s.sizeBytes);
  }

  async out(request: number, value: number, data = new Uint8Array()): Promise<ControlResult> {
    if (!this.connected) this.gone();
    this.log.push(`out ${request} ${value} ${data.length}`);
    if (this.faultStall()) return this.stall();
    switch (request) {
      case DFU_REQUEST.DNLOAD: {
        if (this.state !== DFU_STATE.dfuIDLE && this.state !== DFU_STATE.dfuDNLOAD_IDLE) return this.stall();
        if (data.length > this.transferSize) return this.stall();
        if (data.length === 0) {
          // DFU 1.1: a zero-length DNLOAD ends the download; DfuSe leaves to the address pointer.
          this.pending = { kind: 'leave' };
          this.state = DFU_STATE.dfuMANIFEST_SYNC;
          return { status: 'ok' };
        }
        if (value === 0) {
          if (data[0] === 0x21 && data.length === 5) this.pending = { kind: 'address', address: u32(data, 1) };
          else if (data[0] === 0x41 && data.length === 5) this.pending = { kind: 'erase', address: u32(data, 1) };
          else return this.stall();
        } else if (value === 1) {
          return this.stall();
        } else {
          if (this.faults.goneAtBlock === value) {
            this.faults.goneAtBlock = undefined;
            this.connected = false;
            this.gone();
          }
          this.pending = { kind: 'write', block: value, data: data.slice() };
        }
        this.state = DFU_STATE.dfuDNLOAD_SYNC;
        return { status: 'ok' };
      }
      case DFU_REQUEST.CLRSTATUS:
        if (this.state !== DFU_STATE.dfuERROR) return this.stall();
        this.state = DFU_STATE.dfuIDLE;
        this.status = 0;
        return { status: 'ok' };
      case DFU_REQUEST.ABORT:
        if (this.state === DFU_STATE.dfuERROR || this.state === DFU_STATE.dfuDNBUSY) return this.stall();
        this.state = DFU_STATE.dfuIDLE;
        this.pending = undefined;
        return { status: 'ok' };
      default:
        return this.stall();
    }
  }

  async in(request: number, value: number, length: number): Promise<ControlResult> {
    if (!this.connected) this.gone();
    this.log.push(`in ${request} ${value} ${length}`);
    if (this.faultStall()) return this.stall();
    switch (request) {
      case DFU_REQUEST.GETSTATUS:
        return { status: 'ok', data: this.getStatus() };
      case DFU_REQUEST.GETSTATE:
        return { status: 'ok', data: new DataView(new Uint8Array([this.state]).buffer) };
      case DFU_REQUEST.UPLOAD: {
        if (this.state !== DFU_STATE.dfuIDLE && this.state !== DFU_STATE.dfuUPLOAD_IDLE) return this.stall();
        if (value < 2 || length > this.transferSize) return this.stall();
        const address = this.pointer + (value - 2) * this.transferSize;
        const offset = address - this.base;
        if (offset < 0 || offset + length > this.memory.length) return this.stall();
        this.state = length < this.transferSize ? DFU_STATE.dfuIDLE : DFU_STATE.dfuUPLOAD_IDLE;
        return { status: 'ok', data: new DataView(this.memory.slice(offset, offset + length).buffer) };
      }
      default:
        return this.stall();
    }
  }

  /** GETSTATUS: the first after a DNLOAD runs the command (AN3156 §6), busy for bwPollTimeout;
   * one before that time is up is stalled (the host must wait); then idle again. */
  private getStatus(): DataView {
    const t = this.now();
    let poll = 0;
    if (this.state === DFU_STATE.dfuDNLOAD_SYNC && this.pending) {
      const error = this.execute(this.pending);
      poll = this.pending.kind === 'erase' ? this.eraseMs : this.writeMs;
      this.pending = undefined;
      if (error) {
        this.state = DFU_STATE.dfuERROR;
        this.status = error;
        poll = 0;
      } else {
        this.state = DFU_STATE.dfuDNBUSY;
        this.busyUntilMs = t + poll;
      }
    } else if (this.state === DFU_STATE.dfuDNBUSY) {
      if (t < this.busyUntilMs) {
        this.state = DFU_STATE.dfuERROR;
        this.status = ERR.STALLEDPKT;
      } else {
        this.state = DFU_STATE.dfuDNLOAD_IDLE;
      }
    } else if (this.state === DFU_STATE.dfuMANIFEST_SYNC) {
      // Manifestation: the device starts the firmware at the address pointer and leaves the bus.
      this.state = DFU_STATE.dfuMANIFEST;
      this.started = true;
      queueMicrotask(() => {
        this.connected = false;
      });
    }
    const b = new Uint8Array([this.status, poll & 0xff, (poll >> 8) & 0xff, (poll >> 16) & 0xff, this.state, 0]);
    return new DataView(b.buffer);
  }

  private execute(p: Pending): number {
    switch (p.kind) {
      case 'address':
        if (!this.sectorAt(p.address)) return ERR.TARGET;
        this.pointer = p.address;
        return 0;
      case 'erase': {
        const s = this.sectorAt(p.address);
        if (!s) return ERR.TARGET;
        this.memory.fill(0xff, s.address - this.base, s.address - this.base + s.sizeBytes);
        this.erases++;
        return 0;
      }
      case 'write': {
        const fault = this.faults.errorAtBlock;
        if (fault && fault.block === p.block) {
          this.faults.errorAtBlock = undefined;
          return fault.status;
        }
        const address = this.pointer + (p.block - 2) * this.transferSize;
        if (!this.sectorAt(address) || !this.sectorAt(address + p.data.length - 1)) return ERR.ADDRESS;
        const offset = address - this.base;
        for (let i = 0; i < p.data.length; i++) this.memory[offset + i] &= p.data[i];
        for (let i = 0; i < p.data.length; i++) if (this.memory[offset + i] !== p.data[i]) return ERR.VERIFY;
        return 0;
      }
      case 'leave':
        return 0;
    }
  }
}

function u32(b: Uint8Array, at: number): number {
  return (b[at] | (b[at + 1] << 8) | (b[at + 2] << 16) | (b[at + 3] << 24)) >>> 0;
}

/** The model behind WebUSB's USBDevice, as the STM32F405 bootloader enumerates (AN3156 §4): one
 * DFU interface with four alternate settings named by their memory, and a configuration
 * descriptor carrying the DFU functional descriptor (wTransferSize). */
export function usbDeviceFor(model: DfuseDeviceModel) {
  const names = [
    F405_LAYOUT,
    '@Option Bytes  /0x1FFFC000/01*016 e',
    '@OTP Memory /0x1FFF7800/01*512 e,01*016 e',
    '@Device Feature/0xFFFF0000/01*004 e',
  ];
  const interfaces = [
    {
      interfaceNumber: 0,
      alternates: names.map((interfaceName, alternateSetting) => ({
        alternateSetting,
        interfaceClass: 0xfe,
        interfaceSubclass: 0x01,
        interfaceName,
      })),
    },
  ];
  const descriptor = [9, 2, 0, 0, 1, 1, 0, 0x80, 50];
  for (let alt = 0; alt < names.length; alt++) descriptor.push(9, 4, 0, alt, 0, 0xfe, 0x01, 0x02, 4 + alt);
  descriptor.push(9, 0x21, 0x0b, 0xff, 0x00, model.transferSize & 0xff, model.transferSize >> 8, 0x1a, 0x01);
  descriptor[2] = descriptor.length;
  const state = {
    opened: false,
    claimed: -1,
    alternate: -1,
    configuration: null as null | { configurationValue: number; interfaces: typeof interfaces },
  };
  const dfuSetup = (s: { requestType: string; recipient: string; index: number }) => {
    if (!state.opened) throw new DOMException('The device must be opened first.', 'InvalidStateError');
    if (s.requestType !== 'class' || s.recipient !== 'interface' || s.index !== 0 || state.claimed !== 0) {
      throw new DOMException('The interface is not claimed.', 'InvalidStateError');
    }
  };
  return {
    productName: 'STM32  BOOTLOADER',
    state,
    get configuration() {
      return state.configuration;
    },
    async open() {
      if (!model.connected) throw new DOMException('The device was disconnected.', 'NotFoundError');
      state.opened = true;
    },
    async close() {
      state.opened = false;
      state.claimed = -1;
    },
    async selectConfiguration(value: number) {
      if (value !== 1) throw new DOMException('No such configuration.', 'NotFoundError');
      state.configuration = { configurationValue: 1, interfaces };
    },
    async claimInterface(n: number) {
      if (n !== 0 || !state.configuration) throw new DOMException('No such interface.', 'NotFoundError');
      state.claimed = n;
    },
    async selectAlternateInterface(n: number, alt: number) {
      if (n !== state.claimed || alt < 0 || alt >= names.length) throw new DOMException('No such alternate.', 'NotFoundError');
      state.alternate = alt;
    },
    async controlTransferIn(s: { requestType: string; recipient: string; request: number; value: number; index: number }, length: number) {
      if (s.requestType === 'standard' && s.request === 6 && s.value === 0x0200) {
        return { status: 'ok' as const, data: new DataView(new Uint8Array(descriptor.slice(0, length)).buffer) };
      }
      dfuSetup(s);
      return model.in(s.request, s.value, length);
    },
    async controlTransferOut(
      s: { requestType: string; recipient: string; request: number; value: number; index: number },
      data?: BufferSource,
    ) {
      dfuSetup(s);
      const view = ArrayBuffer.isView(data)
        ? new Uint8Array(data.buffer, data.byteOffset, data.byteLength)
        : new Uint8Array(data ?? new ArrayBuffer(0));
      const bytes = Uint8Array.from(view);
      return model.out(s.request, s.value, bytes);
    },
  };
}
