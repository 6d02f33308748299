// The 3D scene: ground grid and world axes, the quadrotor (body, arms, four rotors at the
// the hubs of docs/conventions.md, CCW and CW rotors in different colours, a marker on the body x axis,
// thrust arrows), the reference path and the flown trail. World frame z up, as quadfmu's.

import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { GLTFLoader } from "three/examples/jsm/loaders/GLTFLoader.js";
import { OBJLoader } from "three/examples/jsm/loaders/OBJLoader.js";
import { STLLoader } from "three/examples/jsm/loaders/STLLoader.js";

import type { Frame } from "./data";
import { SPIN, hubPositions, thrustArrow, thrustLength, visibleSpinRate } from "./geometry";

export type CameraMode = "orbit" | "follow" | "top";

const CCW_COLOUR = 0x4c9be8;
const CW_COLOUR = 0xe8a04c;
// Enough for a smooth 10-minute trail; more only costs a software rasteriser frames.
const TRAIL_MAX = 8000;
const UP = new THREE.Vector3(0, 0, 1);
const DOWN = new THREE.Vector3(0, 0, -1);
/** Metres of wind arrow per m/s of wind, up to WIND_MAX metres (the HUD gives the value). */
export const WIND_SCALE = 0.5;
export const WIND_MAX = 2.5;

