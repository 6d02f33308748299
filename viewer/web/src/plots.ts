// Time-series plots beside the 3D view, with a cursor at the playback time.

import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";

import type { Series } from "./data";

const deg = (r: number) => (r * 180) / Math.PI;

interface PlotSpec {
  title: string;
  series: { label: string; values: (s: Series) => number[]; stroke: string; dash?: number[]; scale?: string }[];
  /** Y axes other than the one default axis: each on its scale, left or right. */
  axes?: { scale: string; side: "left" | "right"; label: string }[];
}

const SPECS: PlotSpec[] = [
  {
    title: "position [m]",
    series: [
      { label: "x", values: (s) => s.x, stroke: "#bf616a" },
      { label: "x_ref", values: (s) => s.ref[0], stroke: "#bf616a", dash: [4, 4] },
      { label: "y", values: (s) => s.y, stroke: "#2e7d32" },
      { label: "y_ref", values: (s) => s.ref[1], stroke: "#2e7d32", dash: [4, 4] },
      { label: "z", values: (s) => s.z, stroke: "#3b6ea5" },
      { label: "z_ref", values: (s) => s.ref[2], stroke: "#3b6ea5", dash: [4, 4] },
    ],
  },
  {
    // Degrees, as the HUD reads them.
    title: "attitude [deg]",
    series: [
      { label: "phi", values: (s) => s.phi.map(deg), stroke: "#bf616a" },
      { label: "theta", values: (s) => s.theta.map(deg), stroke: "#2e7d32" },
      { label: "psi", values: (s) => s.psi.map(deg), stroke: "#3b6ea5" },
    ],
  },
  {
    title: "rotor speeds [rad/s]",
    series: [1, 2, 3, 4].map((i) => ({
      label: `omega[${i}]`,
      values: (s: Series) => s.omega[i - 1],
      stroke: ["#4c9be8", "#1f5fa8", "#e8a04c", "#a8661f"][i - 1],
    })),
  },
];

/** The plant's rotor thrusts, when the data has them. */
const THRUST_PLOT: PlotSpec = {
  title: "rotor thrust [N]",
  series: [1, 2, 3, 4].map((i) => ({
    label: `thrust[${i}]`,
    values: (s: Series) => s.thrustValues[i - 1],
    stroke: ["#4c9be8", "#1f5fa8", "#e8a04c", "#a8661f"][i - 1],
  })),
};

/** The battery, when there is one: voltage on the left axis, current and state of charge
 * (in %) on the right. */
const BATTERY_PLOT: PlotSpec = {
  title: "battery: V (left), A and % (right)",
  series: [
    { label: "voltage [V]", values: (s) => s.batteryValues[0], stroke: "#b48ead", scale: "V" },
    { label: "current [A]", values: (s) => s.batteryValues[1], stroke: "#d08770", scale: "A" },
    { label: "soc [%]", values: (s) => s.batteryValues[2].map((x) => 100 * x), stroke: "#2e7d32", scale: "A" },
  ],
  axes: [
    { scale: "V", side: "left", label: "V" },
    { scale: "A", side: "right", label: "A, %" },
  ],
};

/** The plots for `series`: the three of every run, then thrust and battery when it has them. */
function specsFor(series: Series): PlotSpec[] {
  return [...SPECS, ...(series.thrust ? [THRUST_PLOT] : []), ...(series.battery ? [BATTERY_PLOT] : [])];
}

/** Points per plotted series: a 460-pixel plot shows no more, and fewer keep redraws cheap. */
const MAX_POINTS = 4000;

function thin(values: number[], step: number): number[] {
  if (step <= 1) return values;
  const out: number[] = [];
  for (let i = 0; i < values.length; i += step) out.push(values[i]);
  if ((values.length - 1) % step !== 0) out.push(values[values.length - 1]);
  return out;
}

export class Plots {
  private plots: uPlot[] = [];
  private cursors: HTMLDivElement[] = [];
  private times: number[] = [];
  /** The plots drawn, in order (three, and thrust and battery when there are). */
  private specs: PlotSpec[] = [];

  /** `seek` hears the time of a click on a plot. */
  constructor(
    private root: HTMLElement,
    private seek: (t: number) => void = () => {},
  ) {}

  /** The plots fill the column's height, between 80 and 190 px each. */
  private height(): number {
    const n = Math.max(this.specs.length, 3);
    const h = (this.root.clientHeight - n * 75) / n;
    return Math.round(Math.min(190, Math.max(80, h)));
  }

