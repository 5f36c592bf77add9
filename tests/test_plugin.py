"""The engine plugin quadroar.lowre (mj/native/plugin.c): its resistances against independent formulas,
the same runs as the callback for every fluid model, models with different fluids on threads, MJCF files
that swim in a plain MuJoCo process (models/quadroar.xml, examples/three_spheres.xml), and its errors."""

import contextlib
import math
import re
import subprocess
import sys
import threading
from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy import integrate, special

from quadroar_mj import fluids, forces, scenario
from quadroar_mj.backends import mujoco as mjb
from quadroar_mj.mj import build, plugin
from quadroar_mj.mj import drag as mjdrag
from quadroar_mj.regime import Regime
from quadroar_mj.swimmer import Swimmer

ROOT = Path(__file__).resolve().parents[1]
THREE_SPHERES = ROOT / "examples" / "three_spheres.xml"


def ellipsoid_reference(s, mu):
    """Oberbeck's ellipsoid resistances from scipy's Carlson integrals (an independent implementation)."""
    q = np.asarray(s, dtype=float) ** 2
    chi = 2.0 * special.elliprf(*q)
    alpha = [2.0 / 3.0 * special.elliprd(q[(i + 1) % 3], q[(i + 2) % 3], q[i]) if q[i] > 0 else 0.0 for i in range(3)]
    out = np.empty(6)
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        out[i] = 16 * math.pi * mu / (chi + q[i] * alpha[i])
        out[3 + i] = 16 * math.pi * mu / 3 * (q[j] + q[k]) / (q[j] * alpha[j] + q[k] * alpha[k])
    return out


def test_ellipsoid_resistances_match_scipys_carlson_integrals():
    rng = np.random.default_rng(5)
    for _ in range(50):
        s, mu = rng.uniform(0.01, 3.0, size=3), rng.uniform(0.1, 10)
        np.testing.assert_allclose(plugin.ellipsoid_resistance(s, mu), ellipsoid_reference(s, mu), rtol=2e-14)


def test_the_ellipsoid_reaches_the_papers_disk_and_stokes_sphere():
    disk = [32 / 3, 32 / 3, 16, 32 / 3, 32 / 3, 32 / 3]
    np.testing.assert_allclose(plugin.ellipsoid_resistance([1, 1, 0], 1.0), disk, rtol=1e-15)
    # a thin oblate ellipsoid approaches it linearly in its thickness
    thin = plugin.ellipsoid_resistance([1, 1, 1e-6], 1.0)
    assert 1e-7 < np.max(np.abs(thin / disk - 1)) < 1e-5
    sphere = [6 * math.pi * 0.5 * 2] * 3 + [8 * math.pi * 0.5 * 8] * 3  # mu = 0.5, a = 2
    np.testing.assert_allclose(plugin.ellipsoid_resistance([2, 2, 2], 0.5), sphere, rtol=1e-15)


def test_prolate_spheroid_matches_its_closed_forms_and_slender_body_theory():
    c, r = 5.0, 1.0
    e = math.sqrt(1 - (r / c) ** 2)
    log = math.log((1 + e) / (1 - e))
    along = 16 * math.pi * c * e**3 / ((1 + e**2) * log - 2 * e)  # Happel & Brenner 4-30.x, Chwang & Wu
    across = 32 * math.pi * c * e**3 / ((3 * e**2 - 1) * log + 2 * e)
    got = plugin.ellipsoid_resistance([r, r, c], 1.0)
    np.testing.assert_allclose(got[[2, 0, 1]], [along, across, across], rtol=1e-13)
    # slender: the leading terms of slender-body theory, 1 / ln(2c/r) corrections included
    c, r = 1.0, 1e-3
    L = math.log(2 * c / r)
    slender = [8 * math.pi * c / (L + 0.5), 4 * math.pi * c / (L - 0.5), 8 * math.pi * c**3 / (3 * (L - 0.5))]
    got = plugin.ellipsoid_resistance([r, r, c], 1.0)
    np.testing.assert_allclose(got[[0, 2, 3]], slender, rtol=1e-4)


