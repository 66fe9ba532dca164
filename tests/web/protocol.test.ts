// The link protocol through the WASM API (wasm_api/protocol.rs), against the shared vectors
// of tests/vectors/protocol: what TypeScript receives must be what the spec and the C codec say.
import { readdirSync, readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import { fusion } from './wasm';

const dir = fileURLToPath(new URL('../vectors/protocol/', import.meta.url));
const vectors = readdirSync(dir)
  .filter((f) => f.endsWith('.json'))
  .map((f) => ({ name: f, ...JSON.parse(readFileSync(dir + f, 'utf8')) }));

const hex = (s: string) => new Uint8Array(s.match(/../g)?.map((b) => parseInt(b, 16)) ?? []);
const toHex = (b: Uint8Array) => Array.from(b, (x) => x.toString(16).padStart(2, '0')).join('');

/** Deep equality where numbers are compared as f32 (the wire type of every float). */
function sameValue(a: unknown, b: unknown): boolean {
  if (typeof a === 'number' && typeof b === 'number') return Math.fround(a) === Math.fround(b);
  if (Array.isArray(a) && Array.isArray(b)) return a.length === b.length && a.every((x, i) => sameValue(x, b[i]));
  if (a && b && typeof a === 'object' && typeof b === 'object') {
    const ka = Object.keys(a).sort();
    const kb = Object.keys(b).sort();
    return sameValue(ka, kb) && ka.every((k) => sameValue((a as never)[k], (b as never)[k]));
  }
  return a === b;
}

describe('protocol vectors through the WASM decoder', () => {
  it('has the vectors', () => expect(vectors.length).toBeGreaterThan(30));
  for (const v of vectors) {
    it(v.name, () => {
      const bytes = hex(v.hex);
      const dec = new fusion.ProtocolDecoder();
      const got: unknown[] = [];
      for (let i = 0; i < bytes.length; i += 7) got.push(...dec.push(bytes.subarray(i, i + 7)));
      expect(sameValue(got, v.messages), `${JSON.stringify(got)}\nvs\n${JSON.stringify(v.messages)}`).toBe(true);
      expect(dec.stats()).toEqual(v.stats);
      dec.free();
    });
  }
});

describe('WASM encoders produce the vector bytes', () => {
  const one = (name: string) => vectors.find((v) => v.name === name);
  it('commands without arguments', () => {
    for (const c of ['start_stream', 'stop_stream', 'start_log', 'stop_log', 'save_calibration', 'reboot', 'get_info', 'get_status']) {
      const v = one(`msg_command_${c}.json`);
      expect(toHex(fusion.encodeSimpleCommand(v.messages[0].seq, c))).toBe(v.hex);
    }
  });
  it('set_rate, set_node_id, raw commands and cal_get', () => {
    const rate = one('msg_command_set_rate.json');
    expect(toHex(fusion.encodeSetRate(rate.messages[0].seq, rate.messages[0].rate_hz))).toBe(rate.hex);
    const node = one('msg_command_set_node_id.json');
    expect(toHex(fusion.encodeSetNodeId(node.messages[0].seq, node.messages[0].node_id))).toBe(node.hex);
    expect(toHex(fusion.encodeCommand(rate.messages[0].seq, 0x03, new Uint8Array([rate.messages[0].rate_hz])))).toBe(rate.hex);
    expect(() => fusion.encodeCommand(0, 0x55, new Uint8Array())).toThrow();
    expect(() => fusion.encodeCommand(0, 0x03, new Uint8Array())).toThrow();
    const get = one('msg_cal_get.json');
    expect(toHex(fusion.encodeCalGet(get.messages[0].seq))).toBe(get.hex);
  });
  it('cal_set computes the coefficient CRC', () => {
    const v = one('msg_cal_set.json');
    const m = v.messages[0];
    const k = new Float32Array([...m.acc_x, ...m.acc_sigma_g, ...m.gyr_offset, ...m.gyr_sigma, ...m.mag_mr, ...m.mag_mr0]);
    expect(toHex(fusion.encodeCalSet(m.seq, m.cal_seq, m.flags, k))).toBe(v.hex);
    expect(() => fusion.encodeCalSet(0, 0, 0, new Float32Array(30))).toThrow();
  });
});

describe('argument builders of the simulated sensor commands (tests/e2e/harness.mjs)', async () => {
  const h = await import('../e2e/harness.mjs');
  const one = (name: string) => vectors.find((v) => v.name === name);
  it('produce the bytes of the vectors through encodeCommand', () => {
    const pose = one('msg_command_sim_set_pose.json').messages[0];
    expect(toHex(fusion.encodeCommand(pose.seq, h.SIM_OPCODE.setPose, h.simPoseArgs(pose.quat_wxyz)))).toBe(
      one('msg_command_sim_set_pose.json').hex,
    );
    const em = one('msg_command_sim_set_error_model.json').messages[0];
    const args = h.simErrorModelArgs({
      accMatrix: em.acc_matrix,
      accOffset: em.acc_offset,
      gyrOffset: em.gyr_offset,
      magMatrix: em.mag_matrix,
      magOffset: em.mag_offset,
    });
    expect(toHex(fusion.encodeCommand(em.seq, h.SIM_OPCODE.setErrorModel, args))).toBe(one('msg_command_sim_set_error_model.json').hex);
    const tumble = one('msg_command_sim_set_motion_tumble.json').messages[0];
    expect(toHex(fusion.encodeCommand(tumble.seq, h.SIM_OPCODE.setMotion, h.simMotionArgs('tumble', tumble.rate_dps)))).toBe(
      one('msg_command_sim_set_motion_tumble.json').hex,
    );
  });
  it('default to the ideal sensor and check their shapes', () => {
    const dec = new fusion.ProtocolDecoder();
    const [m] = dec.push(
      fusion.encodeCommand(1, h.SIM_OPCODE.setErrorModel, h.simErrorModelArgs({ magMatrix: [1.1, 0, 0, 0, 0.9, 0, 0, 0, 1] })),
    );
    dec.free();
    expect(m).toMatchObject({
      command: 'sim_set_error_model',
      acc_matrix: [1, 0, 0, 0, 1, 0, 0, 0, 1],
      acc_offset: [0, 0, 0],
      gyr_offset: [0, 0, 0],
      mag_offset: [0, 0, 0],
    });
    expect(sameValue(m.mag_matrix, [1.1, 0, 0, 0, 0.9, 0, 0, 0, 1])).toBe(true);
    expect(() => h.simErrorModelArgs({ accMatrix: [1, 0, 0] })).toThrow();
    expect(() => h.simPoseArgs([1, 0, 0])).toThrow();
    expect(() => h.simMotionArgs('wobble' as never)).toThrow();
  });
  it('SIX_POSES: the names of positionNames(), each turning "up" into its accelerometer reading', () => {
    // wasm-fusion calibration::Position names, in Table I order (positionNames() when the build has
    // the calibration API).
    const names = (fusion as { positionNames?: () => string[] }).positionNames?.() ?? [
      'Z up',
      'Z down',
      'Y up',
      'Y down',
      'X up',
      'X down',
    ];
    expect(Object.keys(h.SIX_POSES)).toEqual(names);
    for (const [name, [w, x, y, z]] of Object.entries(h.SIX_POSES)) {
      // Up (NWU z) in sensor axes: the third row of R(q), i.e. R(q)ᵀ·(0, 0, 1).
      const up = [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)];
      const want = h.SIX_POSE_READINGS_G[name as keyof typeof h.SIX_POSE_READINGS_G];
      up.forEach((v, k) => {
        expect(v).toBeCloseTo(want[k], 12);
      });
    }
    const q = h.quatFromAxisAngle([0, 0, 2], 90);
    [Math.SQRT1_2, 0, 0, Math.SQRT1_2].forEach((v, k) => {
      expect(q[k]).toBeCloseTo(v, 12);
    });
  });
});

