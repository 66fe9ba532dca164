// The guided limb session's steps, as the calibration wizard shows its own: choose the limb,
// put a module on each segment, stand still, flex each joint, then watch, analyse and export.
// Each step says what it found, or what went wrong (a module silent or missing, a module moving
// during the still pose, a joint that did not move), from the analysis of a recorded session.
import { html, render } from 'lit-html';
import type { LimbOptions, LimbResult } from './limb-messages';

/** RMS angular rate over the still pose above which a module counts as moving, rad/s (the
 * still-pose search's threshold, body/still_window.rs). */
export const STILL_RAD_S = 0.15;

type StepState = 'done' | 'error' | 'warning' | 'current' | 'todo';

interface Step {
  title: string;
  state: StepState;
  detail: string;
}

const MARK: Record<StepState, string> = { done: '✓', error: '✗', warning: '!', current: '…', todo: '' };

const windowText = ([a, b]: [number, number]) => `${a.toFixed(1)}–${b.toFixed(1)} s`;

/** The steps for the options in force and the result of the last analysis (none yet: `busy`
 * says whether one is running). */
export function limbSteps(
  options: LimbOptions,
  segmentNames: string[],
  jointNames: string[],
  result: LimbResult | undefined,
  busy: boolean,
): Step[] {
  const limb = `${options.side} ${options.limb === 'upper' ? 'arm' : 'leg'}`;
  const steps: Step[] = [{ title: 'Limb', state: 'done', detail: limb }];
  if (!result) {
    const state: StepState = busy ? 'current' : 'todo';
    steps.push(
      { title: 'Modules', state, detail: busy ? 'reading the files…' : 'open the module logs' },
      { title: 'Stand still', state: 'todo', detail: '' },
      { title: 'Flex each joint', state: 'todo', detail: '' },
      { title: 'Watch, export', state: 'todo', detail: '' },
    );
    return steps;
  }
  const n = result.moduleNames.length;
  const enough = n >= 3;
  steps.push({
    title: 'Modules',
    state: enough && !result.limbError?.startsWith('choose') ? 'done' : 'error',
    detail: enough
      ? segmentNames.map((s, k) => `${s}: ${result.moduleNames[options.modules[k]] ?? '?'}`).join(', ')
      : `${n} module${n === 1 ? '' : 's'} in the session: a limb needs three${n ? ' (gait is analysed from one foot)' : ''}`,
  });
  if (!enough) {
    steps.push(
      { title: 'Stand still', state: 'todo', detail: '' },
      { title: 'Flex each joint', state: 'todo', detail: '' },
      { title: 'Watch, export', state: result.gait ? 'current' : 'todo', detail: result.gait ? 'gait below' : '' },
    );
    return steps;
  }
  // Stand still: found or typed; a module moving over it is named.
  const still = result.referenceWindowS;
  const rates = result.stillRatesRadS ?? [];
  const moving = rates.findIndex((r) => !(r < STILL_RAD_S));
  steps.push(
    result.stillError
      ? { title: 'Stand still', state: 'error', detail: result.stillError }
      : still && moving >= 0
        ? {
            title: 'Stand still',
            state: 'warning',
            detail: `the ${segmentNames[moving]} module moved during the still pose (${windowText(still)}: ${rates[moving].toFixed(2)} rad/s RMS, still is below ${STILL_RAD_S}): drag a still stretch on the timeline`,
          }
        : {
            title: 'Stand still',
            state: still ? 'done' : 'todo',
            detail: still ? `${options.referenceAuto ? 'found at' : 'typed:'} ${windowText(still)}` : '',
          },
  );
  // Flex each joint: found, typed, not asked for, or the joint that did not move.
  const flexions = result.flexionWindowsS;
  const notFound = result.flexionError ?? result.heading?.warnings.find((w) => w.startsWith('no flexion'));
  steps.push(
    notFound
      ? { title: 'Flex each joint', state: 'warning', detail: `${notFound} — the limb is aligned from the still pose alone` }
      : flexions?.length
        ? { title: 'Flex each joint', state: 'done', detail: flexions.map((w, k) => `${jointNames[k]} ${windowText(w)}`).join(', ') }
        : { title: 'Flex each joint', state: 'todo', detail: 'not used (advanced: “find them”, or type the windows)' },
  );
  steps.push(
    result.limbError
      ? { title: 'Watch, export', state: 'error', detail: result.limbError }
      : { title: 'Watch, export', state: 'current', detail: 'play, scrub, export BVH or CSV' },
  );
  return steps;
}