def _model(body: str, config: dict[str, str], timestep=0.001):
    spec = mujoco.MjSpec.from_string(f"<mujoco><option timestep='{timestep}'/><worldbody>{body}</worldbody></mujoco>")
    plugin.declare(spec, config)
    return spec.compile()


def test_each_shape_gets_its_resistance_from_its_site():
    body = (
        "<body><freejoint/><geom size='1' mass='1'/>"
        "<site name='disk' size='0.5'/><site name='ball' size='2'/>"
        "<site name='egg' type='ellipsoid' size='1 2 3'/><site name='rod' type='capsule' size='0.1 2'/></body>"
    )
    config = {"viscosity": "2", "disks": "disk", "spheres": "ball", "ellipsoids": "egg", "capsules": "rod"}
    m = _model(body, config)
    names, coefs = plugin.bodies(m, mujoco.MjData(m))
    assert names == ("disk", "ball", "egg", "rod")
    np.testing.assert_allclose(coefs[0], 2 * np.array([16 / 3, 16 / 3, 8, 4 / 3, 4 / 3, 4 / 3]), rtol=1e-15)
    np.testing.assert_allclose(coefs[1], [24 * math.pi] * 3 + [128 * math.pi] * 3, rtol=1e-15)
    np.testing.assert_allclose(coefs[2], ellipsoid_reference([1, 2, 3], 2.0), rtol=2e-14)
    np.testing.assert_allclose(coefs[3], ellipsoid_reference([0.1, 0.1, 2.1], 2.0), rtol=2e-14)


