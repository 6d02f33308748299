// A system of several vehicles and its World: every vehicle in its own colour with its own
// trail, the obstacles (boxes, cylinders, spheres), and a marker where each collision
// began. The first vehicle is also the detailed drone of scene.ts; this draws the others
// as simpler models beside it (and every trail).

import * as THREE from "three";

import { hubPositions } from "./geometry";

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

export interface WorldFile {
  scene: { instance: string; vehicle_radius: number; obstacles: Obstacle[]; vehicles: [number, string][] };
  collisions: Collision[];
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
}

const OBSTACLE_COLOUR = 0xd08770;
const HIT_COLOUR = 0xff3030;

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
  private bodies: THREE.MeshStandardMaterial[] = [];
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

  private trail(t: Track, colour: THREE.Color): THREE.Line {
    // At most ~2000 points a trail: many vehicles stay cheap to draw.
    this.step = Math.max(1, Math.ceil(t.x.length / 2000));
    const pts: THREE.Vector3[] = [];
    for (let i = 0; i < t.x.length; i += this.step) pts.push(new THREE.Vector3(t.x[i], t.y[i], t.z[i]));
    const line = new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color: colour }));
    line.frustumCulled = false;
    this.group.add(line);
    return line;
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
   * the markers of collisions begun by time `t`; colliding vehicles lit red. */
  update(i: number, a: number, t: number): void {
    this.tracks.forEach((tr, k) => {
      const j = Math.min(i + 1, tr.x.length - 1);
      const lerp = (v: number[]) => v[i] + (v[j] - v[i]) * a;
      const m = this.models[k];
      m.position.set(lerp(tr.x), lerp(tr.y), lerp(tr.z));
      m.rotation.set(lerp(tr.phi), lerp(tr.theta), lerp(tr.psi), "ZYX");
      const hit = !!tr.collision && tr.collision[i] !== 0;
      this.bodies[k].emissive.setHex(hit ? HIT_COLOUR : 0x000000);
      this.trails[k].geometry.setDrawRange(0, Math.floor(i / this.step) + 1);
    });
    for (const { mesh, collision } of this.markers) mesh.visible = t >= collision.start - 1e-9;
  }

  /** Each vehicle's state at sample `i` (for the page API). */
  states(i: number) {
    return this.tracks.map((tr, k) => ({
      name: tr.name,
      colour: `#${this.colours[k].getHexString()}`,
      position: [tr.x[i], tr.y[i], tr.z[i]],
      attitude: [tr.phi[i], tr.theta[i], tr.psi[i]],
      collision: !!tr.collision && tr.collision[i] !== 0,
      clearance: tr.clearance ? tr.clearance[i] : null,
      trail: (this.trails[k].geometry.drawRange.count as number) ?? 0,
    }));
  }
}
