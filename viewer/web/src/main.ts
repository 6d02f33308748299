// The viewer app: replay of a results CSV or a live stream, played in the 3D scene and
// the plots. `window.quadfmu` is a small page API for scripts and tests:
//   state() → {time, position, attitude, omega, estimate, wind, thrust, battery, mode, ready}
//   seek(t), play(), pause(), setSpeed(f), fps(), frames(), hubs(), plotPoints(),
//   vehicles() → [{name, colour, position, attitude, collision, clearance, crashed, reference,
//     correction, avoiding, rays, body, trail}], rays() → {visible, directions, maxRange, vehicles},
//   setRays(on), referenceMarkers() → [{reference, correction}], crashedDrawn(), obstacles() → [{name, position}],
//   collisions() → [{vehicle, with, start, visible, position}], thrustArrows() → {source, lengths},
//   batteryPanel() → {visible, text}

import * as THREE from "three";

import { type Frame, Series } from "./data";
import { Plots } from "./plots";
import { type CameraMode, DroneScene } from "./scene";
import { Fleet, type WorldFile } from "./world";

interface Info {
  mode: "replay" | "live";
  source: string;
  l: number;
  kb: number;
  meshes: { body?: string; rotor?: string };
}

const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

class Viewer {
  series = new Series();
  time = 0;
  playing = false;
  speed = 1;
  loop = true;
  ready = false;
  private scene: DroneScene;
  private plots = new Plots($("plots"), (t) => this.seek(t));
  private frameTimes: number[] = [];
  /** Frames drawn since the page loaded (tests check that drawing goes on). */
  private frameCount = 0;
  private last = performance.now();
  private lastPlot = 0;
  private lastHud = 0;
  private current: Frame | null = null;
  /** Every vehicle of a system of several, and the World's obstacles and collisions. */
  private fleet: Fleet | null = null;
  /** A recording of the replay in progress, and the videos made so far. */
  private recorder: MediaRecorder | null = null;
  private videos: { size: number; type: string; name: string }[] = [];

  constructor(private info: Info) {
    document.body.classList.toggle("live", info.mode === "live");
    this.scene = new DroneScene($("scene") as unknown as HTMLCanvasElement, info.l, info.kb);
    this.bindControls();
    this.scene.useMeshes(info.meshes ?? {}).catch((e) => ($("status").textContent = `mesh: ${e}`));
    requestAnimationFrame((t) => this.tick(t));
  }

  setSeries(series: Series): void {
    this.series = series;
    document.body.classList.toggle("has-estimate", !!series.est);
    document.body.classList.toggle("has-wind", !!series.wind);
    document.body.classList.toggle("has-battery", series.hasBattery);
    this.ready = series.length > 0;
    this.updatePath();
    this.plots.setData(series);
    this.scene.setTrail(this.points(series.length));
  }

  /** The other vehicles of a system of several and its World (replay). */
  setFleet(fleet: Fleet): void {
    this.fleet = fleet;
    this.scene.scene.add(fleet.group);
    document.body.classList.add("has-fleet");
    document.body.classList.toggle("has-world", !!fleet.world);
    document.body.classList.toggle("has-rays", fleet.hasRays);
    document.body.classList.toggle("has-avoidance", fleet.tracks.some((t) => t.correction));
    fleet.setRaysVisible(($("rays") as HTMLInputElement).checked);
    // Frame the whole formation: the farthest vehicle from the origin, and some room.
    let extent = 3;
    for (const t of fleet.tracks) for (let i = 0; i < t.x.length; i += 50) extent = Math.max(extent, Math.hypot(t.x[i], t.y[i]) + 2);
    this.scene.showFleet(extent);
  }

  /** The reference path, when the data has one. */
  private updatePath(): void {
    const s = this.series;
    if (!s.hasReference) return;
    const step = Math.max(1, Math.floor(s.length / 2000));
    const pts: [number, number, number][] = [];
    for (let i = 0; i < s.length; i += step) pts.push([s.ref[0][i], s.ref[1][i], s.ref[2][i]]);
    this.scene.setPath(pts);
  }

  private points(n: number): [number, number, number][] {
    const s = this.series;
    const pts: [number, number, number][] = [];
    for (let i = 0; i < n; i++) pts.push([s.x[i], s.y[i], s.z[i]]);
    return pts;
  }

  /** Live, a system of several: the vehicles the frames carry, and its World. */
  private live: { names: string[]; world: WorldFile | null } = { names: [], world: null };