def test_the_force_is_minus_the_resistance_times_the_twist_in_the_sites_axes():
    body = (
        "<body><freejoint/><geom size='1' mass='1'/>"
        "<site name='egg' type='ellipsoid' size='1 2 3' euler='0.3 0.2 0.1'/></body>"
    )
    m = _model(body, {"viscosity": "1.5", "ellipsoids": "egg"})
    d = mujoco.MjData(m)
    rng = np.random.default_rng(2)
    d.qvel[:] = rng.normal(size=6)
    mujoco.mj_forward(m, d)
    R = d.site_xmat[0].reshape(3, 3)
    c = ellipsoid_reference([1, 2, 3], 1.5)
    v, w = d.qvel[:3], d.xmat[1].reshape(3, 3) @ d.qvel[3:]  # a free joint's angular velocity: body frame
    force = -R @ (c[:3] * (R.T @ v))
    torque = -R @ (c[3:] * (R.T @ w))
    expected = np.zeros(6)
    mujoco.mj_applyFT(m, d, force, torque, d.site_xpos[0], 1, expected)
    np.testing.assert_allclose(d.qfrc_passive, expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    ("config", "message"),
    [
        ({"viscosity": "1", "spheres": "nowhere"}, "no site named 'nowhere' (config key spheres)"),
        ({"viscosity": "-1"}, "viscosity must be a positive number"),
        ({"viscosity": "1", "interactions": "oseen"}, "interactions must be none or rpy, got 'oseen'"),
        ({"viscosity": "1", "disks": "D1", "spheres": "D1"}, "site 'D1' is listed twice (config key spheres)"),
        ({"viscosity": "1", "model": "stokes"}, "model must be free_space, host or disk_walls, got 'stokes'"),
    ],
)
def test_a_bad_configuration_is_refused_and_says_why(config, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        _model("<body><freejoint/><geom size='1' mass='1'/><site name='D1' size='1'/></body>", config)


# --- the same runs as the callback, for every fluid model ---------------------------------------------


@pytest.mark.parametrize("name", ["fig5a", "fig5a_oseen", "fig5a_stokes", "wall_slide", "wall_stokes"], ids=lambda s: s)
def test_the_plugin_gives_the_callbacks_run_to_the_bit(name):
    scn = scenario.load(ROOT / "scenarios" / f"{name}.yaml", overrides={"duration.periods": 1})
    assert scn.mujoco.drag == "plugin"
    t = np.linspace(0, scn.program.period, 5)
    regime = Regime(steps_per_period=32, extrapolate=False, tolerance=0.0)
    runs = [mjb.simulate(scn, t, regime=regime, drag=path) for path in ("plugin", "native")]
    assert np.array_equal(runs[0].position, runs[1].position)
    assert np.array_equal(runs[0].quaternion, runs[1].quaternion)
    assert np.linalg.norm(runs[0].position[-1]) > 1e-3  # it swam


def test_the_walls_model_on_the_plugin():
    scn = scenario.load(
        ROOT / "scenarios" / "wall_slide.yaml", overrides={"fluid.model": "walls", "duration.periods": 1}
    )
    t = np.linspace(0, scn.program.period, 3)
    regime = Regime(steps_per_period=32, extrapolate=False, tolerance=0.0)
    runs = [mjb.simulate(scn, t, regime=regime, drag=path) for path in ("plugin", "native")]
    assert np.array_equal(runs[0].position, runs[1].position)


def test_the_plugins_own_free_space_drag_equals_the_registered_one():
    """The C free-space path (the MJCF's configuration) against quadroar_mj's registered fluid."""
    fluid = fluids.FreeSpace(1.3)
    built = build.build(Swimmer(a=0.8), fluid, timestep=0.05, drag="plugin")
    spec = built.spec  # compiled already: edited into a second model
    plugin.instances(spec)[0].config = {"viscosity": "1.3"}  # disks: every site named D<digits>
    own = spec.compile()
    own.body_mass[:], own.body_inertia[:] = built.model.body_mass, built.model.body_inertia
    own.dof_armature[:] = built.model.dof_armature
    rng = np.random.default_rng(4)
    ctrl = rng.uniform(-0.5, 0.5, size=(200, built.model.nu))
    runs = []
    for model, registered in ((built.model, True), (own, False)):
        d = mujoco.MjData(model)
        with mjdrag.PluginDrag(model, fluid) if registered else contextlib.nullcontext():
            for u in ctrl:
                d.ctrl[:] = u
                mujoco.mj_step(model, d)
        runs.append(d.qpos.copy())
    assert np.linalg.norm(runs[0][:3]) > 1e-2
    np.testing.assert_allclose(runs[1], runs[0], rtol=0, atol=1e-12)


def _step(model, ctrl, out, key):
    d = mujoco.MjData(model)
    for u in ctrl:
        d.ctrl[:] = u
        mujoco.mj_step(model, d)
    out[key] = d.qpos.copy()


def test_two_models_with_different_fluids_step_on_two_threads_without_a_callback():
    sw = Swimmer()
    fluid_a, fluid_b = fluids.FreeSpace(1.0), fluids.make("stokes", mu=1.0)
    a = build.build(sw, fluid_a, timestep=0.05, drag="plugin")
    b = build.build(sw, fluid_b, timestep=0.05, drag="plugin")
    ctrl = np.random.default_rng(6).uniform(-0.5, 0.5, size=(150, a.model.nu))
    with mjdrag.PluginDrag(a.model, fluid_a), mjdrag.PluginDrag(b.model, fluid_b):
        assert mujoco.get_mjcb_passive() is None
        alone: dict = {}
        _step(a.model, ctrl, alone, "a")
        _step(b.model, ctrl, alone, "b")
        together: dict = {}
        threads = [threading.Thread(target=_step, args=(m.model, ctrl, together, k)) for m, k in ((a, "a"), (b, "b"))]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    assert mujoco.get_mjcb_passive() is None
    assert np.array_equal(together["a"], alone["a"]) and np.array_equal(together["b"], alone["b"])
    assert np.linalg.norm(alone["a"][:3] - alone["b"][:3]) > 1e-3  # the two fluids differ


# --- MJCF files in a plain MuJoCo process ----------------------------------------------------------


def test_quadroar_xml_swims_in_a_plain_mujoco_process_under_its_servos():
    """`import mujoco` alone registers the plugin (the entry point); the file's own fluid and matched
    inertia make it swim as the analytic solver says, to the file's servo tracking (a few %)."""
    import quadroar_mj as qm

    scn = qm.load("fig5a", overrides={"duration.periods": 4})
    ref = qm.run(scn, backend="analytic")
    times = np.arange(128) * (ref.t[-1] / 128)
    q, r = scn.program.shape(times)
    ctrl = np.c_[q[:, :1], q] + 10.0 * np.c_[r[:, :1], r]  # ctrl = q_ref + (kv / kp) q_ref', both slides +s
    code = (
        "import sys, numpy as np, mujoco\n"
        f"m = mujoco.MjModel.from_xml_path({str(ROOT / 'models' / 'quadroar.xml')!r})\n"
        "d = mujoco.MjData(m)\n"
        "ctrl = np.array(eval(sys.stdin.read()))\n"
        "for u in ctrl:\n"
        "    d.ctrl[:] = u\n"
        "    mujoco.mj_step(m, d)\n"
        "print(mujoco.get_mjcb_passive() is None, *d.qpos[:3])\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], input=repr(ctrl.tolist()), capture_output=True, text=True, check=True
    )
    none, *position = out.stdout.split()
    assert none == "True"
    position = np.array([float(x) for x in position])
    assert np.linalg.norm(position - ref.position[-1]) < 0.05 * np.linalg.norm(ref.position[-1])


def _three_spheres(interactions: str, periods: int = 6, d=0.5, omega=2 * math.pi):
    """The example's swimmer driven by u1 = d cos(wt), u2 = d sin(wt): (middle sphere's x per sample, arm
    extensions (n, 2), time step)."""
    spec = mujoco.MjSpec.from_file(str(THREE_SPHERES))
    config = dict(plugin.instances(spec)[0].config)
    config["interactions"] = interactions
    plugin.instances(spec)[0].config = config
    m = spec.compile()
    data = mujoco.MjData(m)
    tau = -m.actuator_biasprm[0, 2] / m.actuator_gainprm[0, 0]
    n = int(round(periods * 2 * math.pi / omega / m.opt.timestep))
    x, arms = np.empty(n + 1), np.empty((n + 1, 2))
    x[0], arms[0] = data.qpos[0], data.qpos[7:9]
    for k in range(n):
        t = data.time
        u = np.array([d * math.cos(omega * t), d * math.sin(omega * t)])
        du = np.array([-d * omega * math.sin(omega * t), d * omega * math.cos(omega * t)])
        data.ctrl[:] = u + tau * du
        mujoco.mj_step(m, data)
        x[k + 1], arms[k + 1] = data.qpos[0], data.qpos[7:9]
    return x, arms, m.opt.timestep


def _golestanian_ajdari(arms, dt, a=0.1, L=10.0):
    """V = K <u1 u2' - u1' u2>, K = (a / 6) (1/L1^2 + 1/L2^2 - 1/(L1 + L2)^2) (Golestanian & Ajdari, PRE 77,
    036308, 2008), on the arm extensions as realised, over their last period."""
    u1, u2 = arms[:, 0], arms[:, 1]
    area = np.trapezoid(u1 * np.gradient(u2, dt) - np.gradient(u1, dt) * u2, dx=dt) / (dt * (len(u1) - 1))
    return (a / 6) * (2 / L**2 - 1 / (2 * L) ** 2) * area


def _rpy_reference(d=0.5, omega=2 * math.pi, a=0.1, L=10.0, periods=1):
    """The same swimmer with prescribed arms, solved independently: RPY mobility of three equal spheres
    on a line (numpy), force free, integrated by scipy to 1e-12."""

    def velocity(t, x):
        u1, u2 = d * math.cos(omega * t), d * math.sin(omega * t)
        du1, du2 = -d * omega * math.sin(omega * t), d * omega * math.cos(omega * t)
        pos = np.array([-(L + u1), 0.0, L + u2])
        M = np.eye(3) / (6 * math.pi * a)
        for i in range(3):
            for j in range(3):
                if i != j:
                    r = abs(pos[i] - pos[j])
                    M[i, j] = (1 / (8 * math.pi * r)) * ((1 + 2 * a * a / (3 * r * r)) + (1 - 2 * a * a / (r * r)))
        # unknowns: the middle sphere's velocity V; the outer ones move at V - u1', V + u2'; forces sum to zero
        R = np.linalg.inv(M)
        rel = np.array([-du1, 0.0, du2])
        return [-(R @ rel).sum() / R.sum()]

    sol = integrate.solve_ivp(velocity, (0, periods * 2 * math.pi / omega), [0.0], rtol=1e-12, atol=1e-14)
    return sol.y[0, -1] / (periods * 2 * math.pi / omega)


def test_three_sphere_swimmer_swims_at_golestanian_ajdaris_speed_with_interactions_only():
    x, arms, dt = _three_spheres("rpy")
    per = int(round(1.0 / dt))
    speed = (x[-1] - x[-1 - per]) / (per * dt)
    theory = _golestanian_ajdari(arms[-1 - per :], dt)
    assert theory > 0 and abs(speed / theory - 1) < 0.02
    # the independent solution with prescribed arms: the plugin's RPY, inertia and tracking
    assert abs(speed / _rpy_reference() - 1) < 5e-4  # measured 3.4e-5; GA itself is 0.9 % below (a / L = 0.01)
    x_off, _, _ = _three_spheres("none", periods=2)
    assert abs(x_off[-1] - x_off[-1 - per]) < 1e-6 * abs(speed) * per * dt  # measured 2.5e-10


@pytest.mark.parametrize("name", ["oseen", "stokes", "stokes_walls", "disk_walls"])
def test_the_backends_compiled_evaluation_is_the_fluid_models(name):
    """mj.drag.CompiledFluid (a coupled model through its native entry point, what the MuJoCo backend
    evaluates from Python) against the model's own resistance and wrenches."""
    walls = np.array([[0.0, 0.0, 1.0, -7.0]])  # the plane x3 = -7, the fluid above
    model = name.split("_")[0] if name != "disk_walls" else name
    fluid = fluids.make(model, mu=1.3, walls=walls if name in ("stokes_walls", "disk_walls") else None)
    compiled = mjdrag.compiled(fluid, "plugin")
    assert isinstance(compiled, mjdrag.CompiledFluid) and compiled.pose_dependent == fluid.pose_dependent
    rng = np.random.default_rng(8)
    centres = np.array([[5.5, 5, 0], [5.5, -5, 0], [-5.5, 5, 0], [-5.5, -5, 0.0]]) + rng.normal(scale=0.3, size=(4, 3))
    frames = np.array([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(4)])
    frames *= np.sign(np.linalg.det(frames))[:, None, None]
    radii = np.ones(4)
    R = fluid.resistance(centres, frames, radii)
    np.testing.assert_allclose(compiled.resistance(centres, frames, radii), R, rtol=0, atol=1e-12 * np.abs(R).max())
    twists = rng.normal(size=(3, 4, 6))
    many = forces.wrenches(compiled, np.array([centres] * 3), np.array([frames] * 3), radii, twists)
    for k in range(3):
        np.testing.assert_allclose(many[k], -(R @ twists[k].ravel()).reshape(4, 6), atol=1e-12 * np.abs(R).max())
    assert (
        mjdrag.compiled(fluid, "callback") is fluid
        and mjdrag.compiled(fluids.FreeSpace(1.0), "plugin").coupled is False
    )


def test_the_compiled_evaluation_takes_r_in_one_call_where_the_model_has_an_entry():
    """Stokes near walls gives MuJoCo's evaluations R from its C resistance entry, one call instead of 24
    calls of the coupled entry (the energetics of a wall_slide run: 0.49 s -> 0.21 s): the same R as those
    24 calls to round-off; where a disk crosses the wall it raises the model's own line (the coupled
    entry's wrenches are NaN there)."""
    fluid = fluids.make("stokes", mu=1.3, walls=np.array([[0.0, 0.0, 1.0, -7.0]]))
    compiled = mjdrag.compiled(fluid, "plugin")
    assert fluid.native_resistance_entry() == "qm_stokes_walls_resistance" and compiled._resistance is not None
    assert fluids.make("stokes", mu=1.3).native_resistance_entry() == "qm_stokes_free_resistance"
    rng = np.random.default_rng(9)
    centres = np.array([[5.5, 5, -5], [5.5, -5, -4], [-5.5, 5, -5.5], [-5.5, -5, -3.0]])
    frames = np.array([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(4)])
    frames *= np.sign(np.linalg.det(frames))[:, None, None]
    radii = np.ones(4)
    direct = compiled.resistance(centres, frames, radii)
    compiled._resistance = None  # the general path: R from R times unit twists
    columns = compiled.resistance(centres, frames, radii)
    assert np.abs(direct - columns).max() < 1e-12 * np.abs(direct).max()
    compiled._resistance = mjdrag.compiled(fluid, "plugin")._resistance
    centres[0, 2] = -7.2  # the first disk's centre below the wall
    with pytest.raises(ValueError, match="touches or crosses a wall"):
        compiled.resistance(centres, frames, radii)
    assert np.isnan(compiled.wrenches(centres, frames, radii, np.ones((4, 6)))).all()


HOST = r"""
#include <stdio.h>
#include <mujoco/mujoco.h>
/* A MuJoCo host of its own (as simulate is): loads the plugin library by path, then the model. */
int main(int argc, char** argv) {
  char error[1000] = "";
  mj_loadPluginLibrary(argv[1]);
  mjModel* m = mj_loadXML(argv[2], NULL, error, sizeof(error));
  if (!m) { printf("error %s\n", error); return 1; }
  mjData* d = mj_makeData(m);
  for (int k = 0; k < 320; k++) {
    double t = d->time, s = 1.6667 * (1 - cos(t)), ds = 1.6667 * sin(t);
    d->ctrl[0] = d->ctrl[1] = s + 10 * ds;
    for (int n = 0; n < 4; n++) d->ctrl[2 + n] = (n < 2 ? 0.5 : -0.4982561036372695) * (t + 10);
    mj_step(m, d);
  }
  printf("%d %.17g %.17g %.17g\n", m->nplugin, d->qpos[0], d->qpos[1], d->qpos[2]);
  mj_deleteData(d);
  mj_deleteModel(m);
  return 0;
}
"""


def test_a_c_host_loads_the_plugin_library_and_the_model_swims(tmp_path):
    """Hosts other than Python (simulate, a C program): mj_loadPluginLibrary on the path that
    `python -m quadroar_mj.mj.plugin` prints, then models/quadroar.xml, which swims as in Python."""
    import shutil

    from quadroar_mj.mj import native

    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc is not None, "no C compiler: the package's native library needs one too"
    printed = subprocess.run(
        [sys.executable, "-m", "quadroar_mj.mj.plugin"], capture_output=True, text=True, check=True
    )
    library = printed.stdout.strip()
    assert Path(library).is_file()
    include, libmujoco = native._mujoco_paths()
    (tmp_path / "host.c").write_text(HOST.replace("#include <stdio.h>", "#include <math.h>\n#include <stdio.h>"))
    host = tmp_path / "host"
    subprocess.run(
        [
            cc,
            str(tmp_path / "host.c"),
            f"-I{include}",
            str(libmujoco),
            f"-Wl,-rpath,{libmujoco.parent}",
            "-lm",
            "-o",
            str(host),
        ],
        check=True,
    )
    out = subprocess.run(
        [str(host), library, str(ROOT / "models" / "quadroar.xml")], capture_output=True, text=True, check=True
    )
    nplugin, *position = out.stdout.split()
    assert nplugin == "1"
    # the same steps in Python (the entry point's registration): the same numbers
    m = mujoco.MjModel.from_xml_path(str(ROOT / "models" / "quadroar.xml"))
    d = mujoco.MjData(m)
    for _ in range(320):
        t = d.time
        s, ds = 1.6667 * (1 - math.cos(t)), 1.6667 * math.sin(t)
        d.ctrl[:2] = s + 10 * ds
        d.ctrl[2:] = [(0.5 if n < 2 else -0.4982561036372695) * (t + 10) for n in range(4)]
        mujoco.mj_step(m, d)
    np.testing.assert_allclose([float(x) for x in position], d.qpos[:3], rtol=1e-9, atol=1e-12)
    assert abs(d.qpos[2]) > 0.5  # it swam (Fig. 5(a)'s stroke, ten periods)


def _two_spheres(distance, a=(0.3, 0.5)):
    body = "".join(
        f"<body pos='{x} 0 0'><freejoint/><geom size='{r}' mass='1'/><site name='S{k}' size='{r}'/></body>"
        for k, (x, r) in enumerate(((0.0, a[0]), (distance, a[1])))
    )
    return _model(body, {"viscosity": "1.5", "spheres": "S0 S1", "interactions": "rpy"})


def test_rpy_couples_rotations_as_the_rotlet_and_stays_symmetric():
    """Sphere 0 turns, sphere 1 is held: to leading order in a / r the force on sphere 1 is its drag in
    the rotlet of sphere 0's torque, 6 pi mu a1 (T0 x r) / (8 pi mu r^3) with T0 = 8 pi mu a0^3 w (an
    independent formula); the passive force is a symmetric, positive map of the velocities."""
    mu, (a0, a1), r = 1.5, (0.3, 0.5), 40.0
    m = _two_spheres(r)
    d = mujoco.MjData(m)
    w = np.array([0.2, -0.7, 1.1])
    d.qvel[3:6] = w  # the free joint's angular velocity, body frame = world here
    mujoco.mj_forward(m, d)
    torque0 = 8 * math.pi * mu * a0**3 * w
    rotlet = np.cross(torque0, [r, 0, 0]) / (8 * math.pi * mu * r**3)
    force1 = d.qfrc_passive[6:9]
    np.testing.assert_allclose(force1, 6 * math.pi * mu * a1 * rotlet, rtol=2e-3, atol=1e-9)
    assert np.linalg.norm(force1) > 1e-5
    # the map from the 12 velocities to the 12 generalised forces: symmetric negative definite
    C = np.empty((12, 12))
    for k in range(12):
        d.qvel[:] = 0
        d.qvel[k] = 1.0
        mujoco.mj_forward(m, d)
        C[:, k] = d.qfrc_passive
    np.testing.assert_allclose(C, C.T, atol=1e-12 * np.abs(C).max())
    assert np.linalg.eigvalsh(C).max() < 0
    # overlapping spheres keep their translations coupled and their rotations apart, and stay positive
    near = _two_spheres(0.6)
    dn = mujoco.MjData(near)
    for k in range(12):
        dn.qvel[:] = 0
        dn.qvel[k] = 1.0
        mujoco.mj_forward(near, dn)
        C[:, k] = dn.qfrc_passive
    assert np.linalg.eigvalsh(0.5 * (C + C.T)).max() < 0


def test_the_entry_point_loads_whichever_module_imports_mujoco_first():
    """mujoco's first import runs the plugin entry point; from inside mj.native (a wall scene's first run
    used to do that) it found that module half initialised and warned. Now no warning, and the plugin is
    registered."""
    code = "import quadroar_mj.mj.native, mujoco\nfrom quadroar_mj.mj import plugin\nassert plugin.available()\n"
    done = subprocess.run([sys.executable, "-W", "always", "-c", code], capture_output=True, text=True)
    assert done.returncode == 0 and "Failed to load" not in done.stderr, done.stderr


@pytest.mark.parametrize(
    "name, model", [("wall_slide", "stokes"), ("wall_stokes", "disk_walls"), ("fig5a", "oseen"), ("fig5a", "stokes")]
)
def test_a_coupled_runs_loads_are_its_steps_own(name, model, monkeypatch):
    """On the plugin a coupled fluid's steps keep their loads in the host instance's state (build.LOADS a
    disk and the power) and the run's energetics read them from the recorded states: the same loads as
    evaluating the fluid at every sample (drag.sample_loads) to round-off, and the same path to the bit."""
    from quadroar_mj import analytic
    from quadroar_mj.mj import stepper

    scn = scenario.load(name, {"fluid.model": model})
    t = analytic.sample_times(scn.program, periods=2, samples_per_period=4)
    kept = mjb.simulate(scn, t)
    monkeypatch.setattr(stepper, "load_slot", lambda built: None)  # every sample evaluated
    evaluated = mjb.simulate(scn, t)
    np.testing.assert_array_equal(kept.position, evaluated.position)
    for key in ("disk_force", "disk_torque", "power"):
        assert kept.extra[key].shape == evaluated.extra[key].shape
        scale = np.abs(evaluated.extra[key]).max()
        assert np.abs(kept.extra[key] - evaluated.extra[key]).max() < 1e-12 * scale, key


def test_the_loads_state_is_declared_for_coupled_fluids_on_the_plugin_alone():
    """25 state numbers (four disks' wrenches, the power) for a coupled fluid on mujoco.drag: plugin; none
    for the paper's fluid, on the native callback, or in the model file's own instance."""
    from quadroar_mj.mj import stepper

    sw = Swimmer()
    coupled = build.build(sw, fluids.make("oseen", mu=sw.mu), timestep=0.05, drag="plugin")
    slot = stepper.load_slot(coupled)
    assert coupled.model.npluginstate == 25 and slot.stop - slot.start == 25
    for fluid, path in ((fluids.make("free_space", mu=sw.mu), "plugin"), (fluids.make("oseen", mu=sw.mu), "native")):
        built = build.build(sw, fluid, timestep=0.05, drag=path)
        assert built.model.npluginstate == 0 and stepper.load_slot(built) is None
    if plugin.available():
        plugin.entry_point()
        own = mujoco.MjModel.from_xml_path(str(ROOT / "models" / "quadroar.xml"))
        assert own.npluginstate == 0


def test_the_kept_loads_are_those_of_the_state_the_step_starts_from():
    """The state after step k holds the loads at the state before it: equal to the fluid evaluated there,
    and (the negative control) 1e-3 or more off the fluid evaluated at the state the step reaches."""
    from quadroar_mj.mj import stepper

    sw = Swimmer()
    fluid = fluids.make("oseen", mu=sw.mu)
    built = build.build(sw, fluid, timestep=0.02, drag="plugin")
    m, slot = built.model, stepper.load_slot(built)
    d = mujoco.MjData(m)
    d.qvel[:] = np.random.default_rng(3).normal(size=m.nv)
    with mjdrag.PluginDrag(m, mjdrag.compiled(fluid, "plugin"), rematch_dt=0.02):
        before = np.empty(mujoco.mj_stateSize(m, stepper.STATE))
        mujoco.mj_getState(m, d, before, stepper.STATE)
        mujoco.mj_step(m, d)
        after = np.empty_like(before)
        mujoco.mj_getState(m, d, after, stepper.STATE)
    kept = after[slot]
    loads = [
        mjdrag.sample_loads(
            m, mjdrag.compiled(fluid, "plugin"), stepper.qpos_of(m, s)[None], stepper.qvel_of(m, s)[None]
        )
        for s in (before, after)
    ]
    wrench = [np.concatenate([x["disk_force"][0], x["disk_torque"][0]], axis=1).ravel() for x in loads]
    np.testing.assert_allclose(kept[:-1], wrench[0], rtol=0, atol=1e-12 * np.abs(wrench[0]).max())
    assert abs(kept[-1] - loads[0]["power"][0]) < 1e-12 * abs(loads[0]["power"][0])
    assert np.abs(kept[:-1] - wrench[1]).max() > 1e-3 * np.abs(wrench[0]).max()
