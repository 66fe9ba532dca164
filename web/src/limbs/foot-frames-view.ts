// The foot during walking as the paper's Fig. 9: the foot's three axes drawn at constant time
// offsets along a line, seen from the side (forward to the right, up), so the heel strike, foot
// flat, push-off and swing show as the frames tilting and turning.
import * as THREE from 'three';
import { AXIS_COLOURS_HEX } from '../shared/axis-colours';
import { newRenderer } from '../shared/webgl-renderer';
import type { GaitData } from './limb-messages';

/** Time between two drawn frames, s, and their spacing on the page (drawing units). */
export const FRAME_STEP_S = 0.05;
const SPACING = 0.1;
const AXIS = 0.12;
const AXIS_COLOURS = AXIS_COLOURS_HEX;

type V3 = [number, number, number];
const cross = (a: V3, b: V3): V3 => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const unit = (a: V3): V3 => {
  const n = Math.hypot(...a) || 1;
  return [a[0] / n, a[1] / n, a[2] / n];
};

export class FootFramesView {
  private readonly renderer = newRenderer();
  private readonly scene = new THREE.Scene();
  private readonly camera = new THREE.OrthographicCamera(-1, 1, 1, -1, -10, 10);
  private width = 1;

  constructor(private readonly container: HTMLElement) {
    this.scene.background = new THREE.Color(0xffffff);
    container.appendChild(this.renderer.domElement);
    this.camera.position.set(0, 0, 5);
    new ResizeObserver(() => this.resize()).observe(container);
  }

  /** Draw the frames of `seconds` of walking from the first heel strike. */
  show(g: GaitData, seconds = 3): number {
    this.scene.clear();
    const first = g.report.strides[0];
    if (!first) return 0;
    const up = unit(g.upSensor as V3);
    const forward = unit(cross(up, g.report.sagittal_axis_sensor as V3));
    const left = cross(up, forward);
    const rotate = (k: number, v: V3): V3 => {
      const [w, x, y, z] = g.quatWxyz.subarray(4 * k, 4 * k + 4);
      // v' = q v q*, expanded.
      const t = [2 * (y * v[2] - z * v[1]), 2 * (z * v[0] - x * v[2]), 2 * (x * v[1] - y * v[0])];
      return [v[0] + w * t[0] + (y * t[2] - z * t[1]), v[1] + w * t[1] + (z * t[0] - x * t[2]), v[2] + w * t[2] + (x * t[1] - y * t[0])];
    };
    const index = (t: number) =>
      Math.min(
        g.tS.length - 1,
        Math.max(
          0,
          g.tS.findIndex((x) => x >= t),
        ),
      );
    // The walking direction: the foot's forward axis on the ground in the first foot flat.
    const flatS =
      first.foot_flat_s !== null && first.heel_off_s !== null ? 0.5 * (first.foot_flat_s + first.heel_off_s) : first.heel_strike_s;
    const f0 = rotate(index(flatS), forward);
    const heading = Math.atan2(f0[1], f0[0]);
    const [c, s] = [Math.cos(-heading), Math.sin(-heading)];
    // ENU → walking frame (x forward, y left, z up) → three.js (x, z, −y).
    const toThree = (v: V3) => {
      const xw = c * v[0] - s * v[1];
      const yw = s * v[0] + c * v[1];
      return new THREE.Vector3(xw, v[2], -yw);
    };
    const start = first.heel_strike_s - 0.2;
    const count = Math.floor(seconds / FRAME_STEP_S);
    for (let n = 0; n < count; n++) {
      const k = index(start + n * FRAME_STEP_S);
      const origin = new THREE.Vector3(n * SPACING, 0, 0);
      [forward, left, up].forEach((axis, a) => {
        const tip = toThree(rotate(k, axis)).multiplyScalar(AXIS).add(origin);
        const line = new THREE.Line(
          new THREE.BufferGeometry().setFromPoints([origin, tip]),
          new THREE.LineBasicMaterial({ color: AXIS_COLOURS[a] }),
        );
        this.scene.add(line);
      });
    }
    this.width = count * SPACING;
    this.resize();
    return count;
  }

  private resize(): void {
    const { clientWidth: w, clientHeight: h } = this.container;
    if (w === 0 || h === 0) return;
    this.renderer.setSize(w, h, false);
    const halfW = 0.5 * this.width + AXIS;
    const halfH = (halfW * h) / w;
    Object.assign(this.camera, { left: -AXIS, right: 2 * halfW - AXIS, top: halfH, bottom: -halfH });
    this.camera.updateProjectionMatrix();
    this.renderer.render(this.scene, this.camera);
  }
}
