// A system of several vehicles and its World: every vehicle in its own colour with its own
// trail, the obstacles (boxes, cylinders, spheres), and a marker where each collision
// began; each vehicle's range-finder rays, its reference and an Avoidance filter's
// correction of it, and whether it has crashed. The first vehicle is also the detailed drone of
// scene.ts; this draws the others as simpler models beside it (and every trail).

import * as THREE from "three";

import { ARDUPILOT_RAYS, type Ray, type Vec3, hubPositions, rayEnds } from "./geometry";

/** An obstacle as the World describes it (`quadfmu run` writes NAME.world.json). */
export type Obstacle =
  | { name: string; shape: "box"; center: number[]; size: number[]; yaw?: number }
  | { name: string; shape: "cylinder"; center: number[]; radius: number; bottom?: number; top: number }
  | { name: string; shape: "sphere"; center: number[]; radius: number };

export interface Collision {
  start: number;
  end: number | null;
  slot: number;
  vehicle: string;
  with: string;
  deepest: number;
}

export interface Crash {
  time: number;
  slot: number;
  vehicle: string;
}

export interface WorldFile {
  scene: {
    instance: string;
    vehicle_radius: number;
    obstacles: Obstacle[];
    vehicles: [number, string][];
    /** The range finders (body frame, unit) and their maximum range; older files have none. */
    rays?: Vec3[];
    ray_max_range?: number;
  };
  collisions: Collision[];
  crashes?: Crash[];
}

/** One vehicle's samples (the page's series resampled to the same times). */
export interface Track {
  name: string;
  x: number[];
  y: number[];
  z: number[];
  phi: number[];
  theta: number[];
  psi: number[];
  collision: number[] | null;
  clearance: number[] | null;
  /** The World's latched crash flag. */
  crashed: number[] | null;
  /** The trajectory's reference x, y, z; an Avoidance filter's correction of its
   * acceleration (the filter passes the positions on, docs/avoidance.md) and its flag. */
  reference: number[][] | null;
  correction: number[][] | null;
  avoiding: number[] | null;
  /** The World's ranges, ray by ray (ray_1 … ray_n of the vehicle's slot). */
  rays: number[][] | null;
}

const OBSTACLE_COLOUR = 0xd08770;
const HIT_COLOUR = 0xff3030;
/** A ray that met something, and one that read its maximum range. */
export const RAY_HIT_COLOUR = 0xffd34d;
export const RAY_MISS_COLOUR = 0x4f6478;
/** The Avoidance's correction, an arrow from the reference while it acts:
 * CORRECTION_SCALE metres per m/s², at most CORRECTION_MAX metres (the HUD gives the value). */
export const AVOIDED_COLOUR = 0x00e5ff;
export const CORRECTION_SCALE = 0.25;
export const CORRECTION_MAX = 2.5;
/** A crashed vehicle's body and rotors. */
const CRASHED_COLOUR = 0x5a5a5a;
const CRASHED_GLOW = 0x551010;

/** Distinct colours around the hue circle, vehicle by vehicle. */
export function colourOf(i: number, n: number): THREE.Color {
  return new THREE.Color().setHSL((i / Math.max(n, 1) + 0.02) % 1, 0.75, 0.6);
}

export class Fleet {
  readonly group = new THREE.Group();
  readonly models: THREE.Group[] = [];
  readonly trails: THREE.Line[] = [];
  readonly obstacles: THREE.Mesh[] = [];
  readonly markers: { mesh: THREE.Mesh; collision: Collision }[] = [];
  /** Every vehicle's rays as one set of segments (and a dot where each hit), drawn while
   * the group is visible; `drawnRays`: the rays as last drawn (for the page API). */
  readonly rays = new THREE.Group();
  private rayLines: THREE.LineSegments;
  private rayHits: THREE.Points;
  drawnRays: { name: string; rays: Ray[] }[] = [];
  readonly directions: Vec3[];
  readonly maxRange: number;
  /** Per vehicle: a marker at its reference and, while its Avoidance acts, an arrow from
   * there along the acceleration correction. */
  readonly references: THREE.Mesh[] = [];
  readonly corrections: THREE.ArrowHelper[] = [];
  /** Per vehicle: a dark red cross above it once it has crashed. */
  readonly crashMarks: THREE.Group[] = [];
  private bodies: THREE.MeshStandardMaterial[] = [];
  private discs: THREE.MeshStandardMaterial[] = [];
  private colours: THREE.Color[] = [];
  private step = 1;

