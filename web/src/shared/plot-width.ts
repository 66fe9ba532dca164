// uPlot charts are made at a width in pixels; this keeps them at their container's width when the
// window (or the layout around them) changes, so a plot never reaches past the page's edge.
import type uPlot from 'uplot';

/** Margin left beside a plot inside its container's padding, px (room for a scrollbar). */
const MARGIN_PX = 4;
/** Narrowest plot, px. */
export const MIN_PLOT_PX = 300;

/** The width a plot in `container` gets. */
export function plotWidth(container: HTMLElement): number {
  const style = getComputedStyle(container);
  const padding = Number.parseFloat(style.paddingLeft) + Number.parseFloat(style.paddingRight);
  return Math.max(MIN_PLOT_PX, Math.floor(container.clientWidth - padding - MARGIN_PX));
}

/** Resize the plots `plots()` returns to `container`'s width whenever that changes. */
export function followWidth(container: HTMLElement, plots: () => (uPlot | undefined)[]): void {
  let width = container.clientWidth;
  new ResizeObserver(() => {
    if (container.clientWidth === width || container.clientWidth === 0) return;
    width = container.clientWidth;
    for (const p of plots()) p?.setSize({ width: plotWidth(container), height: p.height });
  }).observe(container);
}
