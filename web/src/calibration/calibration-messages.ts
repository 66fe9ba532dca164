// Messages between the calibration wizard (UI thread) and its worker, which runs wasm-fusion's
// calibration fits (the package built with the feature calibration-api). Samples are raw counts,
// `x, y, z` interleaved.

/** Scale factors of a module's counts (from its DEVICE_INFO). */
export interface CountScales {
  /** Counts per g. */
  rawPerG: number;
  /** rad/s per gyroscope count. */
  radSPerRaw: number;
}

/** Samples of one accelerometer position or still pose, as captured. */
export interface PositionBlock {
  /** One of the six faces (index into positionNames()), −1 for a pose in any orientation. */
  position: number;
  t: Float64Array;
  acc: Float64Array;
}

/** The calibration worker's requests (`shared/worker-protocol.ts`). */
export interface CalibrationProtocol {
  /** Gyroscope offset and σ from samples at rest. */
  gyro: { request: { gyr: Float64Array; scales: CountScales }; answer: GyroResult };
  /** The gyroscope's sensitivity/misalignment matrix G from the turns between the still poses
   * (kept with the gyroscope's offset fit, so the block carries it): the raw gyroscope samples
   * of the whole step and their times, and for each turn its sample range and the raw
   * accelerometer means of the poses before and after (the worker calibrates them with the
   * accelerometer fit). Needs the gyroscope offset and the accelerometer fit first. */
  'gyro-gain': {
    request: {
      t: Float64Array;
      gyr: Float64Array;
      turns: { from: number; to: number; accBefore: number[]; accAfter: number[] }[];
      /** The still poses' samples (first, one past the last): the offset left after the start-up is taken from them. */
      still: { from: number; to: number }[];
    };
    answer: GyroGainResult;
  };
  /** Static windows of a stretch of accelerometer samples, and their positions. */
  windows: { request: { t: Float64Array; acc: Float64Array; scales: CountScales }; answer: WindowsResult };
  /** The accelerometer fit over the captured blocks: the norm fit over still poses (12 or more),
   * or the six-face fit when `sixFace` (blocks of the six faces). */
  accel: { request: { blocks: PositionBlock[]; scales: CountScales; sixFace?: boolean }; answer: AccelResult };
  /** Which of the target directions (faces, corners) no pose (mean readings, 3 each) is near. */
  'pose-coverage': { request: { means: number[] }; answer: PoseCoverage };
  /** The ellipsoid fit over the collected magnetometer points (and their coverage either way). */
  mag: { request: { mag: Float64Array }; answer: MagResult };
  /** The module's calibration block from the latest fits, with `current` (the block in force)
   * for the sensors not calibrated, and the calibration set JSON. */
  block: { request: { serial: string; ranges: SensorRanges; current: number[]; currentFlags: number }; answer: BlockResult };
  /** The same from a calibration set JSON (import). */
  import: { request: { json: string; current: number[]; currentFlags: number }; answer: BlockResult };
  /** Calibrate from a recorded log file (bytes of an SD or live recording). */
  log: { request: { bytes: ArrayBuffer; nodeId: number | null }; answer: LogResult };
  /** The middles of the coverage cells (unit vectors, `x, y, z` interleaved). */
  'cell-centres': { request: Record<string, never>; answer: Float64Array };
  /** Forget one sensor's fit (the user skipped it: the module keeps its own). */
  forget: { request: { sensor: 'gyro' | 'accel' | 'mag' }; answer: null };
  /** Forget the fits. */
  reset: { request: Record<string, never>; answer: null };
}

export interface SensorRanges {
  accG?: number;
  gyrDps?: number;
  magGauss?: number;
}

export interface GyroResult {
  offset: number[];
  sigma: number[];
  driftRadS: number;
}

export interface GyroGainResult {
  /** G, row-major. */
  gain: number[];
  /** Each raw axis's sensitivity error, %, and misalignment from the accelerometer's axis, °. */
  sensitivityPct: number[];
  misalignmentDeg: number[];
  /** RMS gravity-direction residual over the turns, °: nominal gains, and with G. */
  residualBeforeDeg: number;
  residualAfterDeg: number;
  turns: number;
}

export interface WindowsResult {
  /** start, end (one past the last sample), position index (−1 tilted), tilt (°). */
  windows: { start: number; end: number; position: number; tiltDeg: number }[];
  /** Names of the positions the indices refer to ("Z up", "Z down", "Y up", …). */
  names: string[];
}

export interface PoseCoverage {
  /** Names of the directions not covered ("Z up", "corner +x +y −z up"), faces first. */
  missing: string[];
  /** The same as unit vectors in sensor axes. */
  missingDirections: [number, number, number][];
}

export interface AccelResult {
  method: 'poses' | 'six-face';
  matrix: number[];
  sigmaG: number[];
  residualRmsMg: number;
  maxMagnitudeErrorMg: number;
  windowsUsed: number;
  warnings: string[];
  /** Largest | |a| − 1 g | over the poses used, % of 1 g: nominal scale, and calibrated. */
  gErrorBeforePct: number;
  gErrorAfterPct: number;
  /** The worst | |a| − 1 g | over all directions, %: for the norm fit the larger of the poses'
   * and the fit's predicted worst (3σ of its uncertainty); for the six-face fit the poses'. */
  worstPct: number;
  /** Where that worst is (unit vector, sensor axes), for the norm fit. */
  worstDirection?: number[];
  /** |calibrated mean| − 1 g of every pose, mg (norm fit). */
  residualsMg?: number[];
  /** Poses left out as outliers (indices into the blocks). */
  outliers?: number[];
  /** Directions no pose is near (names). */
  missingDirections?: string[];
  /** Unit mean readings of the poses used, to check the module later in a pose not used. */
  poseDirections?: number[][];
}

export interface MagFit {
  hardIron: number[];
  softIron: number[];
  field: number;
  model: string;
  fitErrorPct: number;
  spreadBeforePct: number;
  spreadAfterPct: number;
  coveragePct: number;
  hardIronPctOfField: number;
  pointsUsed: number;
  outliersRemoved: number;
  warnings: string[];
  /** The points calibrated (unit sphere), for drawing. */
  calibrated: Float64Array;
}

export interface MagResult {
  fit?: MagFit;
  /** Why there is no fit (the guidance to show). */
  error?: string;
  /** 1 per sphere cell holding a direction (of the calibrated points, or of the points about
   * their mean before a fit exists). */
  cells: Uint8Array;
}

export interface BlockResult {
  /** The 42 coefficients in CAL_SET's wire order (format 2's: G last), and its flags. */
  coefficients: number[];
  flags: number;
  json: string;
  /** Which sensors the set calibrates: accelerometer, gyroscope, magnetometer. */
  sections: boolean[];
  deviceId: string;
}

export interface LogResult {
  serial: string;
  nodeId: number;
  samples: number;
  scales: CountScales;
  gyro?: GyroResult;
  accel?: AccelResult;
  mag: MagResult;
  /** One line per sensor that could not be calibrated from the log, saying why. */
  problems: string[];
}