  constructor(
    private l: number,
    readonly tracks: Track[],
    readonly world: WorldFile | null,
    indexAt: (t: number) => number,
  ) {
    const n = tracks.length;
    tracks.forEach((t, i) => {
      const colour = colourOf(i, n);
      this.colours.push(colour);
      const model = this.model(colour);
      model.visible = i > 0; // vehicle 0 is the detailed drone
      this.models.push(model);
      this.group.add(model);
      this.trails.push(this.trail(t, colour));
    });
    for (const o of world?.scene.obstacles ?? []) this.obstacles.push(this.obstacle(o));
    this.directions = world?.scene.rays ?? ARDUPILOT_RAYS;
    this.maxRange = world?.scene.ray_max_range || 10;
    [this.rayLines, this.rayHits] = this.rayGeometry();
    this.colours.forEach((c) => this.referenceMarkers(c));
    tracks.forEach(() => this.crashMarks.push(this.crashMark()));
    const radius = world?.scene.vehicle_radius ?? 0.45;
    for (const c of world?.collisions ?? []) {
      const k = tracks.findIndex((t) => t.name === c.vehicle);
      if (k < 0) continue;
      const i = indexAt(c.start);
      const mesh = new THREE.Mesh(
        new THREE.SphereGeometry(Math.max(radius, 0.1), 20, 14),
        new THREE.MeshBasicMaterial({ color: HIT_COLOUR, wireframe: true, transparent: true, opacity: 0.8 }),
      );
      mesh.position.set(tracks[k].x[i], tracks[k].y[i], tracks[k].z[i]);
      mesh.visible = false;
      this.group.add(mesh);
      this.markers.push({ mesh, collision: c });
    }
  }

  /** A simple drone: body, arms and rotor discs in the vehicle's colour. */
  private model(colour: THREE.Color): THREE.Group {
    const l = this.l;
    const g = new THREE.Group();
    const body = new THREE.MeshStandardMaterial({ color: colour, metalness: 0.2, roughness: 0.6, emissive: 0x000000 });
    this.bodies.push(body);
    g.add(new THREE.Mesh(new THREE.BoxGeometry(0.5 * l, 0.5 * l, 0.15 * l), body));
    const arm = new THREE.MeshStandardMaterial({ color: 0x4c566a });
    for (const a of [Math.PI / 4, -Math.PI / 4]) {
      const m = new THREE.Mesh(new THREE.BoxGeometry(2 * Math.SQRT2 * l, 0.06 * l, 0.04 * l), arm);
      m.rotation.z = a;
      g.add(m);
    }
    const disc = new THREE.MeshStandardMaterial({ color: colour, transparent: true, opacity: 0.45 });
    this.discs.push(disc);
    for (const hub of hubPositions(l)) {
      const m = new THREE.Mesh(new THREE.CylinderGeometry(0.55 * l, 0.55 * l, 0.01, 24), disc);
      m.rotation.x = Math.PI / 2;
      m.position.set(hub[0], hub[1], 0.05 * l);
      g.add(m);
    }
    const nose = new THREE.Mesh(new THREE.ConeGeometry(0.06 * l, 0.3 * l, 10), new THREE.MeshStandardMaterial({ color: 0xd03030 }));
    nose.rotation.z = -Math.PI / 2;
    nose.position.set(0.4 * l, 0, 0);
    g.add(nose);
    return g;
  }

