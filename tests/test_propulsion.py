"""The blade-element momentum propeller (propulsion/src/bemt.rs, through `quadfmu
propeller`) against an independent BEM code, WISDEM's CCBlade, on the same geometry and
polar; and against the UIUC database's measurements of the same propeller, the error
stated (the polar was chosen before the comparison, not fitted to it)."""

import importlib.util
import pathlib
import subprocess
import sys
import types

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PROP = ROOT / "propulsion" / "propellers" / "apcsf-10x4.7.toml"
MEASURED = ROOT / "propulsion" / "propellers" / "apcsf-10x4.7.uiuc.txt"
RHO = 1.225


def table(quadfmu_bin, tmp_path, rpm, ratios, annuli=40):
    out = tmp_path / f"prop_{rpm}_{annuli}.csv"
    r = subprocess.run([quadfmu_bin, "propeller", PROP, "--rpm", str(rpm), "--annuli", str(annuli),
                        "--advance-ratio", ",".join(map(str, ratios)), "--csv", out],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2), r.stdout


def ccblade():
    """CCBlade alone: WISDEM's package __init__ imports OpenMDAO and the whole WISDEM stack,
    which tests/requirements-nodeps.txt does not install."""
    spec = importlib.util.find_spec("wisdem")
    if spec is None:
        pytest.skip("wisdem is not installed (tests/requirements-nodeps.txt)")
    if "wisdem" not in sys.modules:
        package = types.ModuleType("wisdem")
        package.__path__ = list(spec.submodule_search_locations)
        sys.modules["wisdem"] = package
    from wisdem.ccblade.ccblade import CCAirfoil, CCBlade
    return CCAirfoil, CCBlade


def read_toml():
    import tomllib
    return tomllib.loads(PROP.read_text())


def polar(alpha, a):
    """propulsion/src/airfoil.rs's polar, written again from its formulas."""
    cl_lin = a["lift_slope"] * (alpha - np.radians(a["zero_lift_angle_deg"]))
    cd_att = a["cd_min"] + a["drag_k"] * (cl_lin - a["cl_at_cd_min"]) ** 2
    m, s = a["stall_transition"], np.radians(a["stall_angle_deg"])
    e1, e2 = np.exp(-m * (alpha - s)), np.exp(m * (alpha + s))
    with np.errstate(over="ignore", invalid="ignore"):
        sigma = np.where(np.isfinite(e1) & np.isfinite(e2), (1 + e1 + e2) / ((1 + e1) * (1 + e2)), 1.0)
    sin, cos = np.sin(alpha), np.cos(alpha)
    cl = (1 - sigma) * cl_lin + sigma * 2 * np.sign(alpha) * sin**2 * cos
    cd = (1 - sigma) * cd_att + sigma * a["cd_90"] * sin**2
    return cl, cd