  setLiveScene(names: string[], world: WorldFile | null): void {
    this.live = { names, world };
  }

  /** Live: one more frame; playback follows the newest one. */
  append(frame: Frame): void {
    // The series starts over when time goes back: so do the other vehicles' tracks.
    if (this.series.length && frame.time < this.series.time[this.series.length - 1]) this.fleet?.clearTracks();
    if (frame.vehicles && this.live.names.length > 1) {
      if (this.fleet) Series.pushPoses(this.fleet.tracks, frame.vehicles);
      else {
        // Built on the first frame, so that the cameras take in where the vehicles are.
        const tracks = Series.emptyTracks(this.live.names);
        Series.pushPoses(tracks, frame.vehicles);
        this.setFleet(new Fleet(this.info.l, tracks, this.live.world, (t) => this.series.indexAt(t)));
      }
    }
    this.series.push(frame);
    // From the first frame with a battery (voltage > 0) on, until the run starts over.
    document.body.classList.toggle("has-battery", this.series.hasBattery);
    this.ready = true;
    this.time = frame.time;
  }

  seek(t: number): void {
    const s = this.series;
    if (!s.length) return;
    this.time = Math.min(Math.max(t, s.time[0]), s.time[s.length - 1]);
    // The HUD and the battery panel say the new time's values at once.
    this.lastHud = -Infinity;
    this.show(0);
  }

  private tick(now: number): void {
    const dt = Math.min((now - this.last) / 1000, 0.25);
    this.last = now;
    this.frameTimes.push(now);
    this.frameCount++;
    while (this.frameTimes.length && now - this.frameTimes[0] > 2000) this.frameTimes.shift();
    const s = this.series;
    if (this.info.mode === "replay" && this.playing && s.length) {
      this.time += dt * this.speed;
      const end = s.time[s.length - 1];
      if (this.time > end) {
        if (this.recorder) {
          this.time = end;
          this.playing = false;
          this.recorder.stop();
        } else if (this.loop) this.time = s.time[0];
        else {
          this.time = end;
          this.playing = false;
        }
      }
    }
    this.show(dt);
    requestAnimationFrame((t) => this.tick(t));
  }

  private show(dt: number): void {
    const s = this.series;
    const now = performance.now();
    if (s.length) {
      this.current = s.frameAt(this.time);
      this.scene.update(this.current, dt);
      if (this.fleet) {
        const [i, a] = s.between(this.time);
        this.fleet.update(i, a, this.time);
        // The detailed drone is vehicle 0.
        this.scene.setCrashed(this.fleet.crashed(0, i, this.time));
      }
      this.updateTrail(now);
      this.plots.setCursor(this.time);
      // Live plots take new data at ~4 Hz.
      if (this.info.mode === "live" && now - this.lastPlot > 250) {
        this.lastPlot = now;
        this.plots.setData(s);
      }
      // Text and the slider change layout: ~10 updates a second are plenty.
      if (now - this.lastHud > 100) {
        this.lastHud = now;
        this.updateHud();
        this.plots.showValuesAt(this.time);
        const scrub = $("scrub") as HTMLInputElement;
        if (s.duration > 0) scrub.value = String(Math.round(((this.time - s.time[0]) / s.duration) * 1000));
      }
    }
    this.scene.render();
  }

  private lastTrailRebuild = 0;

  private updateTrail(now: number): void {
    const s = this.series;
    // Live data grows: rebuild the stored trail a few times a second.
    if (this.info.mode === "live" && now - this.lastTrailRebuild > 250) {
      this.lastTrailRebuild = now;
      this.scene.setTrail(this.points(s.length));
      this.updatePath();
      this.fleet?.refreshTrails();
    }
    this.scene.showTrailUpTo(s.indexAt(this.time));
  }

