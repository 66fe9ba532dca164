// The limb drawn as three coloured cylinders with joint spheres and a trail of its distal end, in
// the body frame (x anterior, y up, z right — three.js is y-up too, so no change of axes): an
// orbitable perspective view and an orthographic side view of the sagittal plane (the paper's
// XZ-plane figures: anterior to the right, up). Both are drawn by one WebGL renderer on one canvas
// behind the two sections (scissored viewports): a second context costs as much again per frame
// (in software rendering it halved the live limb's frame rate).
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { newRenderer } from '../shared/webgl-renderer';

/** The segments, proximal first: colours apart from red, green and blue, which mean x, y and z
 * everywhere in the app (shared/axis-colours.ts). */
export const SEGMENT_CSS_COLOURS = ['#ff7f0e', '#9467bd', '#8c564b'];
const SEGMENT_COLOURS = SEGMENT_CSS_COLOURS.map((c) => Number.parseInt(c.slice(1), 16));
/** Grid spacing of the side view, cm (labelled every line). */
const GRID_CM = 10;
const SEGMENT_RADIUS_M = 0.025;
const JOINT_RADIUS_M = 0.035;
/** The trail shows the distal end over this many seconds before the current time. */
export const TRAIL_S = 2;

export class LimbScene {
  private readonly scene = new THREE.Scene();
  private readonly perspective = new THREE.PerspectiveCamera(40, 1, 0.05, 50);
  private readonly side = new THREE.OrthographicCamera(-1, 1, 1, -1, -10, 10);
  private readonly renderer: THREE.WebGLRenderer;
  private readonly segments: THREE.Mesh[] = [];
  private readonly joints: THREE.Mesh[] = [];
  private readonly trail: THREE.Line;
  private readonly trailPositions = new Float32Array(3 * 2000);
  private readonly controls: OrbitControls;
  /** The side view's grid and cm labels. */
  private readonly grid = document.createElement('canvas');

  constructor(
    private readonly orbitEl: HTMLElement,
    private readonly sideEl: HTMLElement,
  ) {
    this.scene.background = new THREE.Color(0xf4f5f7);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(1, 3, 2);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(2, 20, 0x9aa3ad, 0xd5dae0);
    this.scene.add(grid);
    for (let k = 0; k < 3; k++) {
      const m = new THREE.Mesh(
        new THREE.CylinderGeometry(SEGMENT_RADIUS_M, SEGMENT_RADIUS_M, 1, 20),
        new THREE.MeshStandardMaterial({ color: SEGMENT_COLOURS[k], roughness: 0.5 }),
      );
      this.segments.push(m);
      this.scene.add(m);
    }
    for (let k = 0; k < 4; k++) {
      const j = new THREE.Mesh(
        new THREE.SphereGeometry(k === 3 ? 0.6 * JOINT_RADIUS_M : JOINT_RADIUS_M, 16, 12),
        new THREE.MeshStandardMaterial({ color: 0x39424e }),
      );
      this.joints.push(j);
      this.scene.add(j);
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(this.trailPositions, 3));
    geometry.setDrawRange(0, 0);
    this.trail = new THREE.Line(geometry, new THREE.LineBasicMaterial({ color: 0x9467bd }));
    this.scene.add(this.trail);
    this.renderer = newRenderer();
    this.renderer.setScissorTest(true);
    const canvas = this.renderer.domElement;
    canvas.className = 'limb-canvas';
    orbitEl.parentElement!.appendChild(canvas);
    for (const el of [orbitEl, sideEl]) new ResizeObserver(() => this.resize()).observe(el);
    this.perspective.position.set(1.6, 1.4, 1.8);
    // The canvas lets pointer events through: the orbit section itself takes the drags.
    const controls = new OrbitControls(this.perspective, orbitEl);
    controls.target.set(0, 0.7, 0);
    controls.addEventListener('change', () => this.render());
    controls.update();
    this.controls = controls;
    this.grid.className = 'limb-grid';
    sideEl.appendChild(this.grid);
    // Seen from the subject's right (+z): anterior (+x) to the right, up (+y) up.
    this.side.position.set(0, 0, 5);
    this.side.lookAt(0, 0, 0);
    this.resize();
  }