def test_bemt_matches_ccblade_on_the_same_propeller_and_polar(quadfmu_bin, tmp_path):
    """CCBlade is a wind-turbine code: its angle of attack is φ − θ and its loads point
    downstream and along the rotation. A propeller is fed to it with the axial speed and
    pitch angles as they are and the polar mirrored, c_l(α) → −c_l(−α), c_d(α) → c_d(−α);
    then thrust and torque come out negative. It returns no load at an axial speed of 0:
    hover is 1e-4 m/s there (0.01 % from hover)."""
    CCAirfoil, CCBlade = ccblade()
    p = read_toml()
    radius, hub = p["radius"], p["hub_radius"]
    geo = np.array(p["geometry"])
    n, rpm = 400, 5000.0
    edges = np.linspace(hub, radius, n + 1)
    r = 0.5 * (edges[1:] + edges[:-1])
    # The Rust model's sections: linear in r between rows, the end rows' values beyond.
    chord = np.interp(r / radius, geo[:, 0], geo[:, 1]) * radius
    beta = np.interp(r / radius, geo[:, 0], geo[:, 2])
    alpha_deg = np.linspace(-180, 180, 2881)
    cl, cd = polar(-np.radians(alpha_deg), p["airfoil"])
    af = CCAirfoil(alpha_deg, [], -cl, cd)
    rotor = CCBlade(r, chord, beta, [af] * n, hub, radius, B=p["blades"], rho=RHO, mu=1.81206e-5,
                    precone=0.0, tilt=0.0, yaw=0.0, shearExp=0.0, hubHt=1.0, nSector=1,
                    tiploss=True, hubloss=False, wakerotation=True, usecd=True)
    ratios = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
    ours, _ = table(quadfmu_bin, tmp_path, rpm, ratios, annuli=n)
    nd = rpm / 60 * 2 * radius
    speeds = [max(j * nd, 1e-4) for j in ratios]
    loads, _ = rotor.evaluate(speeds, [rpm] * len(speeds), [0.0] * len(speeds))
    thrust, power = -np.asarray(loads["T"]), -np.asarray(loads["P"])
    print("J, T ours/CCBlade, P ours/CCBlade:")
    for k, j in enumerate(ratios):
        print(f"{j:.2f} {ours[k, 4]:.5f} {thrust[k]:.5f} {ours[k, 6]:.4f} {power[k]:.4f}")
    # Where each section has one balance (J ≥ 0.1 here) the two codes agree to 0.2 % of
    # the static values (both sums converge in the annuli: midpoints, CCBlade's trapezoids
    # with zero load at hub and tip). In hover the inner sections, near stall, balance
    # both attached and stalled: this model takes the attached balance (the largest inflow
    # angle, docs/propulsion.md), CCBlade's bracketed solve lands on stalled ones at some
    # of them: our thrust is 1.3 % and power 0.4 % above CCBlade's there. At J = 0.5 the
    # root sections are deep in negative stall, where CCBlade reads the polar from its
    # spline: 0.7 % and 1 % apart.
    unique = (np.array(ratios) >= 0.1) & (np.array(ratios) <= 0.4)
    np.testing.assert_allclose(ours[unique, 4], thrust[unique], rtol=0, atol=2e-3 * thrust[0])
    np.testing.assert_allclose(ours[unique, 6], power[unique], rtol=0, atol=2e-3 * power[0])
    assert thrust[0] < ours[0, 4] < 1.015 * thrust[0] and abs(ours[0, 6] / power[0] - 1) < 0.006
    np.testing.assert_allclose(ours[1:, 4], thrust[1:], rtol=0.015)
    np.testing.assert_allclose(ours[1:, 6], power[1:], rtol=0.015)


def measured():
    """The UIUC static table (rpm, CT, CP) and the J sweeps {rpm: (J, CT, CP)}."""
    static, sweeps, part = [], {}, None
    for line in MEASURED.read_text().splitlines():
        if line.startswith("# STATIC"):
            part = static
        elif line.startswith("# JSWEEP"):
            part = sweeps.setdefault(int(line.split()[2]), [])
        elif line.startswith("#") or not line.strip():
            continue
        elif part is not None:
            part.append([float(x) for x in line.split()[:3]])
    return np.array(static), {k: np.array(v) for k, v in sweeps.items()}


