// Time-series plots beside the 3D view, with a cursor at the playback time.

import uPlot from "uplot";
import "uplot/dist/uPlot.min.css";

import type { Series } from "./data";

interface PlotSpec {
  title: string;
  series: { label: string; values: (s: Series) => number[]; stroke: string; dash?: number[] }[];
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
    title: "attitude [rad]",
    series: [
      { label: "phi", values: (s) => s.phi, stroke: "#bf616a" },
      { label: "theta", values: (s) => s.theta, stroke: "#2e7d32" },
      { label: "psi", values: (s) => s.psi, stroke: "#3b6ea5" },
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

  constructor(private root: HTMLElement) {}

  /** (Re)draws every plot from `series`. */
  setData(series: Series): void {
    const width = Math.max(this.root.clientWidth - 16, 200);
    const step = Math.ceil(series.length / MAX_POINTS);
    const data = (spec: PlotSpec) =>
      [thin(series.time, step), ...spec.series.map((p) => thin(p.values(series), step))] as uPlot.AlignedData;
    if (this.plots.length === 0) {
      for (const spec of SPECS) {
        const options: uPlot.Options = {
          title: spec.title,
          width,
          height: 190,
          scales: { x: { time: false } },
          series: [{ label: "t [s]" }, ...spec.series.map((p) => ({ label: p.label, stroke: p.stroke, dash: p.dash, width: 1.2 }))],
        };
        const u = new uPlot(options, data(spec), this.root);
        // The playback cursor is a line over the plot, moved without redrawing the data.
        const line = document.createElement("div");
        line.style.cssText = "position:absolute;top:0;bottom:0;width:2px;background:#d08770;pointer-events:none;left:0;will-change:transform";
        u.over.appendChild(line);
        this.plots.push(u);
        this.cursors.push(line);
      }
    } else {
      this.plots.forEach((u, k) => u.setData(data(SPECS[k])));
    }
  }

  /** Moves the playback cursor to time t. */
  setCursor(t: number): void {
    this.plots.forEach((u, k) => {
      this.cursors[k].style.transform = `translateX(${u.valToPos(t, "x")}px)`;
    });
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
