// The magnetometer points a calibration keeps: a module held still adds no information, so a
// point is kept only when it differs from the last kept one by a share of the field; the cloud
// then fills the sphere evenly whatever the rate and however long the user pauses.

/** A new point must differ from the last kept one by this share of the field magnitude. */
const MIN_STEP_OF_FIELD = 0.02;
/** Enough for the fit and the coverage (MotionCal keeps 650); more only slows the drawing. */
export const MAX_MAG_POINTS = 4000;

export class MagPoints {
  private readonly xyz = new Float64Array(MAX_MAG_POINTS * 3);
  private n = 0;
  private last: [number, number, number] | undefined;
  /** Running mean of |m| (raw counts), the scale of the step. */
  private fieldSum = 0;
  private fieldCount = 0;

  get count(): number {
    return this.n;
  }

  get full(): boolean {
    return this.n >= MAX_MAG_POINTS;
  }

  /** Offer one sample (raw counts); returns true when it was kept. */
  add(x: number, y: number, z: number): boolean {
    if (!Number.isFinite(x + y + z) || this.full) return false;
    this.fieldSum += Math.hypot(x, y, z);
    this.fieldCount++;
    const step = MIN_STEP_OF_FIELD * (this.fieldSum / this.fieldCount);
    if (this.last && Math.hypot(x - this.last[0], y - this.last[1], z - this.last[2]) < step) return false;
    this.xyz.set([x, y, z], this.n * 3);
    this.n++;
    this.last = [x, y, z];
    return true;
  }

  /** The kept points, `x, y, z` interleaved (a copy). */
  points(): Float64Array {
    return this.xyz.slice(0, this.n * 3);
  }

  clear(): void {
    this.n = 0;
    this.last = undefined;
    this.fieldSum = this.fieldCount = 0;
  }
}