  /** Frame the limb: `min`–`max` are the bounds of every joint over the session (body frame,
   * m) and `root` the limb's root (the side view's grid counts from it). The orbit camera keeps
   * its direction and moves to see the whole box; the side view fits its x–y extent. */
  fit(root: THREE.Vector3, min: THREE.Vector3, max: THREE.Vector3): void {
    const centre = new THREE.Vector3().addVectors(min, max).multiplyScalar(0.5);
    const radius = Math.max(0.1, 0.5 * new THREE.Vector3().subVectors(max, min).length());
    this.bounds = { root: root.clone(), min: min.clone(), max: max.clone() };
    const direction = new THREE.Vector3().subVectors(this.perspective.position, this.controls.target).normalize();
    this.controls.target.copy(centre);
    this.perspective.position.copy(centre).addScaledVector(direction, this.distanceFor(radius));
    this.controls.update();
    this.resize();
  }

  /** Camera distance that shows a sphere of `radius` whole in the orbit view (its narrower fov). */
  private distanceFor(radius: number): number {
    const vertical = THREE.MathUtils.degToRad(this.perspective.fov) / 2;
    const horizontal = Math.atan(Math.tan(vertical) * this.perspective.aspect);
    return (1.1 * radius) / Math.sin(Math.min(vertical, horizontal));
  }

  private bounds?: { root: THREE.Vector3; min: THREE.Vector3; max: THREE.Vector3 };

