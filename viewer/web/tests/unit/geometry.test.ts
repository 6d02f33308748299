import { describe, expect, it } from "vitest";

import { Series } from "../../src/data";
import { ARDUPILOT_RAYS, bodyAxes, bodyToWorld, hubPositions, rayEnds, rotationZYX, thrustArrow, thrustLength, visibleSpinRate } from "../../src/geometry";

const close = (a: number[], b: number[], eps = 1e-12) => a.forEach((v, i) => expect(Math.abs(v - b[i])).toBeLessThan(eps));

describe("pose → scene transform", () => {
  it("places the hubs of the conventions at level attitude", () => {
    const pose = { position: [1, 2, 3] as [number, number, number], attitude: [0, 0, 0] as [number, number, number] };
    const hubs = hubPositions(0.25).map((h) => bodyToWorld(pose, h));
    close(hubs[0], [0.75, 1.75, 3]);
    close(hubs[1], [1.25, 2.25, 3]);
    close(hubs[2], [0.75, 2.25, 3]);
    close(hubs[3], [1.25, 1.75, 3]);
  });

  it("turns the body axes as R = Rz(psi)·Ry(theta)·Rx(phi)", () => {
    const yawed = bodyAxes({ position: [0, 0, 0], attitude: [0, 0, Math.PI / 2] });
    close(yawed.x, [0, 1, 0]);
    close(yawed.y, [-1, 0, 0]);
    const pitched = bodyAxes({ position: [0, 0, 0], attitude: [0, 0.3, 0] });
    // Positive pitch tips the thrust axis toward +x.
    close(pitched.z, [Math.sin(0.3), 0, Math.cos(0.3)]);
    const rolled = bodyAxes({ position: [0, 0, 0], attitude: [0.2, 0, 0] });
    // Positive roll tips it toward −y.
    close(rolled.z, [0, -Math.sin(0.2), Math.cos(0.2)]);
  });

  it("composes in ZYX order", () => {
    const r = rotationZYX(0.1, 0.2, 0.3);
    // Rz(0.3)·Ry(0.2)·Rx(0.1) applied to e_x: (cθcψ, cθsψ, −sθ)
    close([r[0][0], r[1][0], r[2][0]], [Math.cos(0.2) * Math.cos(0.3), Math.cos(0.2) * Math.sin(0.3), -Math.sin(0.2)]);
  });

  it("draws thrust as kb·ω² and spins rotors their own way", () => {
    expect(thrustArrow(1.5e-5, 442.9, 1)).toBeCloseTo(1.5e-5 * 442.9 * 442.9, 9);
    // The plant's own thrust, at the same 5 cm per newton.
    expect(thrustLength(2)).toBeCloseTo(0.1, 12);
    expect(thrustArrow(1.5e-5, 400)).toBeCloseTo(thrustLength(1.5e-5 * 400 * 400), 12);
    expect(visibleSpinRate(400, 0)).toBeGreaterThan(0);
    expect(visibleSpinRate(400, 2)).toBeLessThan(0);
  });
});

describe("series playback", () => {
  const s = Series.fromColumns({
    time: [0, 1, 2],
    x: [0, 1, 2], y: [0, 0, 0], z: [1, 1, 1],
    phi: [0, 0, 0], theta: [0, 0.1, 0.2], psi: [0, 0, 0],
    omega1: [400, 500, 600], omega2: [400, 500, 600], omega3: [400, 500, 600], omega4: [400, 500, 600],
  });

  it("interpolates between samples and clamps at the ends", () => {
    close(s.frameAt(0.5).position, [0.5, 0, 1]);
    expect(s.frameAt(1.5).omega[0]).toBeCloseTo(550);
    close(s.frameAt(-1).position, [0, 0, 1]);
    close(s.frameAt(5).position, [2, 0, 1]);
    expect(s.hasReference).toBe(false);
  });

  it("restarts a live series when time goes back", () => {
    const live = new Series();
    const f = (t: number) => ({ time: t, position: [t, 0, 0] as [number, number, number], attitude: [0, 0, 0] as [number, number, number], omega: [0, 0, 0, 0] as [number, number, number, number] });
    live.push(f(0));
    live.push(f(1));
    live.push(f(0.5));
    expect(live.length).toBe(1);
  });
});

