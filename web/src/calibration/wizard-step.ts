// What the calibration wizard's steps share: the session (what is known about the module and
// what was fitted so far), the calibration worker, and the interface every step implements.
import { html, type TemplateResult } from 'lit-html';
import type { WorkerClient } from '../shared/worker-client';
import type {
  AccelResult,
  BlockResult,
  CalibrationProtocol,
  CountScales,
  GyroGainResult,
  GyroResult,
  MagResult,
  SensorRanges,
} from './calibration-messages';
import { type DeviceBlock, IDENTITY_BLOCK } from './device-block';

export type StepId = 'idle' | 'gyro' | 'accel' | 'mag' | 'review' | 'send';

/** The steps in order, as the step bar names them. */
export const STEPS: [StepId, string][] = [
  ['gyro', 'Gyroscope'],
  ['accel', 'Accelerometer'],
  ['mag', 'Magnetometer'],
  ['review', 'Review'],
  ['send', 'Send to module'],
];

/** What the wizard knows about the module and what it fitted: shared by the steps, made new for
 * every calibration. */
export class WizardSession {
  /** The module's serial number (DEVICE_INFO, or the log's). */
  serial = '';
  scales?: CountScales;
  ranges: SensorRanges = {};
  /** The block in force on the module when the wizard started. */
  current: DeviceBlock = IDENTITY_BLOCK;
  /** How it was made: "wizard", "log FILE", "import FILE", "history …". */
  origin = 'wizard';
  gyro?: GyroResult;
  /** The gyroscope's G from the turns between the accelerometer's still poses. */
  gyroGain?: GyroGainResult;
  accel?: AccelResult;
  mag?: MagResult;
  /** The calibration under review: the module's block and the calibration set. */
  block?: BlockResult;
}

/** What a step may ask of the wizard. */
export interface StepHost {
  readonly session: WizardSession;
  readonly worker: WorkerClient<CalibrationProtocol>;
  /** The line under the step (guidance, errors); '' clears it. */
  note: string;
  /** Draw the panel again (results or state changed). */
  render(): void;
  /** A module is connected (the calibration can be sent). */
  connected(): boolean;
}

/** One step of the wizard (the review and send steps are not live: no samples, no tick). */
export interface WizardStep {
  readonly id: StepId;
  /** Entered (samples start to come in for a live step). */
  enter?(): void;
  /** Left for the next step. */
  leave?(): void;
  /** One sample of the module: time s, raw counts of acc, gyr, mag (x y z each). */
  sample?(tS: number, acc: Float32Array, gyr: Float32Array, mag: Float32Array): void;
  /** Every tick while the step is shown (fits on what was collected). */
  tick?(): Promise<void>;
  /** The user skipped the step: the module keeps its own coefficients for this sensor. */
  skip?(): void;
  /** A button of the step's panel (`data-action="verb:arg"`); true when handled. */
  act?(verb: string, arg: string): boolean;
  /** The step's text, figures and buttons. */
  view(): TemplateResult;
  /** What changes with every batch of samples (meters, figures), under the note. */
  live?(): TemplateResult;
}

/** A panel button: `data-action` is what the wizard dispatches (and the e2e tests click). */
export function button(action: string, label: string, disabled = false): TemplateResult {
  return html`<button type="button" data-action=${action} ?disabled=${disabled}>${label}</button>`;
}
