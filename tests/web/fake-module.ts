// The device side of a link for the transport's unit tests: answers the host's requests the way
// the firmware does (docs/protocol.md) and streams the bundled demo log's real SAMPLE frames.
// (The firmware itself in QEMU is the end-to-end tests' device; these tests check the host's
// logic in Node, without a browser.)
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import type { FakeSerialPort } from './fake-serial-port';
import { fusion } from './wasm';

const demo = new Uint8Array(readFileSync(fileURLToPath(new URL('../../web/public/demo/DEMO0001.BIN', import.meta.url))));

/** The demo log's frames (each with its 0x00 delimiter) by message type. */
function demoFrames(): { info: Uint8Array; calibration: Uint8Array; samples: Uint8Array[] } {
  const frames: Uint8Array[] = [];
  for (let start = 1, i = 1; i < demo.length && frames.length < 2000; i++) {
    if (demo[i] === 0) {
      frames.push(demo.slice(start, i + 1));
      start = i + 1;
    }
  }
  const type = (f: Uint8Array) => (new fusion.ProtocolDecoder().push(f) as Record<string, unknown>[])[0]?.type;
  return {
    info: frames.find((f) => type(f) === 'device_info')!,
    calibration: frames.find((f) => type(f) === 'calibration')!,
    samples: frames.filter((f) => type(f) === 'sample'),
  };
}
const FRAMES = demoFrames();

/** The body of a frame (COBS decoded, without its 0x00): version, type, seq, payload, CRC. */
function cobsDecode(frame: Uint8Array): Uint8Array {
  const out: number[] = [];
  const end = frame[frame.length - 1] === 0 ? frame.length - 1 : frame.length;
  for (let i = 0; i < end; ) {
    const code = frame[i++];
    for (let k = 1; k < code && i < end; k++) out.push(frame[i++]);
    if (code < 0xff && i < end) out.push(0);
  }
  return Uint8Array.from(out);
}

/** The demo's SAMPLE frames with the `calibrated` flag set (bit 0 of the u16 at payload offset 9). */
let calibratedSamples: Uint8Array[] | undefined;
function calibratedSampleFrames(): Uint8Array[] {
  calibratedSamples ??= FRAMES.samples.map((f) => {
    const body = cobsDecode(f);
    const payload = body.slice(3, body.length - 4);
    payload[9] |= 1;
    return encodeFrame(body[1], body[2], Array.from(payload));
  });
  return calibratedSamples;
}

/** The fields of a calibration block in wire order (docs/protocol.md, CAL_SET and CALIBRATION);
 * format 2 adds the gyroscope matrix `gyr_m` after them. */
const BLOCK_FIELDS = ['acc_x', 'acc_sigma_g', 'gyr_offset', 'gyr_sigma', 'mag_mr', 'mag_mr0'];
const FORMAT_2_FIELDS = [...BLOCK_FIELDS, 'gyr_m'];
const TYPE_STATUS = 0x02;
const TYPE_CALIBRATION = 0x22;
const TYPE_CAL_ACK = 0x23;

const OPCODES: Record<string, number> = {
  start_stream: 1,
  stop_stream: 2,
  set_rate: 3,
  start_log: 4,
  stop_log: 5,
  set_node_id: 6,
  save_calibration: 7,
  reboot: 8,
  get_status: 0x0a,
  start_log_session: 0x0c,
};
const TYPE_COMMAND = 0x10;

function crc32(bytes: Uint8Array): number {
  let c = 0xffffffff;
  for (const b of bytes) {
    c ^= b;
    for (let k = 0; k < 8; k++) c = c & 1 ? (c >>> 1) ^ 0xedb88320 : c >>> 1;
  }
  return (c ^ 0xffffffff) >>> 0;
}

/** A frame as the device sends it: COBS(version type seq payload crc) 0x00. */
export function encodeFrame(type: number, seq: number, payload: number[]): Uint8Array {
  const body = new Uint8Array(3 + payload.length + 4);
  body.set([1, type, seq & 0xff, ...payload]);
  new DataView(body.buffer).setUint32(3 + payload.length, crc32(body.subarray(0, 3 + payload.length)), true);
  const out: number[] = [];
  let codeAt = out.push(0) - 1;
  for (const b of body) {
    if (b === 0) {
      out[codeAt] = out.length - codeAt;
      codeAt = out.push(0) - 1;
    } else {
      out.push(b);
      if (out.length - codeAt === 0xff) {
        out[codeAt] = 0xff;
        codeAt = out.push(0) - 1;
      }
    }
  }
  out[codeAt] = out.length - codeAt;
  out.push(0);
  return Uint8Array.from(out);
}

