// Time series the viewer plays: from `/api/replay` (a results CSV, decoded by the server)
// or accumulated from the live stream.

import type { Track } from "./world";

export interface Frame {
  time: number;
  position: [number, number, number];
  attitude: [number, number, number];
  omega: [number, number, number, number];
  reference?: [number, number, number, number]; // x_ref, y_ref, z_ref, psi_ref
  /** A state estimate flown beside the truth (an Ekf's outputs), when the results have one. */
  estimate?: { position: [number, number, number]; attitude: [number, number, number] };
  /** The wind velocity at the vehicle (inertial, m/s), when the results have it. */
  wind?: [number, number, number];
  /** Live, a system of several: every vehicle's x, y, z, phi, theta, psi. */
  vehicles?: number[][];
}

export class Series {
  time: number[] = [];
  x: number[] = [];
  y: number[] = [];
  z: number[] = [];
  phi: number[] = [];
  theta: number[] = [];
  psi: number[] = [];
  omega: number[][] = [[], [], [], []];
  ref: number[][] = [[], [], [], []];
  hasReference = false;
  /** est_x … est_psi, when the results carry an estimate. */
  est: number[][] | null = null;
  wind: number[][] | null = null;

  get length(): number {
    return this.time.length;
  }

  get duration(): number {
    return this.length ? this.time[this.length - 1] - this.time[0] : 0;
  }

  push(f: Frame): void {
    // Live data can repeat or go back (a master restarting): start over on a time jump back.
    if (this.length && f.time < this.time[this.length - 1]) this.clear();
    this.time.push(f.time);
    this.x.push(f.position[0]);
    this.y.push(f.position[1]);
    this.z.push(f.position[2]);
    this.phi.push(f.attitude[0]);
    this.theta.push(f.attitude[1]);
    this.psi.push(f.attitude[2]);
    f.omega.forEach((w, i) => this.omega[i].push(w));
    if (f.reference) {
      this.hasReference = true;
      f.reference.forEach((r, i) => this.ref[i].push(r));
    } else {
      this.ref.forEach((r) => r.push(NaN));
    }
  }

  clear(): void {
    const empty = new Series();
    Object.assign(this, empty);
  }

  /** Index of the last sample at or before t (0 before the first). */
  indexAt(t: number): number {
    const ts = this.time;
    if (!ts.length || t <= ts[0]) return 0;
    if (t >= ts[ts.length - 1]) return ts.length - 1;
    let lo = 0;
    let hi = ts.length - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (ts[mid] <= t) lo = mid;
      else hi = mid;
    }
    return lo;
  }

  /** The sample at or before t and how far t is towards the next one (0 … 1). */
  between(t: number): [number, number] {
    const i = this.indexAt(t);
    const j = Math.min(i + 1, this.length - 1);
    const span = this.time[j] - this.time[i];
    return [i, span > 0 ? Math.min(Math.max((t - this.time[i]) / span, 0), 1) : 0];
  }

  /** The frame at time t, linearly interpolated between samples. */
  frameAt(t: number): Frame {
    const [i, a] = this.between(t);
    const j = Math.min(i + 1, this.length - 1);
    const span = this.time[j] - this.time[i];
    const lerp = (v: number[]) => v[i] + (v[j] - v[i]) * a;
    const frame: Frame = {
      time: this.length ? this.time[i] + span * a : 0,
      position: [lerp(this.x), lerp(this.y), lerp(this.z)],
      attitude: [lerp(this.phi), lerp(this.theta), lerp(this.psi)],
      omega: [0, 1, 2, 3].map((k) => lerp(this.omega[k])) as Frame["omega"],
    };
    if (this.hasReference) frame.reference = [0, 1, 2, 3].map((k) => lerp(this.ref[k])) as Frame["reference"];
    if (this.est) {
      const e = this.est.map(lerp);
      frame.estimate = { position: [e[0], e[1], e[2]], attitude: [e[3], e[4], e[5]] };
    }
    if (this.wind) frame.wind = this.wind.map(lerp) as Frame["wind"];
    return frame;
  }

  /** The vehicles of a system of several (`v<i>.*` columns), named as `names`. */
  static tracks(c: Record<string, number[]>, names: string[]): Track[] {
    // Columns that come together or not at all: null when one is missing (or none is there).
    const all = (cols: (number[] | undefined)[]) => (cols.length && cols.every((v) => v) ? (cols as number[][]) : null);
    return names
      .map((name, i) => {
        const col = (n: string) => c[`v${i}.${n}`];
        return {
          name,
          x: col("x"),
          y: col("y"),
          z: col("z"),
          phi: col("phi"),
          theta: col("theta"),
          psi: col("psi"),
          collision: col("collision") ?? null,
          clearance: col("clearance") ?? null,
          crashed: col("crashed") ?? null,
          reference: all(["x_ref", "y_ref", "z_ref"].map(col)),
          correction: all(["correction_x", "correction_y", "correction_z"].map(col)),
          avoiding: col("avoiding") ?? null,
          rays: all([1, 2, 3, 4, 5, 6, 7, 8].map((j) => col(`ray${j}`)).filter((r) => r)),
        };
      })
      .filter((t) => t.x && t.y && t.z && t.phi && t.theta && t.psi);
  }

  /** Tracks for `names` that live frames fill (`pushPoses`): poses only. */
  static emptyTracks(names: string[]): Track[] {
    return names.map((name) => ({
      name, x: [], y: [], z: [], phi: [], theta: [], psi: [],
      collision: null, clearance: null, crashed: null, reference: null, correction: null, avoiding: null, rays: null,
    }));
  }

  /** One live frame's poses (x, y, z, phi, theta, psi per vehicle) onto `tracks`. */
  static pushPoses(tracks: Track[], poses: number[][]): void {
    tracks.forEach((t, k) => {
      const p = poses[k] ?? [NaN, NaN, NaN, NaN, NaN, NaN];
      [t.x, t.y, t.z, t.phi, t.theta, t.psi].forEach((v, j) => v.push(p[j]));
    });
  }

  static fromColumns(c: Record<string, number[]>): Series {
    const s = new Series();
    s.time = c.time;
    s.x = c.x;
    s.y = c.y;
    s.z = c.z;
    s.phi = c.phi;
    s.theta = c.theta;
    s.psi = c.psi;
    s.omega = [1, 2, 3, 4].map((i) => c[`omega${i}`] ?? c.time.map(() => 0));
    s.hasReference = "x_ref" in c;
    s.ref = ["x_ref", "y_ref", "z_ref", "psi_ref"].map((k) => c[k] ?? c.time.map(() => NaN));
    const est = ["est_x", "est_y", "est_z", "est_phi", "est_theta", "est_psi"];
    if (est.every((k) => k in c)) s.est = est.map((k) => c[k]);
    const wind = ["wind_x", "wind_y", "wind_z"];
    if (wind.every((k) => k in c)) s.wind = wind.map((k) => c[k]);
    return s;
  }
}