export class DroneScene {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly camera: THREE.PerspectiveCamera;
  readonly controls: OrbitControls;
  readonly drone = new THREE.Group();
  private rotors: THREE.Group[] = [];
  /** The procedural body's and rotors' materials, greyed when the vehicle has crashed. */
  private bodyMaterial!: THREE.MeshStandardMaterial;
  private rotorMaterials: THREE.MeshStandardMaterial[] = [];
  crashed = false;
  private procedural: THREE.Object3D[] = [];
  readonly loaded = { body: false, rotor: false };
  private arrows: THREE.ArrowHelper[] = [];
  /** The thrust arrows as last drawn: their signed lengths (m), and what they show — the
   * plant's `thrust[i]` when the data has it, else kb·ω². */
  readonly thrustDrawn = { source: "kb·ω²" as "thrust" | "kb·ω²", lengths: [0, 0, 0, 0] };
  private spin = [0, 0, 0, 0];
  private trail: THREE.Line;
  private trailCount = 0;
  private trailStored = 0;
  private trailStep = 1;
  private path: THREE.Line | null = null;
  private mode: CameraMode = "orbit";
  /** The estimated pose, drawn as a translucent wireframe of the body and arms. */
  readonly ghost = new THREE.Group();
  /** The wind at the vehicle: an arrow above it, WIND_SCALE m per m/s. */
  readonly windArrow = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.1, 0x88c0d0);
  windLength = 0;
  /** A line from the vehicle down to the ground and its shadow there: height at a glance. */
  readonly dropLine: THREE.Line;
  readonly shadow: THREE.Mesh;
  /** The axis and scale labels drawn (for tests). */
  readonly labels: string[] = [];

  constructor(canvas: HTMLCanvasElement, private l: number, private kb: number) {
    THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
    // A software rasteriser (SwiftShader, in headless browsers and GPU-less machines)
    // cannot afford multisampling, nor every pixel of a large canvas, at 30+ fps.
    const software = isSoftwareRenderer();
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: !software, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(software ? 0.75 : Math.min(window.devicePixelRatio, 2));
    this.scene.background = new THREE.Color(0x1b1f24);
    this.camera = new THREE.PerspectiveCamera(50, 1, 0.01, 500);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(3.5, -3.5, 2.5);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.target.set(0, 0, 0.8);

    this.scene.add(new THREE.AmbientLight(0xffffff, 0.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.2);
    sun.position.set(3, -2, 6);
    this.scene.add(sun);
    const grid = new THREE.GridHelper(10, 20, 0x667788, 0x3b4252);
    grid.rotation.x = Math.PI / 2; // GridHelper lies in XZ; ours is the XY ground
    this.scene.add(grid);
    this.scene.add(new THREE.AxesHelper(1)); // x red, y green, z blue
    // Axis names at the axes' tips, metres along x and y every metre.
    this.addLabel("x", [1.15, 0, 0], "#e06c75", 0.22);
    this.addLabel("y", [0, 1.15, 0], "#98c379", 0.22);
    this.addLabel("z", [0, 0, 1.15], "#61afef", 0.22);
    for (const m of [-4, -2, 2, 4]) {
      this.addLabel(`${m} m`, [m, -0.25, 0], "#8899aa", 0.16);
      this.addLabel(`${m} m`, [-0.35, m, 0], "#8899aa", 0.16);
    }
    const drop = new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3()]);
    this.dropLine = new THREE.Line(drop, new THREE.LineDashedMaterial({ color: 0x9aa5b1, dashSize: 0.04, gapSize: 0.04 }));
    this.dropLine.frustumCulled = false;
    this.scene.add(this.dropLine);
    this.shadow = new THREE.Mesh(
      new THREE.CircleGeometry(0.9 * l, 32),
      new THREE.MeshBasicMaterial({ color: 0x000000, transparent: true, opacity: 0.35, depthWrite: false }),
    );
    this.shadow.position.z = 0.002;
    this.scene.add(this.shadow);

    this.buildDrone();
    this.scene.add(this.drone);
    this.buildGhost();
    this.ghost.visible = false;
    this.scene.add(this.ghost);
    this.windArrow.visible = false;
    this.scene.add(this.windArrow);

    const trailGeometry = new THREE.BufferGeometry();
    trailGeometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(TRAIL_MAX * 3), 3));
    trailGeometry.setDrawRange(0, 0);
    this.trail = new THREE.Line(trailGeometry, new THREE.LineBasicMaterial({ color: 0xbf616a }));
    this.trail.frustumCulled = false;
    this.scene.add(this.trail);
  }

  private buildDrone(): void {
    const l = this.l;
    this.bodyMaterial = new THREE.MeshStandardMaterial({ color: 0x8fbcbb, metalness: 0.2, roughness: 0.6 });
    const body = new THREE.Mesh(new THREE.BoxGeometry(0.5 * l, 0.5 * l, 0.15 * l), this.bodyMaterial);
    this.drone.add(body);
    this.procedural.push(body);
    const armMaterial = new THREE.MeshStandardMaterial({ color: 0x4c566a });
    for (const [ax, ay] of [[1, 1], [1, -1]]) {
      const arm = new THREE.Mesh(new THREE.BoxGeometry(2 * Math.SQRT2 * l, 0.06 * l, 0.04 * l), armMaterial);
      arm.rotation.z = Math.atan2(ay, ax);
      this.drone.add(arm);
      this.procedural.push(arm);
    }
    // The body x axis: a red nose.
    const nose = new THREE.Mesh(new THREE.ConeGeometry(0.06 * l, 0.3 * l, 12), new THREE.MeshStandardMaterial({ color: 0xd03030 }));
    nose.rotation.z = -Math.PI / 2;
    nose.position.set(0.4 * l, 0, 0);
    this.drone.add(nose);

    hubPositions(l).forEach((hub, i) => {
      const rotor = new THREE.Group();
      rotor.position.set(hub[0], hub[1], 0.05 * l);
      const colour = SPIN[i] > 0 ? CCW_COLOUR : CW_COLOUR;
      const discMaterial = new THREE.MeshStandardMaterial({ color: colour, transparent: true, opacity: 0.35 });
      const disc = new THREE.Mesh(new THREE.CylinderGeometry(0.55 * l, 0.55 * l, 0.01, 32), discMaterial);
      disc.rotation.x = Math.PI / 2; // cylinder axis along z
      rotor.add(disc);
      const bladeMaterial = new THREE.MeshStandardMaterial({ color: colour });
      this.rotorMaterials.push(discMaterial, bladeMaterial);
      const blade = new THREE.Mesh(new THREE.BoxGeometry(1.05 * l, 0.08 * l, 0.02), bladeMaterial);
      rotor.add(blade);
      this.drone.add(rotor);
      this.rotors.push(rotor);
      const arrow = new THREE.ArrowHelper(new THREE.Vector3(0, 0, 1), new THREE.Vector3(hub[0], hub[1], 0.06 * l), 0.1, 0xebcb8b);
      this.drone.add(arrow);
      this.arrows.push(arrow);
    });
  }

  /** A text label facing the camera at `at`, `height` metres tall. */
  private addLabel(text: string, at: [number, number, number], colour: string, height: number): void {
    const canvas = document.createElement("canvas");
    const ctx = canvas.getContext("2d")!;
    ctx.font = "bold 48px sans-serif";
    canvas.width = Math.ceil(ctx.measureText(text).width) + 8;
    canvas.height = 64;
    ctx.font = "bold 48px sans-serif";
    ctx.fillStyle = colour;
    ctx.textBaseline = "middle";
    ctx.fillText(text, 4, 32);
    const texture = new THREE.CanvasTexture(canvas);
    const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: texture, depthTest: false, transparent: true }));
    sprite.scale.set((height * canvas.width) / canvas.height, height, 1);
    sprite.position.set(...at);
    this.scene.add(sprite);
    this.labels.push(text);
  }

  private buildGhost(): void {
    const l = this.l;
    const material = new THREE.MeshBasicMaterial({ color: 0xff66ff, wireframe: true, transparent: true, opacity: 0.9 });
    this.ghost.add(new THREE.Mesh(new THREE.BoxGeometry(0.5 * l, 0.5 * l, 0.15 * l), material));
    for (const [ax, ay] of [[1, 1], [1, -1]]) {
      const arm = new THREE.Mesh(new THREE.BoxGeometry(2 * Math.SQRT2 * l, 0.06 * l, 0.04 * l), material);
      arm.rotation.z = Math.atan2(ay, ax);
      this.ghost.add(arm);
    }
    const nose = new THREE.Mesh(new THREE.ConeGeometry(0.06 * l, 0.3 * l, 8), material);
    nose.rotation.z = -Math.PI / 2;
    nose.position.set(0.4 * l, 0, 0);
    this.ghost.add(nose);
  }

  /**
   * CAD meshes from the plant FMU's resources/ (body.* and rotor.*: glTF/GLB, STL or OBJ,
   * in metres, body in the body frame, rotor centred on its hub with the spin axis z).
   */
  async useMeshes(urls: { body?: string; rotor?: string }): Promise<void> {
    if (urls.body) {
      const body = await loadMesh(urls.body, 0x8fbcbb);
      this.procedural.forEach((o) => this.drone.remove(o));
      this.drone.add(body);
      this.loaded.body = true;
    }
    if (urls.rotor) {
      const rotor = await loadMesh(urls.rotor, 0xffffff);
      this.rotors.forEach((group, i) => {
        group.clear();
        const copy = rotor.clone(true);
        const colour = SPIN[i] > 0 ? CCW_COLOUR : CW_COLOUR;
        copy.traverse((o) => {
          if (o instanceof THREE.Mesh) o.material = new THREE.MeshStandardMaterial({ color: colour });
        });
        group.add(copy);
        group.position.z = 0;
      });
      this.loaded.rotor = true;
    }
  }

  /** A crashed vehicle is drawn grey with a dark red glow (its rotors' colours gone). */
  setCrashed(crashed: boolean): void {
    if (crashed === this.crashed) return;
    this.crashed = crashed;
    this.bodyMaterial.color.setHex(crashed ? 0x5a5a5a : 0x8fbcbb);
    this.bodyMaterial.emissive.setHex(crashed ? 0x551010 : 0x000000);
    this.rotorMaterials.forEach((m, j) => m.color.setHex(crashed ? 0x5a5a5a : SPIN[j >> 1] > 0 ? CCW_COLOUR : CW_COLOUR));
  }

  setPath(points: [number, number, number][]): void {
    if (this.path) {
      this.scene.remove(this.path);
      this.path.geometry.dispose();
    }
    const geometry = new THREE.BufferGeometry().setFromPoints(points.map((p) => new THREE.Vector3(...p)));
    this.path = new THREE.Line(geometry, new THREE.LineDashedMaterial({ color: 0xa3be8c, dashSize: 0.05, gapSize: 0.03 }));
    this.path.computeLineDistances();
    this.scene.add(this.path);
  }

  /** The whole flown path, thinned to at most TRAIL_MAX points; `showUpTo` then reveals
   * a prefix, so following the playback costs nothing per frame. */
  setTrail(points: [number, number, number][]): void {
    const attr = this.trail.geometry.getAttribute("position") as THREE.BufferAttribute;
    this.trailStep = Math.max(1, Math.ceil(points.length / TRAIL_MAX));
    let n = 0;
    for (let i = 0; i < points.length && n < TRAIL_MAX; i += this.trailStep, n++) attr.setXYZ(n, ...points[i]);
    attr.needsUpdate = true;
    this.trailStored = n;
    this.showTrailUpTo(points.length - 1);
  }

  /** Shows the trail up to sample index `i` of the series given to setTrail. */
  showTrailUpTo(i: number): void {
    this.trailCount = Math.min(Math.floor(i / this.trailStep) + 1, this.trailStored);
    this.trail.geometry.setDrawRange(0, this.trailCount);
  }

  get trailLength(): number {
    return this.trailCount;
  }

  /** Hides the detailed drone's own trail (a fleet draws every vehicle's) and moves the
   * orbit camera back to take in `extent` metres around the origin. */
  showFleet(extent: number): void {
    this.trail.visible = false;
    this.orbitHome = [1.1 * extent, -1.1 * extent, 0.8 * extent];
    this.fleetExtent = extent;
    this.setCameraMode(this.mode);
  }

  /** Set for a fleet: the top view takes in all of it, not one vehicle. */
  private fleetExtent = 0;
  private orbitHome: [number, number, number] = [3.5, -3.5, 2.5];

  setCameraMode(mode: CameraMode): void {
    this.mode = mode;
    if (mode === "top" && this.fleetExtent) {
      this.controls.target.set(0, 0, 0);
      this.camera.position.set(0, -0.001, 2.4 * this.fleetExtent);
    } else if (mode === "top") {
      this.camera.position.set(this.drone.position.x, this.drone.position.y - 0.001, this.drone.position.z + 6);
    } else if (mode === "orbit") {
      this.camera.position.set(...this.orbitHome);
      this.controls.target.set(0, 0, 0.8);
    }
  }

  /** Places the drone for `frame`; `dt` (wall seconds since the last call) turns the rotors. */
  update(frame: Frame, dt: number): void {
    const [x, y, z] = frame.position;
    const [phi, theta, psi] = frame.attitude;
    this.drone.position.set(x, y, z);
    this.drone.rotation.set(phi, theta, psi, "ZYX"); // R = Rz(psi)·Ry(theta)·Rx(phi)
    this.thrustDrawn.source = frame.thrust ? "thrust" : "kb·ω²";
    frame.omega.forEach((w, i) => {
      this.spin[i] += visibleSpinRate(w, i) * dt;
      this.rotors[i].rotation.z = this.spin[i];
      // The plant's own thrust when it has one (a propulsion model), else kb·ω².
      const length = frame.thrust ? thrustLength(frame.thrust[i]) : thrustArrow(this.kb, w);
      this.arrows[i].setDirection(length < 0 ? DOWN : UP);
      this.arrows[i].setLength(Math.max(Math.abs(length), 1e-3), 0.04, 0.025);
      this.thrustDrawn.lengths[i] = length;
    });
    const ends = this.dropLine.geometry.getAttribute("position") as THREE.BufferAttribute;
    ends.setXYZ(0, x, y, z);
    ends.setXYZ(1, x, y, 0);
    ends.needsUpdate = true;
    this.dropLine.computeLineDistances();
    this.shadow.position.set(x, y, 0.002);
    this.ghost.visible = !!frame.estimate;
    if (frame.estimate) {
      const [ex, ey, ez] = frame.estimate.position;
      const [ephi, etheta, epsi] = frame.estimate.attitude;
      this.ghost.position.set(ex, ey, ez);
      this.ghost.rotation.set(ephi, etheta, epsi, "ZYX");
    }
    const wind = frame.wind ? new THREE.Vector3(...frame.wind) : null;
    const speed = wind?.length() ?? 0;
    this.windArrow.visible = speed > 1e-3;
    if (wind && speed > 1e-3) {
      // Drawn above the vehicle, pointing where the air goes.
      const length = Math.min(WIND_SCALE * speed, WIND_MAX);
      this.windArrow.position.set(x - wind.x / speed * length / 2, y - wind.y / speed * length / 2, z + 0.5);
      this.windArrow.setDirection(wind.clone().divideScalar(speed));
      this.windArrow.setLength(length, Math.min(0.12, 0.3 * length), Math.min(0.06, 0.15 * length));
      this.windLength = length;
    }
    if (this.mode === "follow") {
      const offset = new THREE.Vector3(-2.2, -2.2, 1.4);
      this.camera.position.copy(this.drone.position).add(offset);
      this.controls.target.copy(this.drone.position);
    } else if (this.mode === "top" && !this.fleetExtent) {
      this.controls.target.copy(this.drone.position);
      this.camera.position.set(x, y - 0.001, z + 6);
    }
  }

  render(): void {
    const canvas = this.renderer.domElement;
    const w = canvas.clientWidth;
    const h = canvas.clientHeight;
    if (canvas.width !== Math.floor(w * this.renderer.getPixelRatio()) || canvas.height !== Math.floor(h * this.renderer.getPixelRatio())) {
      this.renderer.setSize(w, h, false);
      this.camera.aspect = w / Math.max(h, 1);
      this.camera.updateProjectionMatrix();
    }
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
  }

  /** The rotor hubs' world positions as drawn (for tests). */
  hubWorldPositions(): [number, number, number][] {
    this.drone.updateMatrixWorld(true);
    return this.rotors.map((r) => {
      const p = new THREE.Vector3(r.position.x, r.position.y, 0).applyMatrix4(this.drone.matrixWorld);
      return [p.x, p.y, p.z];
    });
  }
}

function isSoftwareRenderer(): boolean {
  const gl = document.createElement("canvas").getContext("webgl2") ?? document.createElement("canvas").getContext("webgl");
  if (!gl) return true;
  const info = gl.getExtension("WEBGL_debug_renderer_info");
  const name = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : "";
  return /swiftshader|llvmpipe|software/i.test(name);
}

async function loadMesh(url: string, colour: number): Promise<THREE.Object3D> {
  const ext = url.split(".").pop()?.toLowerCase();
  const material = new THREE.MeshStandardMaterial({ color: colour, metalness: 0.2, roughness: 0.6 });
  if (ext === "stl") return new THREE.Mesh(await new STLLoader().loadAsync(url), material);
  if (ext === "obj") {
    const obj = await new OBJLoader().loadAsync(url);
    obj.traverse((o) => {
      if (o instanceof THREE.Mesh) o.material = material;
    });
    return obj;
  }
  return (await new GLTFLoader().loadAsync(url)).scene;
}
