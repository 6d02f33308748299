// Pose → scene transform, in quadfmu's frames (docs/conventions.md): inertial z up, body frame at
// the centre of mass, R = Rz(psi)·Ry(theta)·Rx(phi), rotor hubs 1 (−l,−l), 2 (+l,+l),
// 3 (−l,+l), 4 (+l,−l); rotors 1, 2 counter-clockwise seen from above, 3, 4 clockwise.

export type Vec3 = [number, number, number];
export type Mat3 = [Vec3, Vec3, Vec3]; // rows

export interface Pose {
  position: Vec3;
  attitude: Vec3; // phi, theta, psi
}

export function rotationZYX(phi: number, theta: number, psi: number): Mat3 {
  const [sf, cf] = [Math.sin(phi), Math.cos(phi)];
  const [st, ct] = [Math.sin(theta), Math.cos(theta)];
  const [sp, cp] = [Math.sin(psi), Math.cos(psi)];
  return [
    [ct * cp, st * cp * sf - sp * cf, st * cp * cf + sp * sf],
    [ct * sp, st * sp * sf + cp * cf, st * sp * cf - cp * sf],
    [-st, ct * sf, ct * cf],
  ];
}

export function apply(r: Mat3, v: Vec3): Vec3 {
  return [0, 1, 2].map((i) => r[i][0] * v[0] + r[i][1] * v[1] + r[i][2] * v[2]) as Vec3;
}

export function hubPositions(l: number): Vec3[] {
  return [
    [-l, -l, 0],
    [l, l, 0],
    [-l, l, 0],
    [l, -l, 0],
  ];
}

/** +1: counter-clockwise seen from above (rotors 1, 2); −1: clockwise (3, 4). */
export const SPIN = [1, 1, -1, -1];

/** A body-frame point in the inertial frame. */
export function bodyToWorld(pose: Pose, v: Vec3): Vec3 {
  const w = apply(rotationZYX(...pose.attitude), v);
  return [w[0] + pose.position[0], w[1] + pose.position[1], w[2] + pose.position[2]];
}

/** The body axes (columns of R) in the inertial frame. */
export function bodyAxes(pose: Pose): { x: Vec3; y: Vec3; z: Vec3 } {
  const r = rotationZYX(...pose.attitude);
  return { x: [r[0][0], r[1][0], r[2][0]], y: [r[0][1], r[1][1], r[2][1]], z: [r[0][2], r[1][2], r[2][2]] };
}

/** Metres of thrust arrow per newton. */
export const THRUST_SCALE = 0.05;

/** Rotor thrust F = kb·ω² (N), and the drawn arrow length: `scale` metres per newton. */
export function thrustArrow(kb: number, omega: number, scale = THRUST_SCALE): number {
  return thrustLength(kb * omega * omega, scale);
}

/** The drawn arrow length of a thrust of `newtons`: `scale` metres per newton (the sign
 * says the direction, along the rotor axis or against it). */
export function thrustLength(newtons: number, scale = THRUST_SCALE): number {
  return newtons * scale;
}

/**
 * The visible spin rate of a rotor disc: real rotor speeds (hundreds of rad/s) strobe on a
 * 60 Hz display, so the drawn rate is the real one divided by `slow`, in the true direction.
 */
export function visibleSpinRate(omega: number, rotor: number, slow = 40): number {
  return (SPIN[rotor] * omega) / slow;
}

/** ArduPilot's rangefinder layout rng_1 … rng_6 (forward, right, back, left, up, down;
 * body frame, x forward, y left, z up): the World's default `ray_directions`. */
export const ARDUPILOT_RAYS: Vec3[] = [
  [1, 0, 0],
  [0, -1, 0],
  [-1, 0, 0],
  [0, 1, 0],
  [0, 0, 1],
  [0, 0, -1],
];

export interface Ray {
  from: Vec3;
  to: Vec3;
  range: number;
  /** Something nearer than the maximum range: the ray met it at `to`. */
  hit: boolean;
}

/** Each range-finder ray as drawn: from the vehicle's centre along its body-frame
 * direction turned by the attitude, as long as its range. */
export function rayEnds(pose: Pose, directions: Vec3[], ranges: number[], maxRange: number): Ray[] {
  const r = rotationZYX(...pose.attitude);
  return directions.map((d, j) => {
    const range = ranges[j];
    const w = apply(r, d);
    const to = [0, 1, 2].map((i) => pose.position[i] + w[i] * range) as Vec3;
    // Within a millimetre of the maximum is a miss (the World caps ranges at it).
    return { from: [...pose.position] as Vec3, to, range, hit: range < maxRange - 1e-3 };
  });
}