describe('matching answers to requests (web/src/live/module-channel.ts, docs/protocol.md "Requests and answers")', async () => {
  const { answers } = await import('../../web/src/live/module-channel');
  const decoded = (name: string) => {
    const dec = new fusion.ProtocolDecoder();
    const got = dec.push(hex(vectors.find((v) => v.name === name).hex)) as Record<string, unknown>[];
    dec.free();
    return got;
  };
  it('a version-2 answer answers the request it names, and no other', () => {
    const [status] = decoded('msg_status.json');
    expect(answers(status, status.req_seq as number, 'status')).toBe(true);
    expect(answers(status, (status.req_seq as number) + 1, 'status')).toBe(false);
    expect(answers(status, status.req_seq as number, 'device_info')).toBe(false);
    const [nack] = decoded('msg_nack.json');
    expect(answers(nack, nack.req_seq as number, 'calibration')).toBe(true); // a refusal answers any request it names
    expect(answers(nack, (nack.req_seq as number) + 1, 'ack')).toBe(false);
  });
  it('the STATUS sent once a second answers no get_status', () => {
    const [status] = decoded('status_unsolicited.json');
    for (const seq of [0, status.seq as number]) expect(answers(status, seq, 'status')).toBe(false);
  });
  it("a version-1 module's answers, which name no request, answer by their type", () => {
    const v1 = decoded('version_1_messages.json');
    const of = (type: string) => v1.find((m) => m.type === type)!;
    expect(answers(of('calibration'), 200, 'calibration')).toBe(true);
    expect(answers(of('cal_ack'), 200, 'cal_ack')).toBe(true);
    expect(answers(of('device_info'), 200, 'device_info')).toBe(true);
    expect(answers(of('ack'), of('ack').req_seq as number, 'ack')).toBe(true);
    expect(answers(of('ack'), (of('ack').req_seq as number) + 1, 'ack')).toBe(false);
  });
});

describe('LiveSession frames its requests in the version the module speaks', () => {
  it('version 2 until a version-1 frame arrives, then version 1', () => {
    const session = new fusion.LiveSession('');
    expect(session.deviceVersion).toBe(2);
    const first = session.command('get_info');
    const dec = new fusion.ProtocolDecoder();
    expect(dec.push(first)[0]).toMatchObject({ version: 2, command: 'get_info', seq: session.lastSeq });
    // A version-1 module answers a version-2 request with NACK bad_version in a version-1 frame.
    const v1 = vectors.find((v) => v.name === 'version_1_messages.json');
    session.push(hex(v1.hex));
    expect(session.deviceVersion).toBe(1);
    expect(dec.push(session.command('get_info'))[0]).toMatchObject({ version: 1, command: 'get_info', seq: session.lastSeq });
    dec.free();
    session.free();
  });
});
