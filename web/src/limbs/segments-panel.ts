// The guided session's "modules on segments" step: a body figure with the limb's three segments
// in their colours, and for each segment the module on it (chosen by name from the session's
// modules) with where and how to strap it.
import { html, svg, type TemplateResult } from 'lit-html';
import type { LimbOptions } from './limb-messages';
import { SEGMENT_CSS_COLOURS } from './limb-scene';

/** Where and how to strap each module, proximal first. */
const STRAP: Record<LimbOptions['limb'], string[]> = {
  upper: [
    'outer side of the upper arm, midway between shoulder and elbow',
    'back of the forearm, just above the wrist',
    'back of the hand, over the metacarpals',
  ],
  lower: [
    'outer side of the thigh, midway between hip and knee',
    'flat inner face of the shin, midway down',
    'top of the foot (or the shoe), over the instep',
  ],
};

/** The figure's segments from the front (the subject's right on the viewer's left): x1 y1 x2 y2. */
const FIGURE: Record<LimbOptions['limb'], number[][]> = {
  upper: [
    [20, 22, 16, 44],
    [16, 44, 14, 64],
    [14, 64, 13, 72],
  ],
  lower: [
    [25, 62, 24, 90],
    [24, 90, 24, 114],
    [24, 114, 18, 118],
  ],
};

function figure(limb: LimbOptions['limb'], side: LimbOptions['side']): TemplateResult {
  // The left limb is the mirror image.
  const x = (v: number) => (side === 'right' ? v : 60 - v);
  const body = [
    [30, 16, 30, 62],
    [20, 22, 40, 22],
    [25, 62, 35, 62],
    [20, 22, 16, 44],
    [16, 44, 14, 64],
    [40, 22, 44, 44],
    [44, 44, 46, 64],
    [25, 62, 24, 90],
    [24, 90, 24, 114],
    [35, 62, 36, 90],
    [36, 90, 36, 114],
  ];
  return html`<svg class="limb-figure" viewBox="0 0 60 122" role="img" aria-label=${`body figure: the ${side} ${limb === 'upper' ? 'arm' : 'leg'}'s modules`}>
    ${svg`<circle cx="30" cy="9" r="6" fill="none" stroke="#9aa3ad" stroke-width="2" />`}
    ${body.map(([a, b, c, d]) => svg`<line x1=${a} y1=${b} x2=${c} y2=${d} stroke="#c3c9d0" stroke-width="2.5" stroke-linecap="round" />`)}
    ${FIGURE[limb].map(
      ([a, b, c, d], k) =>
        svg`<line x1=${x(a)} y1=${b} x2=${x(c)} y2=${d} stroke=${SEGMENT_CSS_COLOURS[k]} stroke-width="4" stroke-linecap="round" /><rect x=${x((a + c) / 2) - 2.5} y=${(b + d) / 2 - 2.5} width="5" height="5" fill="#222" />`,
    )}
  </svg>`;
}

/** The panel: figure, and per segment its module (of `moduleNames`, index `modules[k]`). */
export function segmentsPanel(
  limb: LimbOptions['limb'],
  side: LimbOptions['side'],
  segmentNames: string[],
  moduleNames: string[],
  modules: number[],
  choose: (segment: number, module: number) => void,
): TemplateResult {
  return html`<div class="limb-segments">
    ${figure(limb, side)}
    <div>
      <b>Modules on the ${side} ${limb === 'upper' ? 'arm' : 'leg'}</b>
      ${segmentNames.map(
        (name, k) => html`<div class="limb-segment">
          <label><span class="swatch" data-segment=${k}></span>${name}
            <select id=${`limb-segment-${k}`} ?disabled=${moduleNames.length < 3} @change=${(e: Event) => choose(k, Number((e.target as HTMLSelectElement).value))}>
              ${moduleNames.map((m, i) => html`<option value=${String(i)} ?selected=${i === modules[k]}>${m}</option>`)}
            </select></label>
          <div class="muted">${STRAP[limb][k]}</div>
        </div>`,
      )}
    </div>
  </div>`;
}