/** The steps as the tab's step bar. */
export function renderSteps(steps: Step[], container: HTMLElement): void {
  const current = steps.findIndex((s) => s.state === 'current' || s.state === 'error');
  render(
    steps.map(
      (s, k) =>
        html`<li class=${`limb-step ${s.state}`} aria-current=${k === current ? 'step' : 'false'} data-step=${k + 1}><b>${k + 1} ${s.title} ${MARK[s.state]}</b><span>${s.detail}</span></li>`,
    ),
    container,
  );
}

/** The live session as the step bar shows it (`LiveLimb` reports it; times on the page clock,
 * `originS` the live view's start, which the timeline counts from). */
export interface LiveStepsState {
  /** "arm: MARG-1A2B (link)" per segment. */
  modules: string[];
  modulesOk: boolean;
  modulesNote: string;
  state: 'idle' | 'capturing' | 'aligning' | 'aligned';
  stillS?: [number, number];
  /** What keeps the still pose from being found now (a module silent, moving). */
  stillNote: string;
  jointNames: string[];
  flexionsS: ([number, number] | undefined)[];
  flexionsTaken: boolean[];
  /** Aligned with the flexions too. */
  refined: boolean;
  originS: number;
}

/** The steps of a live session: the still pose and the flexions are found as the modules stream. */
export function liveLimbSteps(options: LimbOptions, s: LiveStepsState): Step[] {
  const rel = ([a, b]: [number, number]): [number, number] => [a - s.originS, b - s.originS];
  const steps: Step[] = [{ title: 'Limb', state: 'done', detail: `${options.side} ${options.limb === 'upper' ? 'arm' : 'leg'}` }];
  steps.push({
    title: 'Modules',
    state: s.modulesOk ? 'done' : s.modulesNote ? 'error' : 'current',
    detail: s.modulesOk ? s.modules.join(', ') : s.modulesNote || 'choose a live module for each segment',
  });
  const aligned = s.state === 'aligned' && s.stillS;
  steps.push(
    aligned
      ? { title: 'Stand still', state: 'done', detail: `found at ${windowText(rel(s.stillS!))}` }
      : s.state === 'capturing'
        ? {
            title: 'Stand still',
            state: s.stillNote && !s.stillNote.startsWith('holding') ? 'error' : 'current',
            detail: s.stillNote || 'looking…',
          }
        : { title: 'Stand still', state: s.state === 'aligning' ? 'current' : 'todo', detail: s.state === 'aligning' ? 'aligning…' : '' },
  );
  const found = s.jointNames.flatMap((j, k) => (s.flexionsTaken[k] && s.flexionsS[k] ? [`${j} ${windowText(rel(s.flexionsS[k]!))}`] : []));
  const next = s.flexionsTaken.indexOf(false);
  steps.push(
    s.refined
      ? { title: 'Flex each joint', state: 'done', detail: found.join(', ') }
      : aligned
        ? {
            title: 'Flex each joint',
            state: 'current',
            detail: `${next >= 0 ? `flex the ${s.jointNames[next]} alone` : 'aligning…'}${found.length ? `; found: ${found.join(', ')}` : ''}`,
          }
        : { title: 'Flex each joint', state: 'todo', detail: '' },
  );
  steps.push({
    title: 'Watch',
    state: aligned ? (s.refined ? 'current' : 'warning') : 'todo',
    detail: aligned ? (s.refined ? 'move the limb' : 'drawn from the still pose alone until the flexions are found') : '',
  });
  return steps;
}