  /** Room for every vehicle's rays: two ends each, coloured per ray, and the hit dots. */
  private rayGeometry(): [THREE.LineSegments, THREE.Points] {
    const n = this.tracks.length * this.directions.length;
    const lines = new THREE.BufferGeometry();
    lines.setAttribute("position", new THREE.BufferAttribute(new Float32Array(n * 6), 3));
    lines.setAttribute("color", new THREE.BufferAttribute(new Float32Array(n * 6), 3));
    const segments = new THREE.LineSegments(lines, new THREE.LineBasicMaterial({ vertexColors: true }));
    const dots = new THREE.BufferGeometry();
    dots.setAttribute("position", new THREE.BufferAttribute(new Float32Array(n * 3), 3));
    const hits = new THREE.Points(dots, new THREE.PointsMaterial({ color: RAY_HIT_COLOUR, size: 7, sizeAttenuation: false }));
    for (const o of [segments, hits]) {
      o.frustumCulled = false;
      this.rays.add(o);
    }
    this.group.add(this.rays);
    return [segments, hits];
  }

  /** A cross that stands above a crashed vehicle (seen from any side, and from above). */
  private crashMark(): THREE.Group {
    const g = new THREE.Group();
    const material = new THREE.MeshBasicMaterial({ color: 0xb02020 });
    for (const a of [Math.PI / 4, -Math.PI / 4]) {
      const bar = new THREE.Mesh(new THREE.BoxGeometry(0.5, 0.07, 0.07), material);
      bar.rotation.y = a;
      g.add(bar);
      const flat = new THREE.Mesh(new THREE.BoxGeometry(0.5, 0.07, 0.07), material);
      flat.rotation.z = a;
      g.add(flat);
    }
    g.visible = false;
    this.group.add(g);
    return g;
  }

