import type { Page } from 'playwright-core';
import type { DeviceBridge } from './harness.mjs';

export const ROCK_HZ: number;
export function rockAmplitudeDeg(peakRateDps: number): number;
export const FACING_DEG: number;
/** Sensor-to-NWU poses of the arm, forearm and hand modules in the reference pose. */
export const ARM_POSES: number[][];
export function simCommandAcked(url: string, opcode: number, args: Uint8Array): Promise<void>;
/** Resolves with when the commands were sent (Date.now(), ms). */
export function simCommandTogether(urls: string[], opcode: number, args: Uint8Array): Promise<number>;
/** Rock these modules in phase for whole periods, then hold them still in their arm poses. */
export function rockTogether(bridges: { url: string }[], indices: number[], peakRateDps: number, periods?: number): Promise<void>;
export function rock(url: string, peakRateDps: number): Promise<void>;
/** Three QEMU modules (board ids 1–3: arm, forearm, hand), held still in their arm poses. */
export function startArmModules(): Promise<DeviceBridge[]>;
/** The live limb readout's nine angles ("elbow flexion" → degrees). */
export function readoutAngles(page: Page): Promise<Record<string, number>>;
/** Largest |angle| of each readout angle over `ms`; `derived` adds angles to each reading. */
export function readoutExtremes(
  page: Page,
  ms: number,
  derived?: (angles: Record<string, number>) => Record<string, number>,
): Promise<Record<string, number>>;
export function poseArm(bridges: { url: string }[]): Promise<undefined[]>;
export function alignLiveArm(page: Page, bridges: { url: string }[]): Promise<void>;
/** The crate's simulated arm session as three module logs (arm, forearm, hand) of `durationS`. */
export function simulatedArmLogs(out: string, durationS: number): Buffer[];
