// The module drawn as its 35 × 35 mm board with the sensor axes, turned by its orientation.
import * as THREE from 'three';
import { AXIS_COLOURS_HEX } from './axis-colours';
import { newRenderer } from './webgl-renderer';

/** three.js world is y-up: x = east, y = up, z = south. ENU → three is −90° about x. */
const ENU_TO_THREE = new THREE.Quaternion().setFromAxisAngle(new THREE.Vector3(1, 0, 0), -Math.PI / 2);

const BOARD_MM = 35;
const BOARD_THICKNESS_MM = 1.6;

export class BoardView {
  private readonly renderer: THREE.WebGLRenderer;
  private readonly scene = new THREE.Scene();
  private readonly camera = new THREE.PerspectiveCamera(40, 1, 1, 1000);
  /** Children are in sensor coordinates (mm). */
  private readonly module = new THREE.Group();
  private readonly sensorToEnu = new THREE.Quaternion();

  constructor(private readonly container: HTMLElement) {
    this.renderer = newRenderer();
    container.appendChild(this.renderer.domElement);
    this.scene.background = new THREE.Color(0xf4f5f7);
    this.camera.position.set(70, 55, 90);
    this.camera.lookAt(0, 0, 0);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x667788, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.5);
    sun.position.set(40, 100, 60);
    this.scene.add(sun);
    this.scene.add(this.earthGrid());
    this.buildModule();
    this.scene.add(this.module);
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  /** Set the orientation [w, x, y, z], sensor-to-ENU, and draw. */
  setOrientation(w: number, x: number, y: number, z: number): void {
    this.sensorToEnu.set(x, y, z, w);
    this.module.quaternion.copy(ENU_TO_THREE).multiply(this.sensorToEnu);
    this.render();
  }

  render(): void {
    this.renderer.render(this.scene, this.camera);
  }

  private resize(): void {
    const { clientWidth: w, clientHeight: h } = this.container;
    if (w === 0 || h === 0) return;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  private buildModule(): void {
    const board = new THREE.Mesh(
      new THREE.BoxGeometry(BOARD_MM, BOARD_MM, BOARD_THICKNESS_MM),
      new THREE.MeshStandardMaterial({ color: 0x1f6b45, roughness: 0.6 }),
    );
    const chip = new THREE.Mesh(new THREE.BoxGeometry(4, 4, 1), new THREE.MeshStandardMaterial({ color: 0x222222 }));
    chip.position.set(0, 0, BOARD_THICKNESS_MM / 2 + 0.5);
    // A notch marks the +x edge so the pose reads even without the arrows.
    const notch = new THREE.Mesh(new THREE.BoxGeometry(3, 8, 2), new THREE.MeshStandardMaterial({ color: 0xd9b650 }));
    notch.position.set(BOARD_MM / 2 - 2, 0, BOARD_THICKNESS_MM / 2 + 1);
    this.module.add(board, chip, notch);
    const axes: [THREE.Vector3, number][] = [
      [new THREE.Vector3(1, 0, 0), AXIS_COLOURS_HEX[0]],
      [new THREE.Vector3(0, 1, 0), AXIS_COLOURS_HEX[1]],
      [new THREE.Vector3(0, 0, 1), AXIS_COLOURS_HEX[2]],
    ];
    for (const [dir, color] of axes) {
      this.module.add(new THREE.ArrowHelper(dir, new THREE.Vector3(0, 0, 0), 32, color, 6, 4));
    }
  }

  private earthGrid(): THREE.Object3D {
    const group = new THREE.Group();
    const grid = new THREE.GridHelper(160, 16, 0x9aa3ad, 0xd5d9de);
    grid.position.y = -30;
    group.add(grid);
    // North marker on the grid (ENU +y = three −z).
    const north = new THREE.ArrowHelper(new THREE.Vector3(0, 0, -1), new THREE.Vector3(0, -30, 0), 60, 0x555555, 8, 5);
    group.add(north);
    return group;
  }
}