def test_bemt_against_the_uiuc_measurements_of_the_apc_10x4_7(quadfmu_bin, tmp_path):
    """Static thrust and power over 2400–6500 rpm and C_T, C_P against J at 5018 rpm. The
    errors printed are what the model gives (an a-priori NACA 4412 polar, no Reynolds-number
    effects): the bounds hold them with a margin, so a change of the model that moves them
    shows here."""
    static, sweeps = measured()
    errors = []
    for rpm, ct, cp in static[::3]:
        ours, _ = table(quadfmu_bin, tmp_path, rpm, [0.0])
        errors.append((0.0, ours[0, 1] / ct - 1, ours[0, 2] / cp - 1))
    sweep = sweeps[5018]
    keep = sweep[:, 1] > 0.03      # where thrust is well above the balance's noise
    ours, _ = table(quadfmu_bin, tmp_path, 5018, sweep[keep, 0].round(4).tolist())
    errors += [(j, o_ct / ct - 1, o_cp / cp - 1)
               for (j, ct, cp), o_ct, o_cp in zip(sweep[keep], ours[:, 1], ours[:, 2])]
    e = np.array(errors)
    print("J, CT error, CP error:")
    for row in e:
        print(f"{row[0]:.3f} {row[1]:+.3f} {row[2]:+.3f}")
    ct_static, cp_static = e[e[:, 0] == 0.0, 1], e[e[:, 0] == 0.0, 2]
    print(f"static: CT {ct_static.mean():+.1%}, CP {cp_static.mean():+.1%}; "
          f"J sweep: CT {e[e[:, 0] > 0, 1].mean():+.1%}, CP {e[e[:, 0] > 0, 2].mean():+.1%}")
    # Measured: static CT -10 % (2400 rpm) to -27 % (6200 rpm; the measurements gain with
    # Reynolds number, the model has none), CP -22 % to -36 %; against J at 5018 rpm CT
    # -21 % at J = 0.12 growing to -65 % at J = 0.52 (where little thrust is left), CP
    # -28 % to -52 %. The model under-predicts throughout: the a-priori polar lifts less
    # than APC's thin cambered sections.
    static_rows, sweep_rows = e[:, 0] == 0.0, (e[:, 0] > 0) & (e[:, 0] <= 0.4)
    assert np.all((-0.32 < e[static_rows, 1]) & (e[static_rows, 1] < -0.05)), e
    assert np.all((-0.42 < e[static_rows, 2]) & (e[static_rows, 2] < -0.15)), e
    assert np.all((-0.42 < e[sweep_rows, 1]) & (e[sweep_rows, 1] < -0.15)), e
    assert np.all((-0.40 < e[sweep_rows, 2]) & (e[sweep_rows, 2] < -0.22)), e