  private updateHud(): void {
    const f = this.current;
    if (!f) return;
    const deg = (r: number) => ((r * 180) / Math.PI).toFixed(1).padStart(7);
    const m = (v: number) => v.toFixed(3).padStart(7);
    let text = `t = ${f.time.toFixed(3)} s   (${this.info.mode}: ${this.info.source})\n`;
    text += `position  x ${m(f.position[0])}  y ${m(f.position[1])}  z ${m(f.position[2])} m\n`;
    text += `attitude  φ ${deg(f.attitude[0])}  θ ${deg(f.attitude[1])}  ψ ${deg(f.attitude[2])} °\n`;
    if (f.reference) {
      const e = [0, 1, 2].map((i) => f.reference![i] - f.position[i]);
      text += `error     x ${m(e[0])}  y ${m(e[1])}  z ${m(e[2])} m   |e| ${Math.hypot(...e).toFixed(3)} m\n`;
    }
    if (f.estimate) {
      const e = [0, 1, 2].map((i) => f.estimate!.position[i] - f.position[i]);
      text += `estimate  x ${m(f.estimate.position[0])}  y ${m(f.estimate.position[1])}  z ${m(f.estimate.position[2])} m   off by ${Math.hypot(...e).toFixed(3)} m (magenta wireframe)\n`;
    }
    if (f.wind) {
      text += `wind      x ${m(f.wind[0])}  y ${m(f.wind[1])}  z ${m(f.wind[2])} m/s |w| ${Math.hypot(...f.wind).toFixed(2)} m/s (blue arrow)\n`;
    }
    text += `rotors    ${f.omega.map((w) => w.toFixed(0).padStart(5)).join(" ")} rad/s`;
    if (f.thrust) text += `\nthrust    ${f.thrust.map((v) => v.toFixed(2).padStart(5)).join(" ")} N (arrows 5 cm/N)`;
    if (this.fleet) {
      const states = this.fleet.states(this.series.indexAt(this.time), this.time);
      const hits = states.filter((v) => v.collision).map((v) => v.name);
      const crashed = states.filter((v) => v.crashed).map((v) => v.name);
      const avoiding = states.filter((v) => v.avoiding).map((v) => v.name);
      const begun = this.fleet.markers.filter((m) => m.mesh.visible).map((m) => m.collision);
      text += `\nvehicles  ${states.length} (detailed: ${states[0]?.name ?? "-"})`;
      if (this.fleet.world) {
        const minimum = Math.min(...states.map((v) => v.clearance ?? Infinity));
        text += `   closest clearance ${Number.isFinite(minimum) ? minimum.toFixed(2) : "-"} m`;
        text += `\ncollisions ${begun.length} of ${this.fleet.world.collisions.length} so far`;
        if (hits.length) text += `   now: ${hits.join(", ")}`;
        text += `\ncrashes   ${crashed.length} so far`;
        if (crashed.length) text += `: ${crashed.join(", ")} (grey, red cross)`;
        const last = begun[begun.length - 1];
        if (last) text += `\n  last: ${last.vehicle} with ${last.with} at ${last.start.toFixed(3)} s (red sphere)`;
      }
      if (states.some((v) => v.avoiding !== null)) {
        const most = states.reduce((m, v) => Math.max(m, v.avoiding && v.correction ? Math.hypot(...v.correction) : 0), 0);
        text += `\navoiding  ${avoiding.length} now${avoiding.length ? `: ${avoiding.join(", ")}, largest correction ${most.toFixed(2)} m/s²` : ""} (cyan arrows)`;
      }
    }
    $("hud").textContent = text;
    this.updateBattery(f);
    $("status").textContent = `${this.fps().toFixed(0)} fps`;
  }

  /** The battery panel: voltage, current and state of charge at the playback time (shown
   * only when there is a battery: `has-battery`). */
  private updateBattery(f: Frame): void {
    if (!f.battery) return;
    const [voltage, current, soc] = f.battery;
    let text = `battery ${voltage.toFixed(2).padStart(7)} V\ncurrent ${current.toFixed(2).padStart(7)} A\nsoc     ${(100 * soc).toFixed(1).padStart(7)} %`;
    if (f.batteryPower !== undefined) text += `\npower   ${f.batteryPower.toFixed(1).padStart(7)} W`;
    $("battery-text").textContent = text;
    const gauge = $("battery-gauge");
    const percent = Math.min(Math.max(100 * soc, 0), 100);
    gauge.style.width = `${percent}%`;
    gauge.classList.toggle("low", percent < 20);
  }

  fps(): number {
    const t = this.frameTimes;
    return t.length > 1 ? ((t.length - 1) * 1000) / (t[t.length - 1] - t[0]) : 0;
  }