export interface FakeModuleOptions {
  /** Never answer (not one of ours, or the wrong baud rate). */
  silent?: boolean;
  /** Commands answered by NACK with this reason code (e.g. start_log → 10 sd_error). */
  refuse?: Record<string, number>;
  /** Commands received and never answered (a module that hangs on its card). */
  unanswered?: string[];
  /** Samples per 10 ms tick while streaming. */
  samplesPerTick?: number;
  /** Answer GET_STATUS with a STATUS of this `sd_state` (0 absent … 4 full); without it, an ACK
   * (which answers nothing: the host waits and gives up). */
  sdState?: number;
}

export class FakeModule {
  streaming = false;
  readonly requests: Record<string, unknown>[] = [];
  /** The CALIBRATION payload in force after a CAL_SET (144 bytes in format 1, 180 in format 2); the demo's before. */
  calibration?: Uint8Array;
  private readonly decoder = new fusion.ProtocolDecoder();
  private seq = 0;
  private next = 0;
  private timer?: ReturnType<typeof setInterval>;

  constructor(
    private readonly port: FakeSerialPort,
    private readonly options: FakeModuleOptions = {},
  ) {
    port.onWrite = (bytes) => this.receive(bytes);
  }

  stop(): void {
    clearInterval(this.timer);
    this.streaming = false;
  }

  /** CAL_SET: the block is put in force (as the firmware does after checking it) and CAL_ACK
   * answers with its sequence number and CRC; CALIBRATION then carries it. */
  private calSet(m: Record<string, unknown>): void {
    const format2 = Number(m.format) === 2;
    const payload = new Uint8Array(format2 ? 180 : 144);
    const view = new DataView(payload.buffer);
    view.setUint16(0, Number(m.format), true);
    view.setUint32(2, Number(m.cal_seq), true);
    view.setUint16(6, Number(m.flags), true);
    let at = 8;
    for (const field of format2 ? FORMAT_2_FIELDS : BLOCK_FIELDS) {
      for (const v of m[field] as number[]) {
        view.setFloat32(at, v, true);
        at += 4;
      }
    }
    const crc = crc32(payload.subarray(0, payload.length - 4));
    view.setUint32(payload.length - 4, crc, true);
    this.calibration = payload;
    const ack = new Uint8Array(8);
    new DataView(ack.buffer).setUint32(0, Number(m.cal_seq), true);
    new DataView(ack.buffer).setUint32(4, crc, true);
    this.answer(TYPE_CAL_ACK, Array.from(ack));
  }

  private send(bytes: Uint8Array): void {
    if (this.port.readable) this.port.deliver(bytes);
  }

  private answer(type: number, payload: number[]): void {
    this.send(encodeFrame(type, this.seq++, payload));
  }

  private receive(bytes: Uint8Array): void {
    for (const m of this.decoder.push(bytes) as Record<string, unknown>[]) {
      this.requests.push(m);
      if (this.options.silent) continue;
      const reqSeq = Number(m.seq);
      if (m.type === 'cal_set') this.calSet(m);
      if (m.type === 'cal_get')
        this.send(this.calibration ? encodeFrame(TYPE_CALIBRATION, this.seq++, Array.from(this.calibration)) : FRAMES.calibration);
      if (m.type !== 'command') continue;
      const name = String(m.command);
      if (name === 'get_info') {
        this.send(FRAMES.info);
        continue;
      }
      if (this.options.unanswered?.includes(name)) continue;
      if (name === 'get_status' && this.options.sdState !== undefined) {
        const status = new Array<number>(26).fill(0);
        status[11] = this.options.sdState;
        this.answer(TYPE_STATUS, status); // version 1: no reply fields; the first STATUS after the request answers it
        continue;
      }
      const refused = this.options.refuse?.[name];
      if (refused !== undefined) {
        this.answer(0x12, [reqSeq, TYPE_COMMAND, OPCODES[name] ?? 0, refused]);
        continue;
      }
      this.answer(0x11, [reqSeq, TYPE_COMMAND, OPCODES[name] ?? 0]);
      if (name === 'start_stream' && !this.streaming) {
        this.streaming = true;
        this.timer = setInterval(() => {
          const samples = this.calibration ? calibratedSampleFrames() : FRAMES.samples;
          for (let k = 0; k < (this.options.samplesPerTick ?? 2); k++) this.send(samples[this.next++ % samples.length]);
        }, 10);
      } else if (name === 'stop_stream') {
        this.stop();
      }
    }
  }
}
