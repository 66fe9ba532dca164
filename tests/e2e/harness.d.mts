import type { BrowserContext, Page } from 'playwright-core';
import type { Plugin, PreviewServer, ViteDevServer } from 'vite';
import type { DeviceBridge } from '../../firmware/qemu/device-bridge.mjs';

export type { DeviceBridge };

export const SCREENSHOT_DIR: string;

export interface App {
  /** The dev server, or `vite preview` of a build (undefined for a server of the test's own). */
  readonly server: ViteDevServer | PreviewServer | undefined;
  context: BrowserContext;
  page: Page;
  /** The page opened (origin, base path, path). */
  url: string;
  /** http://127.0.0.1:port */
  origin: string;
  consoleErrors: string[];
  /** CSP violations and requests to other origins since the last call. */
  takePolicyProblems(): string[];
  /** Stop serving: only what the browser keeps (the service worker's cache) still loads. */
  stopServer(): Promise<void>;
  /** Serve the build in `outDir` at the same origin, as a new deployment. */
  serveBuild(outDir: string): Promise<void>;
  /** Closes the browser and the server; throws when a policy problem is left unchecked. */
  close(): Promise<void>;
}

/** The apps open now. */
export const openApps: Set<App>;

/** The app in headless Chromium, from the dev server; with `build`, the production build in
 * `outDir` (made by `buildApp` with the same base) served by `vite preview`; with `served`, from
 * a server the test runs at `origin` (http://127.0.0.1:port). `path` is relative to the base;
 * `beforeLoad` runs before the page opens. */
export function openApp(
  path?: string,
  options?: {
    build?: { outDir: string; base?: string };
    served?: { origin: string; base: string };
    beforeLoad?: (context: BrowserContext) => Promise<void>;
  },
): Promise<App>;
/** `npm run build` into `outDir` under `base` (default "/"), with `plugins` added. */
export function buildApp(options: { outDir: string; base?: string; plugins?: Plugin[] }): Promise<void>;
export function dropFile(page: Page, name: string, bytes: Uint8Array): Promise<void>;
export function dropFiles(page: Page, files: { name: string; bytes: Uint8Array }[]): Promise<void>;
export function imageDifference(page: Page, a: Buffer, b: Buffer): Promise<number>;

/** A local WebSocket "module" playing `bytes` back in real time over `durationS` from each connection. */
export function startPacedStream(bytes: Uint8Array, durationS: number): Promise<import('ws').WebSocketServer>;

/** Web Serial in the app's pages replaced by one fake port playing `bytes` back over `durationS`
 * from the page itself (works offline); `window.__e2eSerialCalls` logs each `requestPort` and
 * `open` with whether a user gesture was active. Call before the page loads. */
export function fakeSerialPort(
  context: BrowserContext,
  options: { bytes: Uint8Array; durationS: number; granted?: boolean },
): Promise<void>;
/** The log of the fake port's `requestPort` and `open` calls. */
export interface SerialCall {
  call: 'requestPort' | 'open';
  gesture: boolean;
}

/** Send raw link bytes to the device behind the `npm run device` bridge (a second client). */
export function sendToDevice(url: string, bytes: Uint8Array): Promise<void>;

/** Everything the device sends during `ms` milliseconds (raw link bytes). */
export function receiveFromDevice(url: string, ms: number): Promise<Uint8Array>;

/** Opcodes of the test-only commands (simulated-sensor build only). */
export const SIM_OPCODE: { readonly setMotion: 0x80; readonly setPose: 0x82; readonly setErrorModel: 0x83; readonly setClockPpm: 0x84 };
/** sim_set_motion profiles. */
export const SIM_PROFILE: { readonly still: 0; readonly spinZ: 1; readonly rockX: 2; readonly tumble: 3 };
export type SimProfile = keyof typeof SIM_PROFILE | number;
export type Vec3 = readonly [number, number, number] | readonly number[];
/** 3×3, row-major: 9 numbers. */
export type Matrix3 = readonly number[];
export type Quat = readonly [number, number, number, number] | readonly number[];

export interface SimErrorModel {
  /** Accelerometer gain, misalignment, cross-axis (default identity). */
  accMatrix?: Matrix3;
  /** Accelerometer offset, counts. */
  accOffset?: Vec3;
  /** Gyroscope offset, counts. */
  gyrOffset?: Vec3;
  /** Magnetometer soft iron (default identity). */
  magMatrix?: Matrix3;
  /** Magnetometer hard iron, counts. */
  magOffset?: Vec3;
}

/** Arguments of sim_set_motion (0x80): profile and rate, °/s (5 bytes). */
export function simMotionArgs(profile: SimProfile, rateDps?: number): Uint8Array;
export function simClockPpmArgs(ppm: number): Uint8Array;
/** Arguments of sim_set_pose (0x82): quaternion w x y z, sensor-to-NWU (16 bytes). */
export function simPoseArgs(quat: Quat): Uint8Array;
/** Arguments of sim_set_error_model (0x83): raw = M · ideal + offset (108 bytes); omitted parts are ideal. */
export function simErrorModelArgs(model?: SimErrorModel): Uint8Array;
/** Unit quaternion [w, x, y, z] of a rotation by `deg` degrees about `axis`. */
export function quatFromAxisAngle(axis: Vec3, deg: number): [number, number, number, number];

export type PositionName = 'Z up' | 'Z down' | 'Y up' | 'Y down' | 'X up' | 'X down';
/** The paper's six positions as sim_set_pose quaternions (names as wasm-fusion's positionNames()). */
export const SIX_POSES: Readonly<Record<PositionName, [number, number, number, number]>>;
/** What an ideal accelerometer reads in each position, g. */
export const SIX_POSE_READINGS_G: Readonly<Record<PositionName, [number, number, number]>>;

/** The firmware's QEMU image behind the `npm run device` bridge (built first if missing). */
export function startFirmwareBridge(options?: {
  port?: number;
  host?: string;
  icount?: boolean;
  boardId?: number;
  log?: (m: string) => void;
}): Promise<DeviceBridge>;