def test_the_propeller_command_refuses_what_it_cannot_use(quadfmu_bin, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(PROP.read_text().replace("blades = 2", "blades = 0"))
    r = subprocess.run([quadfmu_bin, "propeller", bad], capture_output=True, text=True)
    assert r.returncode == 2 and "blades is 0" in r.stderr, r.stderr
    r = subprocess.run([quadfmu_bin, "propeller", PROP, "--advance-ratio=-1"], capture_output=True, text=True)
    assert r.returncode == 2 and ">= 0" in r.stderr, r.stderr


def test_hover_gives_the_seed_vehicle_its_kb_order(quadfmu_bin, tmp_path):
    """The APC 10x4.7 at the seed vehicle's hover (4230 rpm) lifts ~ m g/4 = 2.9 N: the
    propeller the seed's 1.2 kg, kb = 1.5e-5 vehicle would carry."""
    _, text = table(quadfmu_bin, tmp_path, 4230, [0.0])
    kb = float(text.split("kb = ")[1].split()[0])
    assert 1.0e-5 < kb < 1.6e-5, text


# The seed circle with propulsion as it is, in three masters.

SYSTEM = ROOT / "target" / "fmu" / "CircleTrackingPropulsion.ssp"


def figures(r):
    t = r["time"]
    w = (t >= 3.0 - 1e-9) & (t <= 10.0 + 1e-9)
    return [float(np.sqrt(np.mean((r[f"plant.{a}"][w] - r[f"trajectory.{a}_ref"][w]) ** 2))) for a in "xyz"], w


@pytest.fixture(scope="module")
def propulsion_runs(quadfmu_bin, tmp_path_factory):
    sys.path.insert(0, str(ROOT))
    from evaluation import masters
    from master_helpers import read_csv, run

    out = tmp_path_factory.mktemp("propulsion") / "run.csv"
    done = run(quadfmu_bin, "run", SYSTEM, "--strict", "--quiet", "--out", out)
    assert done.returncode == 0 and "warning" not in done.stderr, done.stderr
    return {"native": read_csv(out), "fmpy_ssp": masters.fmpy_ssp(str(SYSTEM)), "libcosim": masters.libcosim(str(SYSTEM))}


@pytest.mark.parametrize("master", ["native", "fmpy_ssp", "libcosim"])
def test_the_seed_circle_on_bemt_motors_and_battery_meets_the_seed_bounds(propulsion_runs, master):
    """The seed's bounds (RMS x, y ≤ 0.04 m, z ≤ 0.03 m from 3 to 10 s), the battery
    drained a little, the rotors' thrusts carrying the vehicle."""
    r = propulsion_runs[master]
    rms, w = figures(r)
    assert rms[0] <= 0.04 and rms[1] <= 0.04 and rms[2] <= 0.03, rms
    soc, volts, amps = r["plant.battery_soc"], r["plant.battery_voltage"], r["plant.battery_current"]
    assert soc[0] == pytest.approx(1.0, abs=1e-4) and 0.9 < soc[-1] < soc[0], soc[-1]
    assert np.all((volts[w] > 14.0) & (volts[w] < 16.8)) and 3.0 < amps[w].mean() < 15.0, (volts[w].min(), amps[w].mean())
    thrust = sum(r[f"plant.thrust[{i}]"] for i in range(1, 5))
    assert thrust[w].mean() == pytest.approx(1.2 * 9.81, rel=0.05)


def test_the_masters_fly_the_propulsion_system_alike(propulsion_runs):
    """From 3 s on within 2 cm of quadfmu run (fmpy.ssp 4 cm: it hands the plant its
    inputs' start values first, so its rotors spin up from rest where the others' start at
    the controller's command; 1 cm by the end), and the same charge to 3e-3."""
    a = propulsion_runs["native"]
    for other, within in (("fmpy_ssp", 0.04), ("libcosim", 0.02)):
        b = propulsion_runs[other]
        n = min(len(a["time"]), len(b["time"]))
        late = a["time"][:n] >= 3.0
        gap = np.abs(a["plant.x"][:n][late] - b["plant.x"][:n][late])
        assert gap.max() < within and gap[-1] < 0.01, (other, gap.max(), gap[-1])
        # (fmpy's spin-up from rest draws 0.2 % of the charge more.)
        assert abs(a["plant.battery_soc"][n - 1] - b["plant.battery_soc"][n - 1]) < 3e-3, other


def test_a_nearly_empty_battery_in_compare(quadfmu_bin, tmp_path):
    """`quadfmu compare` with battery-100% against battery-15%: each controller flies both,
    and the nearly empty battery, its voltage lower, leaves less thrust margin."""
    from master_helpers import run

    done = run(quadfmu_bin, "compare", "--controllers", "CascadedPid,Lqr", "--trajectories", "circle",
               "--conditions", "battery-100%,battery-15%", "--set", "controller.kb=1.2465e-5",
               "--set", "controller.kd=1.7729e-7", "--out", tmp_path, "--quiet")
    assert done.returncode == 0, done.stderr
    import csv
    rows = list(csv.DictReader((tmp_path / "compare.csv").open()))
    assert {(r["controller"], r["condition"]) for r in rows} == {
        (c, k) for c in ("CascadedPid", "Lqr") for k in ("battery-100%", "battery-15%")}
    assert all(r["error"] == "" for r in rows), rows
    # The same flight at a lower bus voltage is not the same flight.
    for c in ("CascadedPid", "Lqr"):
        full, low = (next(r for r in rows if r["controller"] == c and r["condition"] == k)
                     for k in ("battery-100%", "battery-15%"))
        assert full["rms_z"] != low["rms_z"], (full, low)


def test_hover_endurance_grows_with_capacity_and_falls_with_payload(tmp_path):
    """examples/endurance_sweep.py on small batteries: endurance rises with the capacity
    and falls with the payload, and is the open-circuit energy over the power less the
    battery's losses (within 15 %)."""
    sys.path.insert(0, str(ROOT / "examples"))
    import endurance_sweep

    table = endurance_sweep.main(["--capacity", "0.1", "0.2", "--payload", "0", "0.3", "--out", str(tmp_path / "e")])
    e = table.set_index(["capacity_Ah", "payload_kg"])["endurance_s"]
    assert e[(0.2, 0.0)] > 1.8 * e[(0.1, 0.0)] and e[(0.1, 0.3)] < e[(0.1, 0.0)], e
    ratio = table["endurance_s"] / table["energy_over_power_s"]
    assert np.all((ratio > 0.85) & (ratio < 1.0)), table
    assert (tmp_path / "e.png").is_file()