  /** Sizes the plots so that, titles and legends included, they fit the column. */
  private fit(width: number): void {
    const available = this.root.clientHeight;
    const drawn = this.plots.reduce((sum, u) => sum + u.height, 0);
    const used = this.plots.reduce((sum, u) => sum + u.root.getBoundingClientRect().height, 0);
    const extra = used - drawn;
    const h = Math.round(Math.min(190, Math.max(80, (available - extra - 4) / this.plots.length)));
    // Within a few pixels is fitting: no redraw for rounding.
    if (this.plots.every((u) => Math.abs(u.height - h) <= 2 && u.width === width)) return;
    this.plots.forEach((u) => {
      if (u.height !== h || u.width !== width) u.setSize({ width, height: h });
    });
  }

  /** (Re)draws every plot from `series`. */
  setData(series: Series): void {
    const width = Math.max(this.root.clientWidth - 16, 200);
    const step = Math.ceil(series.length / MAX_POINTS);
    this.times = thin(series.time, step);
    // A missing reference is NaN, which uPlot cannot scale: null is a gap to it.
    const gaps = (v: number[]) => v.map((x) => (Number.isFinite(x) ? x : null));
    const data = (spec: PlotSpec) =>
      [this.times, ...spec.series.map((p) => gaps(thin(p.values(series), step)))] as uPlot.AlignedData;
    const specs = specsFor(series);
    // Live, thrust or a battery can appear (or, when the run starts over, go): plots anew.
    if (specs.length !== this.specs.length || specs.some((p, k) => p !== this.specs[k])) {
      this.plots.forEach((u) => u.destroy());
      this.plots = [];
      this.cursors = [];
    }
    this.specs = specs;
    if (this.plots.length === 0) {
      for (const spec of specs) {
        const options: uPlot.Options = {
          title: spec.title,
          width,
          height: this.height(),
          scales: { x: { time: false }, ...Object.fromEntries((spec.axes ?? []).map((a) => [a.scale, {}])) },
          series: [
            { label: "t [s]" },
            ...spec.series.map((p) => ({ label: p.label, stroke: p.stroke, dash: p.dash, width: 1.2, scale: p.scale })),
          ],
        };
        if (spec.axes) {
          options.axes = [
            {},
            ...spec.axes.map((a) => ({ scale: a.scale, side: a.side === "left" ? 3 : 1, label: a.label, grid: { show: a.side === "left" } })),
          ];
        }
        const u = new uPlot(options, data(spec), this.root);
        // The playback cursor is a line over the plot, moved without redrawing the data.
        const line = document.createElement("div");
        line.style.cssText = "position:absolute;top:0;bottom:0;width:2px;background:#d08770;pointer-events:none;left:0;will-change:transform";
        u.over.appendChild(line);
        // A click on a plot seeks there.
        u.over.addEventListener("click", (e) => this.seek(u.posToVal(e.offsetX, "x")));
        this.plots.push(u);
        this.cursors.push(line);
      }
    } else {
      this.plots.forEach((u, k) => u.setData(data(specs[k])));
    }
    this.fit(width);
  }

  /** Moves the playback cursor to time t. */
  setCursor(t: number): void {
    this.plots.forEach((u, k) => {
      this.cursors[k].style.transform = `translateX(${u.valToPos(t, "x")}px)`;
    });
  }

  /** Shows the values at time t in the plots' legends, without hovering. */
  showValuesAt(t: number): void {
    const ts = this.times;
    if (!ts.length) return;
    let lo = 0;
    let hi = ts.length - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid;
      else hi = mid;
    }
    const idx = Math.abs(ts[hi] - t) < Math.abs(ts[lo] - t) ? hi : lo;
    this.plots.forEach((u) => u.setLegend({ idx }));
    // The legends' values change their height: keep the plots fitting the column.
    if (this.plots.length) this.fit(this.plots[0].width);
  }

  /** The legends' text (for tests). */
  legendText(): string[] {
    return this.plots.map((u) => u.root.querySelector(".u-legend")?.textContent ?? "");
  }

  /** The plots' titles (for tests). */
  titles(): string[] {
    return this.plots.map((u) => u.root.querySelector(".u-title")?.textContent ?? "");
  }

  /** The first value of the first series of plot k (for tests). */
  firstValue(k: number): number {
    return (this.plots[k].data[1] as number[])[0];
  }

  /** Where each cursor stands, as a time (for tests). */
  cursorTimes(): number[] {
    return this.plots.map((u, k) => {
      const m = /translateX\(([-0-9.e]+)px\)/.exec(this.cursors[k].style.transform);
      return m ? u.posToVal(Number(m[1]), "x") : NaN;
    });
  }

  /** How many points each plot holds (for tests). */
  pointCounts(): number[] {
    return this.plots.map((u) => u.data[0].length);
  }
}