  /** A small wireframe ball at the vehicle's reference, and the arrow of its correction. */
  private referenceMarkers(colour: THREE.Color): void {
    const ball = new THREE.Mesh(new THREE.SphereGeometry(0.07, 10, 8), new THREE.MeshBasicMaterial({ color: colour, wireframe: true }));
    ball.visible = false;
    this.references.push(ball);
    const arrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.1, AVOIDED_COLOUR);
    arrow.visible = false;
    this.corrections.push(arrow);
    this.group.add(ball, arrow);
  }

  private trail(t: Track, colour: THREE.Color): THREE.Line {
    const line = new THREE.Line(this.trailGeometry(t), new THREE.LineBasicMaterial({ color: colour }));
    line.frustumCulled = false;
    this.group.add(line);
    return line;
  }

  private trailGeometry(t: Track): THREE.BufferGeometry {
    // At most ~2000 points a trail: many vehicles stay cheap to draw.
    this.step = Math.max(1, Math.ceil(t.x.length / 2000));
    const pts: THREE.Vector3[] = [];
    for (let i = 0; i < t.x.length; i += this.step) pts.push(new THREE.Vector3(t.x[i], t.y[i], t.z[i]));
    return new THREE.BufferGeometry().setFromPoints(pts);
  }

  /** Live: the tracks have grown; the trails take in the new samples. */
  refreshTrails(): void {
    this.trails.forEach((line, k) => {
      line.geometry.dispose();
      line.geometry = this.trailGeometry(this.tracks[k]);
    });
  }

  /** Live: the run started over (time went back); the tracks start empty again. */
  clearTracks(): void {
    for (const t of this.tracks) for (const v of [t.x, t.y, t.z, t.phi, t.theta, t.psi]) v.length = 0;
    this.refreshTrails();
  }

  private obstacle(o: Obstacle): THREE.Mesh {
    const material = new THREE.MeshStandardMaterial({ color: OBSTACLE_COLOUR, transparent: true, opacity: 0.55, roughness: 0.8 });
    let mesh: THREE.Mesh;
    if (o.shape === "box") {
      mesh = new THREE.Mesh(new THREE.BoxGeometry(o.size[0], o.size[1], o.size[2]), material);
      mesh.position.set(o.center[0], o.center[1], o.center[2]);
      mesh.rotation.z = ((o.yaw ?? 0) * Math.PI) / 180;
    } else if (o.shape === "cylinder") {
      const bottom = o.bottom ?? 0;
      mesh = new THREE.Mesh(new THREE.CylinderGeometry(o.radius, o.radius, o.top - bottom, 32), material);
      mesh.rotation.x = Math.PI / 2; // three.js cylinders stand on y; ours on z
      mesh.position.set(o.center[0], o.center[1], (bottom + o.top) / 2);
    } else {
      mesh = new THREE.Mesh(new THREE.SphereGeometry(o.radius, 32, 20), material);
      mesh.position.set(o.center[0], o.center[1], o.center[2]);
    }
    mesh.name = o.name;
    mesh.add(new THREE.LineSegments(new THREE.EdgesGeometry(mesh.geometry, 30), new THREE.LineBasicMaterial({ color: 0x5e3a2e })));
    this.group.add(mesh);
    return mesh;
  }

  /** Every vehicle at sample `i` + fraction `a` towards the next; trails up to there;
   * the markers of collisions begun by time `t`; colliding vehicles lit red, crashed ones
   * grey; the references and, when shown, the rays. */
  update(i: number, a: number, t: number): void {
    const drawn = { lines: 0, hits: 0 };
    this.drawnRays = [];
    this.tracks.forEach((tr, k) => {
      const j = Math.min(i + 1, tr.x.length - 1);
      const lerp = (v: number[]) => v[i] + (v[j] - v[i]) * a;
      const m = this.models[k];
      m.position.set(lerp(tr.x), lerp(tr.y), lerp(tr.z));
      m.rotation.set(lerp(tr.phi), lerp(tr.theta), lerp(tr.psi), "ZYX");
      const hit = !!tr.collision && tr.collision[i] !== 0;
      const crashed = this.crashed(k, i, t);
      this.bodies[k].color.set(crashed ? CRASHED_COLOUR : this.colours[k]);
      this.discs[k].color.set(crashed ? CRASHED_COLOUR : this.colours[k]);
      this.bodies[k].emissive.setHex(hit ? HIT_COLOUR : crashed ? CRASHED_GLOW : 0x000000);
      this.crashMarks[k].visible = crashed;
      this.crashMarks[k].position.set(m.position.x, m.position.y, m.position.z + 0.45);
      this.trails[k].geometry.setDrawRange(0, Math.floor(i / this.step) + 1);
      this.showReference(k, i, lerp);
      if (this.rays.visible && tr.rays) this.showRays(k, i, lerp, drawn);
    });
    this.rayLines.geometry.setDrawRange(0, 2 * drawn.lines);
    this.rayHits.geometry.setDrawRange(0, drawn.hits);
    for (const { mesh, collision } of this.markers) mesh.visible = t >= collision.start - 1e-9;
  }

  /** Whether vehicle k has crashed by sample i (time t): the World's flag, or, without
   * that column, the crashes `quadfmu run` reported. */
  crashed(k: number, i: number, t: number): boolean {
    const tr = this.tracks[k];
    if (tr.crashed) return tr.crashed[i] !== 0;
    return (this.world?.crashes ?? []).some((c) => c.vehicle === tr.name && c.time <= t + 1e-9);
  }

  private showReference(k: number, i: number, lerp: (v: number[]) => number): void {
    const tr = this.tracks[k];
    const ball = this.references[k];
    const arrow = this.corrections[k];
    ball.visible = !!tr.reference;
    arrow.visible = false;
    if (!tr.reference) return;
    const at = new THREE.Vector3(...tr.reference.map(lerp));
    ball.position.copy(at);
    // Between samples the flag is the earlier sample's.
    if (!tr.correction || !tr.avoiding || tr.avoiding[i] === 0) return;
    const a = new THREE.Vector3(...tr.correction.map(lerp));
    const size = a.length();
    if (size < 1e-6) return;
    const length = Math.min(CORRECTION_SCALE * size, CORRECTION_MAX);
    arrow.position.copy(at);
    arrow.setDirection(a.divideScalar(size));
    arrow.setLength(length, Math.min(0.2, 0.3 * length), Math.min(0.1, 0.15 * length));
    arrow.visible = true;
  }

  private showRays(k: number, i: number, lerp: (v: number[]) => number, drawn: { lines: number; hits: number }): void {
    const tr = this.tracks[k];
    // The World has 8 ray outputs a slot; only as many as it has directions are in use.
    const directions = this.directions.slice(0, tr.rays!.length);
    // The pose between samples; the ranges of the sample (a range jumps from surface to surface).
    const pose = { position: [lerp(tr.x), lerp(tr.y), lerp(tr.z)] as Vec3, attitude: [lerp(tr.phi), lerp(tr.theta), lerp(tr.psi)] as Vec3 };
    const rays = rayEnds(pose, directions, tr.rays!.map((r) => r[i]), this.maxRange);
    const ends = this.rayLines.geometry.getAttribute("position") as THREE.BufferAttribute;
    const colours = this.rayLines.geometry.getAttribute("color") as THREE.BufferAttribute;
    const dots = this.rayHits.geometry.getAttribute("position") as THREE.BufferAttribute;
    const hit = new THREE.Color(RAY_HIT_COLOUR);
    const miss = new THREE.Color(RAY_MISS_COLOUR);
    for (const ray of rays) {
      const c = ray.hit ? hit : miss;
      ends.setXYZ(2 * drawn.lines, ...ray.from);
      ends.setXYZ(2 * drawn.lines + 1, ...ray.to);
      colours.setXYZ(2 * drawn.lines, c.r, c.g, c.b);
      colours.setXYZ(2 * drawn.lines + 1, c.r, c.g, c.b);
      drawn.lines++;
      if (ray.hit) dots.setXYZ(drawn.hits++, ...ray.to);
    }
    ends.needsUpdate = colours.needsUpdate = dots.needsUpdate = true;
    this.drawnRays.push({ name: tr.name, rays });
  }

  /** Shows or hides every vehicle's rays. */
  setRaysVisible(visible: boolean): void {
    this.rays.visible = visible;
  }

  /** Whether any vehicle has rays to draw. */
  get hasRays(): boolean {
    return this.tracks.some((t) => t.rays);
  }

  /** Each vehicle's state at sample `i`, time `t` (for the page API and the HUD). */
  states(i: number, t: number) {
    const at = (cols: number[][] | null) => (cols ? cols.map((c) => c[i]) : null);
    return this.tracks.map((tr, k) => ({
      name: tr.name,
      colour: `#${this.colours[k].getHexString()}`,
      position: [tr.x[i], tr.y[i], tr.z[i]],
      attitude: [tr.phi[i], tr.theta[i], tr.psi[i]],
      collision: !!tr.collision && tr.collision[i] !== 0,
      clearance: tr.clearance ? tr.clearance[i] : null,
      crashed: this.crashed(k, i, t),
      reference: at(tr.reference),
      correction: at(tr.correction),
      avoiding: tr.avoiding ? tr.avoiding[i] !== 0 : null,
      rays: at(tr.rays)?.slice(0, this.directions.length) ?? null,
      /** The body as drawn (grey when crashed; vehicle 0's is the detailed drone's). */
      body: `#${this.bodies[k].color.getHexString()}`,
      crashMark: this.crashMarks[k].visible,
      trail: (this.trails[k].geometry.drawRange.count as number) ?? 0,
    }));
  }
}