  private bindControls(): void {
    const play = $("play") as HTMLButtonElement;
    play.onclick = () => (this.playing ? this.pause() : this.play());
    ($("record") as HTMLButtonElement).onclick = () => this.record();
    ($("speed") as HTMLSelectElement).onchange = (e) => (this.speed = Number((e.target as HTMLSelectElement).value));
    ($("loop") as HTMLInputElement).onchange = (e) => (this.loop = (e.target as HTMLInputElement).checked);
    ($("rays") as HTMLInputElement).onchange = (e) => this.fleet?.setRaysVisible((e.target as HTMLInputElement).checked);
    ($("scrub") as HTMLInputElement).oninput = (e) => {
      const s = this.series;
      this.seek(s.time[0] + (Number((e.target as HTMLInputElement).value) / 1000) * s.duration);
    };
    // Space plays and pauses, R shows and hides the rays (not while typing in or working a control).
    document.addEventListener("keydown", (e) => {
      const target = e.target as HTMLElement;
      if (/^(INPUT|SELECT|TEXTAREA|BUTTON)$/.test(target.tagName)) return;
      if (e.code === "KeyR" && !e.ctrlKey && !e.metaKey && !e.altKey) this.setRays(!($("rays") as HTMLInputElement).checked);
      if (e.code !== "Space" || this.info.mode !== "replay") return;
      e.preventDefault();
      if (this.playing) this.pause();
      else this.play();
    });
    document.querySelectorAll<HTMLButtonElement>("#camera-modes button").forEach((b) => {
      b.onclick = () => {
        document.querySelectorAll("#camera-modes button").forEach((o) => o.classList.remove("active"));
        b.classList.add("active");
        this.scene.setCameraMode(b.dataset.camera as CameraMode);
      };
    });
  }

  /** Shows or hides the range-finder rays (the checkbox follows). */
  setRays(on: boolean): void {
    ($("rays") as HTMLInputElement).checked = on;
    this.fleet?.setRaysVisible(on);
  }

  play(): void {
    this.playing = true;
    $("play").textContent = "pause";
  }

  /** Records one pass of the replay, from the start at the current speed, as a WebM
   * video of the 3D view, and downloads it. */
  record(): void {
    if (this.recorder) {
      this.recorder.stop();
      return;
    }
    const canvas = $("scene") as unknown as HTMLCanvasElement;
    const type = ["video/webm;codecs=vp9", "video/webm;codecs=vp8", "video/webm"].find((t) => MediaRecorder.isTypeSupported(t)) ?? "";
    const recorder = new MediaRecorder(canvas.captureStream(30), type ? { mimeType: type } : undefined);
    const chunks: Blob[] = [];
    recorder.ondataavailable = (e) => e.data.size && chunks.push(e.data);
    recorder.onstop = () => {
      this.recorder = null;
      $("record").textContent = "record";
      const blob = new Blob(chunks, { type: recorder.mimeType || "video/webm" });
      const name = `${this.info.source.split("/").pop()?.replace(/\.[^.]*$/, "") || "flight"}.webm`;
      this.videos.push({ size: blob.size, type: blob.type, name });
      const a = document.createElement("a");
      a.href = URL.createObjectURL(blob);
      a.download = name;
      a.click();
      setTimeout(() => URL.revokeObjectURL(a.href), 60_000);
    };
    this.recorder = recorder;
    $("record").textContent = "stop recording";
    this.seek(this.series.time[0] ?? 0);
    recorder.start(250);
    this.play();
  }

  pause(): void {
    this.playing = false;
    $("play").textContent = "play";
  }

