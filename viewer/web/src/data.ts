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
  /** Each rotor's thrust along its axis (N): the plant's `thrust[1..4]`, when it has them
   * (live, zeros are "not given"). */
  thrust?: [number, number, number, number];
  /** The battery's voltage (V), current (A) and state of charge (0 … 1), when there is
   * one (voltage > 0; zeros: the battery model is off). */
  battery?: [number, number, number];
  /** The battery's power (W): in a replay whose results have `battery_power`. */
  batteryPower?: number;
}

const ZERO4: [number, number, number, number] = [0, 0, 0, 0];
const ZERO3: [number, number, number] = [0, 0, 0];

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
  /** thrust[1..4] per sample (zeros where a live frame had none); used when `thrustGiven`. */
  thrustValues: number[][] = [[], [], [], []];
  /** The results or frames carry the plant's thrust: not all of it zero. */
  thrustGiven = false;
  /** Battery voltage, current and state of charge per sample (zeros where none). */
  batteryValues: number[][] = [[], [], []];
  /** battery_power, when the results have it (replay). */
  batteryPower: number[] | null = null;
  /** There is a battery: its voltage is > 0 somewhere in the run (or in a live frame so far). */
  hasBattery = false;

  /** The thrusts, when given. */
  get thrust(): number[][] | null {
    return this.thrustGiven ? this.thrustValues : null;
  }

  /** Voltage, current, state of charge, when there is a battery. */
  get battery(): number[][] | null {
    return this.hasBattery ? this.batteryValues : null;
  }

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
    const thrust = f.thrust ?? ZERO4;
    thrust.forEach((v, i) => this.thrustValues[i].push(v));
    if (thrust.some((v) => v !== 0)) this.thrustGiven = true;
    const battery = f.battery ?? ZERO3;
    battery.forEach((v, i) => this.batteryValues[i].push(v));
    if (battery[0] > 0) this.hasBattery = true;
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
    if (this.thrustGiven) frame.thrust = this.thrustValues.map(lerp) as Frame["thrust"];
    if (this.hasBattery) frame.battery = this.batteryValues.map(lerp) as Frame["battery"];
    if (this.hasBattery && this.batteryPower) frame.batteryPower = lerp(this.batteryPower);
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
    // The propulsion model's outputs: the thrusts when not all zero, the battery when its
    // voltage is > 0 somewhere (all zero: the battery model is off).
    const thrust = [1, 2, 3, 4].map((i) => `thrust${i}`);
    if (thrust.every((k) => k in c)) {
      s.thrustValues = thrust.map((k) => c[k]);
      s.thrustGiven = s.thrustValues.some((v) => v.some((x) => x !== 0 && Number.isFinite(x)));
    }
    const battery = ["battery_voltage", "battery_current", "battery_soc"];
    if (battery.every((k) => k in c)) {
      s.batteryValues = battery.map((k) => c[k]);
      s.hasBattery = s.batteryValues[0].some((v) => v > 0);
      s.batteryPower = c.battery_power ?? null;
    }
    return s;
  }
}