  /** Draw the pose: 4 points (root, joints, end), m; the trail is `trail` (3 per point). */
  setPose(points: THREE.Vector3[], trail: Float32Array): void {
    for (let k = 0; k < 3; k++) {
      const a = points[k];
      const b = points[k + 1];
      const m = this.segments[k];
      const d = new THREE.Vector3().subVectors(b, a);
      m.position.copy(a).addScaledVector(d, 0.5);
      m.scale.set(1, Math.max(d.length(), 1e-6), 1);
      m.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), d.clone().normalize());
    }
    points.forEach((p, k) => {
      this.joints[k].position.copy(p);
    });
    const n = Math.min(trail.length, this.trailPositions.length);
    this.trailPositions.set(trail.subarray(0, n));
    this.trail.geometry.setDrawRange(0, n / 3);
    this.trail.geometry.attributes.position.needsUpdate = true;
    this.trail.geometry.computeBoundingSphere();
    this.render();
  }

  render(): void {
    const canvas = this.renderer.domElement;
    const height = canvas.clientHeight;
    for (const [el, camera] of [
      [this.orbitEl, this.perspective],
      [this.sideEl, this.side],
    ] as const) {
      const { clientWidth: w, clientHeight: h } = el;
      if (w === 0 || h === 0) continue;
      // Viewport in CSS pixels from the canvas's bottom-left corner.
      const x = el.offsetLeft - canvas.offsetLeft;
      const y = height - (el.offsetTop - canvas.offsetTop) - h;
      this.renderer.setViewport(x, y, w, h);
      this.renderer.setScissor(x, y, w, h);
      this.renderer.render(this.scene, camera);
    }
  }

  private resize(): void {
    // The canvas covers both sections (side by side in the grid).
    const [a, b] = [this.orbitEl, this.sideEl];
    const canvas = this.renderer.domElement;
    const width = b.offsetLeft + b.clientWidth - a.offsetLeft;
    const height = Math.max(a.clientHeight, b.clientHeight);
    if (width <= 0 || height <= 0) return;
    Object.assign(canvas.style, { left: `${a.offsetLeft}px`, top: `${a.offsetTop}px`, width: `${width}px`, height: `${height}px` });
    this.renderer.setSize(width, height, false);
    [a, b].forEach((el, k) => {
      const { clientWidth: w, clientHeight: h } = el;
      if (w === 0 || h === 0) return;
      if (k === 0) {
        this.perspective.aspect = w / h;
        this.perspective.updateProjectionMatrix();
      } else {
        const a = w / h;
        const b = this.bounds;
        // Half the height shown, m: the bounds' x–y extent with a margin, at least 20 cm.
        const half = b ? Math.max(0.2, 0.6 * Math.max(b.max.y - b.min.y, (b.max.x - b.min.x) / a)) : 1;
        const cx = b ? 0.5 * (b.min.x + b.max.x) : 0;
        const cy = b ? 0.5 * (b.min.y + b.max.y) : 0.8;
        Object.assign(this.side, { left: cx - half * a, right: cx + half * a, top: cy + half, bottom: cy - half });
        this.side.updateProjectionMatrix();
        this.drawGrid(w, h);
      }
    });
    if (this.bounds) {
      const radius = Math.max(0.1, 0.5 * new THREE.Vector3().subVectors(this.bounds.max, this.bounds.min).length());
      const direction = new THREE.Vector3().subVectors(this.perspective.position, this.controls.target).normalize();
      this.perspective.position.copy(this.controls.target).addScaledVector(direction, this.distanceFor(radius));
    }
    this.render();
  }

  /** The side view's grid: a line every GRID_CM (every 2·GRID_CM when lines would crowd), labelled
   * in cm from the root, anterior to the right and up; the axes' names at the edges. */
  private drawGrid(w: number, h: number): void {
    const ratio = devicePixelRatio;
    this.grid.width = Math.round(w * ratio);
    this.grid.height = Math.round(h * ratio);
    const ctx = this.grid.getContext('2d');
    if (!ctx) return;
    ctx.scale(ratio, ratio);
    const cam = this.side;
    const root = this.bounds?.root ?? new THREE.Vector3();
    const px = (x: number) => ((x - cam.left) / (cam.right - cam.left)) * w;
    const py = (y: number) => ((cam.top - y) / (cam.top - cam.bottom)) * h;
    const pixelsPerCm = h / (100 * (cam.top - cam.bottom));
    const stepCm = GRID_CM * (pixelsPerCm * GRID_CM < 28 ? 2 : 1);
    ctx.font = '11px sans-serif';
    ctx.lineWidth = 1;
    const line = (x0: number, y0: number, x1: number, y1: number, zero: boolean) => {
      ctx.strokeStyle = zero ? 'rgba(60, 66, 78, 0.55)' : 'rgba(60, 66, 78, 0.16)';
      ctx.beginPath();
      ctx.moveTo(x0, y0);
      ctx.lineTo(x1, y1);
      ctx.stroke();
    };
    ctx.fillStyle = '#4a525c';
    const cm = (m: number) => Math.round(100 * m);
    for (let c = Math.ceil(cm(cam.left - root.x) / stepCm) * stepCm; c <= cm(cam.right - root.x); c += stepCm) {
      const x = px(root.x + c / 100);
      line(x, 0, x, h, c === 0);
      ctx.fillText(String(c), x + 2, h - 4);
    }
    for (let c = Math.ceil(cm(cam.bottom - root.y) / stepCm) * stepCm; c <= cm(cam.top - root.y); c += stepCm) {
      const y = py(root.y + c / 100);
      line(0, y, w, y, c === 0);
      // (The view's caption is in the top left corner.)
      if (y > 28) ctx.fillText(String(c), 3, y - 2);
    }
    ctx.fillStyle = '#111';
    ctx.textAlign = 'right';
    ctx.fillText('anterior (x), cm →', w - 6, h - 16);
    ctx.fillText('up (y), cm ↑', w - 6, 14);
  }
}
