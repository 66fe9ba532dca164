// The Live tab's self-test checklist, below the device panel: *Run self-test* sends `self_test` to
// the selected module and lists its SELF_TEST_RESULT item by item (docs/protocol.md, "Self-test"):
// what was checked, what was measured, and whether it passed. For the bring-up of a new module
// (docs/hardware.md, the first-start checklist).
import { html, render } from 'lit-html';
import { setHook } from '../shared/test-hooks';
import { ask, type ModuleChannel } from './module-channel';
import { sdStateInWords } from './sd-card-state';

/** The module blocks ≈ 0.3 s for the sensor's own self-test; the link adds its latency. */
const SELF_TEST_TIMEOUT_MS = 5000;
const RESULT_TEXT = ['not checked', 'pass', 'FAIL'] as const;
const RESULT_MARK = ['–', '✓', '✗'] as const;
const RN41_STATUS: Record<number, string> = {
  0: 'settings were right',
  1: 'name and baud rate stored',
  [-1]: 'no answer in command mode',
  [-2]: 'a setting refused',
  [-3]: 'name not accepted',
};

const hex = (v: number) => `0x${v.toString(16).toUpperCase().padStart(2, '0')}`;
const slot = (v: number) => (v < 0 ? 'empty or damaged' : `set #${v}`);

/** Each item of the answer, in wire order: its label and how its value reads. */
const ITEMS: [name: string, label: string, value: (v: number) => string][] = [
  ['g_who_am_i', 'Gyroscope die WHO_AM_I (0xD4)', hex],
  ['xm_who_am_i', 'Accelerometer/magnetometer die WHO_AM_I (0x49)', hex],
  ['acc_st_x_mg', 'Accelerometer self-test x (60–1700 mg)', (v) => `${v} mg`],
  ['acc_st_y_mg', 'Accelerometer self-test y', (v) => `${v} mg`],
  ['acc_st_z_mg', 'Accelerometer self-test z', (v) => `${v} mg`],
  ['gyr_st_x_mdps', 'Gyroscope self-test x (20–250 °/s)', (v) => `${(v / 1000).toFixed(1)} °/s`],
  ['gyr_st_y_mdps', 'Gyroscope self-test y', (v) => `${(v / 1000).toFixed(1)} °/s`],
  ['gyr_st_z_mdps', 'Gyroscope self-test z', (v) => `${(v / 1000).toFixed(1)} °/s`],
  ['mag_field_mgauss', 'Magnetometer: field measured', (v) => (v < 0 ? 'no conversions' : `${(v / 10).toFixed(1)} µT`)],
  ['sd_state', 'SD card', sdStateInWords],
  ['sd_free_mib', 'SD card free space (≥ 32 MiB)', (v) => `${v} MiB`],
  ['sd_write_read_bytes', 'SD card write–read of SELFTEST.BIN', (v) => `${v} bytes`],
  ['rn41_config', 'Bluetooth (RN-41) set-up at power-on', (v) => RN41_STATUS[v] ?? String(v)],
  ['rn41_name', 'Bluetooth name', (v) => `MARG-${v.toString(16).toUpperCase().padStart(4, '0')}`],
  ['rn41_baud', 'Bluetooth baud rate', (v) => `${v} baud`],
  ['battery_mv', 'Battery (3.3–4.35 V)', (v) => `${(v / 1000).toFixed(2)} V`],
  [
    'charger_pins',
    'Charger pins (CHG, PGOOD)',
    (v) => `${v & 1 ? 'charging' : 'not charging'}, ${v & 2 ? 'input power' : 'no input power'}`,
  ],
  ['cal_slot_0_seq', 'Calibration slot 1', slot],
  ['cal_slot_1_seq', 'Calibration slot 2', slot],
  ['rn41_version_x100', 'Bluetooth (RN-41) firmware', (v) => (v > 0 ? `version ${(v / 100).toFixed(2)}` : 'did not say')],
];

export interface SelfTestRow {
  label: string;
  result: 0 | 1 | 2;
  value: string;
}

/** The rows of a SELF_TEST_RESULT (items a newer module appends are not shown). */
export function selfTestRows(m: Record<string, unknown>): SelfTestRow[] {
  return ITEMS.filter(([name]) => typeof m[name] === 'number').map(([name, label, value]) => {
    const result = Number(m[`${name}_result`]);
    return { label, result: result === 1 || result === 2 ? result : 0, value: result === 0 ? '' : value(Number(m[name])) };
  });
}

export class SelfTestView {
  private rows: SelfTestRow[] = [];
  private message = '';
  private busy = false;

  constructor(
    private readonly el: HTMLElement,
    /** The selected module's channel, if one is streaming. */
    private readonly channel: () => ModuleChannel | undefined,
  ) {
    this.render();
  }

  /** Redraw (the selected module changed). */
  refresh(): void {
    this.render();
  }

  private async run(): Promise<void> {
    const channel = this.channel();
    if (!channel) return;
    this.busy = true;
    this.message = `Testing ${channel.label}…`;
    this.rows = [];
    this.render();
    try {
      const answer = await ask(channel, { kind: 'command', name: 'self_test' }, 'self_test_result', SELF_TEST_TIMEOUT_MS);
      this.rows = selfTestRows(answer);
      const failed = this.rows.filter((r) => r.result === 2).length;
      this.message = failed
        ? `${failed} check${failed > 1 ? 's' : ''} failed on ${channel.label}: see docs/hardware.md, “First start”.`
        : `Every check that could run passed on ${channel.label}.`;
      setHook('selfTest', failed ? `failed ${failed}` : 'passed');
    } catch (err) {
      const message = (err as Error).message;
      // A module older than protocol revision 2 does not know the command.
      this.message = message.includes('unknown_command')
        ? 'This module’s firmware has no self-test: update it (Update firmware, below).'
        : `The self-test did not complete: ${message}`;
      setHook('selfTest', `error: ${this.message}`);
    } finally {
      this.busy = false;
      this.render();
    }
  }

  private render(): void {
    const channel = this.channel();
    render(
      html`<div class="self-test">
        <button type="button" data-action="self-test" ?disabled=${!channel || this.busy} @click=${() => void this.run()}>Run self-test</button>
        ${this.message ? html`<p role="status" data-self-test-message>${this.message}</p>` : html``}
        ${
          this.rows.length
            ? html`<ul class="checklist">
              ${this.rows.map(
                (r) =>
                  html`<li data-result=${RESULT_TEXT[r.result]}><span class="mark" aria-label=${RESULT_TEXT[r.result]}>${RESULT_MARK[r.result]}</span>
                    <span class="label">${r.label}</span> <span>${r.value}</span></li>`,
              )}
            </ul>`
            : html``
        }
      </div>`,
      this.el,
    );
  }
}
