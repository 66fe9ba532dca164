// The one colour convention for x, y, z across the app: every plot's lines (Recordings, Live,
// Limbs), the board's axis arrows (Recordings, Live, Calibrate) and the legends that name them.
// Red, green, blue for x, y, z as in three.js and most 3D tools; yaw, pitch, roll take the colours
// of the axes they turn about in the ENU frame (z, y, x).

/** x, y, z as CSS colours. */
export const AXIS_COLOURS = ['#d62728', '#2ca02c', '#1f77b4'] as const;

/** x, y, z as three.js colour numbers (the same colours). */
export const AXIS_COLOURS_HEX = AXIS_COLOURS.map((c) => Number.parseInt(c.slice(1), 16));

/** The colour of a plotted component by its name: x, y, z, or yaw (about z), pitch (y), roll (x). */
export function componentColour(name: string): string {
  const k = { x: 0, y: 1, z: 2, roll: 0, pitch: 1, yaw: 2 }[name];
  return k === undefined ? '#555' : AXIS_COLOURS[k];
}

/** uPlot's legend for plots of a few named components: the names with their colours, not the
 * values under the cursor (one line, so the plot keeps its height). */
export const COMPONENT_LEGEND = { show: true, live: false } as const;