describe("thrust and battery", () => {
  const base = {
    time: [0, 1, 2],
    x: [0, 0, 0], y: [0, 0, 0], z: [1, 1, 1], phi: [0, 0, 0], theta: [0, 0, 0], psi: [0, 0, 0],
  };
  type Frame = Parameters<Series["push"]>[0];
  const frame = (t: number, extra: Partial<Frame> = {}): Frame => ({
    time: t, position: [0, 0, 1], attitude: [0, 0, 0], omega: [400, 400, 400, 400], ...extra,
  });

  it("interpolates the plant's thrust and battery in a replay that has them", () => {
    const s = Series.fromColumns({
      ...base,
      thrust1: [1, 2, 3], thrust2: [1, 2, 3], thrust3: [1, 2, 3], thrust4: [2, 4, 6],
      battery_voltage: [16, 15, 14], battery_current: [10, 12, 14], battery_soc: [1, 0.9, 0.8], battery_power: [160, 180, 196],
    });
    const f = s.frameAt(0.5);
    close(f.thrust!, [1.5, 1.5, 1.5, 3]);
    close(f.battery!, [15.5, 11, 0.95]);
    expect(f.batteryPower).toBeCloseTo(170);
    expect(s.thrust).not.toBeNull();
    expect(s.hasBattery).toBe(true);
  });

  it("has neither without the columns, no battery while its voltage is 0 everywhere", () => {
    const plain = Series.fromColumns(base);
    expect(plain.thrust).toBeNull();
    expect(plain.battery).toBeNull();
    expect(plain.frameAt(1).thrust).toBeUndefined();
    expect(plain.frameAt(1).battery).toBeUndefined();
    const off = Series.fromColumns({
      ...base,
      thrust1: [1, 1, 1], thrust2: [1, 1, 1], thrust3: [1, 1, 1], thrust4: [1, 1, 1],
      battery_voltage: [0, 0, 0], battery_current: [0, 0, 0], battery_soc: [0, 0, 0], battery_power: [0, 0, 0],
    });
    expect(off.thrust).not.toBeNull();
    expect(off.hasBattery).toBe(false);
    expect(off.frameAt(1).battery).toBeUndefined();
  });

  it("live: zeros are not given; a battery from the first frame with a voltage, until the run starts over", () => {
    const live = new Series();
    // A QFT1 datagram, or a plant without the propulsion model: zeros.
    live.push(frame(0, { thrust: [0, 0, 0, 0], battery: [0, 0, 0] }));
    expect(live.thrust).toBeNull();
    expect(live.hasBattery).toBe(false);
    expect(live.frameAt(0).thrust).toBeUndefined();
    live.push(frame(1, { thrust: [2, 2, 2, 2], battery: [16, 10, 0.9] }));
    expect(live.hasBattery).toBe(true);
    close(live.frameAt(1).thrust!, [2, 2, 2, 2]);
    close(live.frameAt(1).battery!, [16, 10, 0.9]);
    // A frame without the fields (an older server) counts as zeros.
    live.push(frame(2));
    close(live.frameAt(2).battery!, [0, 0, 0]);
    live.push(frame(0.5));
    expect(live.hasBattery).toBe(false);
    expect(live.thrust).toBeNull();
  });
});

describe("range-finder rays", () => {
  it("leave the centre along the body directions turned by the attitude, as long as the range", () => {
    // Yawed a quarter turn: forward is +y, right (body −y) is +x.
    const pose = { position: [1, 2, 3] as [number, number, number], attitude: [0, 0, Math.PI / 2] as [number, number, number] };
    const rays = rayEnds(pose, ARDUPILOT_RAYS, [2, 10, 10, 10, 10, 3], 10);
    close(rays[0].from, [1, 2, 3]);
    close(rays[0].to, [1, 4, 3]);
    close(rays[1].to, [11, 2, 3]);
    close(rays[5].to, [1, 2, 0]);
    expect(rays.map((r) => r.hit)).toEqual([true, false, false, false, false, true]);
  });

  it("tip with the vehicle: pitched, the down ray leans back under it", () => {
    const pose = { position: [0, 0, 1] as [number, number, number], attitude: [0, 0.3, 0] as [number, number, number] };
    const [down] = rayEnds(pose, [[0, 0, -1]], [1], 10);
    close(down.to, [-Math.sin(0.3), 0, 1 - Math.cos(0.3)]);
  });
});