  api() {
    return {
      state: () => ({
        time: this.current?.time ?? this.time,
        position: this.current?.position ?? [0, 0, 0],
        attitude: this.current?.attitude ?? [0, 0, 0],
        omega: this.current?.omega ?? [0, 0, 0, 0],
        estimate: this.current?.estimate ?? null,
        wind: this.current?.wind ?? null,
        thrust: this.current?.thrust ?? null,
        battery: this.current?.battery
          ? { voltage: this.current.battery[0], current: this.current.battery[1], soc: this.current.battery[2], power: this.current.batteryPower ?? null }
          : null,
        playing: this.playing,
        mode: this.info.mode,
        ready: this.ready,
        samples: this.series.length,
      }),
      seek: (t: number) => this.seek(t),
      play: () => this.play(),
      pause: () => this.pause(),
      setSpeed: (f: number) => (this.speed = f),
      fps: () => this.fps(),
      frames: () => this.frameCount,
      hubs: () => this.scene.hubWorldPositions(),
      plotPoints: () => this.plots.pointCounts(),
      cursorTimes: () => this.plots.cursorTimes(),
      trailLength: () => this.scene.trailLength,
      meshes: () => ({ ...this.scene.loaded }),
      recordings: () => [...this.videos],
      recording: () => this.recorder !== null,
      plotTitles: () => this.plots.titles(),
      plotLegends: () => this.plots.legendText(),
      firstPlotValue: (k: number) => this.plots.firstValue(k),
      labels: () => [...this.scene.labels],
      dropLine: () => {
        const a = this.scene.dropLine.geometry.getAttribute("position");
        return [[a.getX(0), a.getY(0), a.getZ(0)], [a.getX(1), a.getY(1), a.getZ(1)]];
      },
      ghost: () => {
        const g = this.scene.ghost;
        return { visible: g.visible, position: [g.position.x, g.position.y, g.position.z] };
      },
      vehicles: () => (this.fleet ? this.fleet.states(this.series.indexAt(this.time), this.time) : []),
      // The rays as last drawn (empty while hidden).
      rays: () => ({
        visible: this.fleet?.rays.visible ?? false,
        directions: this.fleet?.directions ?? [],
        maxRange: this.fleet?.maxRange ?? null,
        vehicles: this.fleet?.rays.visible ? this.fleet.drawnRays : [],
      }),
      setRays: (on: boolean) => this.setRays(on),
      // What is drawn of each vehicle's reference: its marker, and the correction's arrow (null when not shown).
      referenceMarkers: () =>
        (this.fleet?.references ?? []).map((ball, k) => {
          const arrow = this.fleet!.corrections[k];
          const at = (o: THREE.Object3D) => [o.position.x, o.position.y, o.position.z];
          const direction = new THREE.Vector3(0, 1, 0).applyQuaternion(arrow.quaternion);
          return {
            reference: ball.visible ? at(ball) : null,
            correction: arrow.visible ? { from: at(arrow), direction: [direction.x, direction.y, direction.z], length: arrow.cone.position.y } : null,
          };
        }),
      // Whether the detailed drone is drawn as crashed.
      crashedDrawn: () => this.scene.crashed,
      obstacles: () =>
        (this.fleet?.obstacles ?? []).map((o) => ({ name: o.name, position: [o.position.x, o.position.y, o.position.z] })),
      collisions: () =>
        (this.fleet?.markers ?? []).map((m) => ({
          vehicle: m.collision.vehicle,
          with: m.collision.with,
          start: m.collision.start,
          visible: m.mesh.visible,
          position: [m.mesh.position.x, m.mesh.position.y, m.mesh.position.z],
        })),
      // The thrust arrows as drawn: signed lengths (m, 5 cm per newton) and their source.
      thrustArrows: () => ({ source: this.scene.thrustDrawn.source, lengths: [...this.scene.thrustDrawn.lengths] }),
      batteryPanel: () => ({
        visible: getComputedStyle($("battery")).display !== "none",
        text: $("battery-text").textContent ?? "",
      }),
      windArrow: () => {
        const a = this.scene.windArrow;
        return { visible: a.visible, length: this.scene.windLength };
      },
    };
  }
}

async function start(): Promise<void> {
  // Wait for the server (and, live, for the first data): a tab opened early just waits.
  let info: Info | null = null;
  while (!info) {
    try {
      info = (await (await fetch("api/info")).json()) as Info;
    } catch {
      await new Promise((r) => setTimeout(r, 500));
    }
  }
  const viewer = new Viewer(info);
  (window as unknown as { quadfmu: unknown }).quadfmu = viewer.api();
  if (info.mode === "replay") {
    const columns = (await (await fetch("api/replay")).json()) as Record<string, number[]>;
    const scene = (await (await fetch("api/scene")).json()) as { vehicles: string[]; world: WorldFile | null };
    const series = Series.fromColumns(columns);
    const tracks = Series.tracks(columns, scene.vehicles ?? []);
    if (tracks.length > 1 || scene.world) viewer.setFleet(new Fleet(info.l, tracks, scene.world, (t) => series.indexAt(t)));
    viewer.setSeries(series);
    viewer.play();
  } else {
    // A system of several run by quadfmu run --view: its vehicles and World.
    const scene = (await (await fetch("api/scene")).json()) as { vehicles: string[]; world: WorldFile | null };
    viewer.setLiveScene(scene.vehicles ?? [], scene.world);
    const events = new EventSource("api/live");
    events.onmessage = (e) => viewer.append(JSON.parse(e.data) as Frame);
  }
}

start();
