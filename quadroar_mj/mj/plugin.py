"""quadroar.lowre, the low-Reynolds-number fluid as a MuJoCo engine plugin (mjPLUGIN_PASSIVE).

The plugin is C (native/plugin.c), in the same library as the native callback (native/drag.c), built
on first use. Loading that library registers it with MuJoCo; ``import mujoco`` does so in any Python
process where quadroar_mj is installed (its ``mujoco.plugins`` entry point, ``entry_point``), so that
``python -m mujoco.viewer --mjcf models/quadroar.xml`` swims. Other hosts (MuJoCo's ``simulate``, C++)
load the file that ``library_path`` names with ``mj_loadPluginLibrary``, or find it in their plugin
folder.

An MJCF declares it with its configuration (docs/plugin.md)::

    <extension>
      <plugin plugin="quadroar.lowre">
        <instance name="fluid">
          <config key="viscosity" value="1"/>
          <config key="spheres" value="S1 S2 S3"/>
          <config key="interactions" value="rpy"/>
        </instance>
      </plugin>
    </extension>

Computed in C from the configuration: disks (the paper's isolated-disk tensors), spheres, ellipsoids
and capsules (as prolate spheroids) with their Stokes resistances, and the spheres' Rotne-Prager-Yamakawa
interactions. With ``model: host``, the instance applies what quadroar_mj registered for the model from
Python (every fluid model: drag.PluginDrag, through the native registry), and nothing otherwise: that is
how the MuJoCo backend runs its fluids (mujoco.drag: plugin, the default), without a process-wide
mjcb_passive callback.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import numpy as np

NAME = "quadroar.lowre"
#: The configuration keys the plugin reads (native/plugin.c, qm_attributes).
KEYS = ("viscosity", "disks", "spheres", "ellipsoids", "capsules", "interactions", "inertia", "model", "walls", "loads")
SHAPES = ("disks", "spheres", "ellipsoids", "capsules")


def library_path() -> Path:
    """The shared library that holds the plugin (built on first use; registered with MuJoCo in this
    process once this returns). Raises native.NativeBuildError without a C compiler."""
    from . import native

    return Path(native.library()._name)


def available() -> bool:
    """Whether the plugin is registered in this process (building its library if need be)."""
    from . import native

    try:
        library_path()
    except native.NativeBuildError:
        return False
    return True


def entry_point() -> None:
    """The ``mujoco.plugins`` entry point: registers the plugin when ``import mujoco`` runs."""
    library_path()


def instances(spec) -> list:
    """The quadroar.lowre instances of an MjSpec."""
    return [p for p in spec.plugins if p.plugin_name == NAME]


def declare(spec, config: dict[str, str], name: str = "fluid"):
    """Add a quadroar.lowre instance with this configuration to an MjSpec (the plugin is registered
    first, building its library if need be); returns it."""
    library_path()
    spec.activate_plugin(NAME)  # the MJCF's <extension><plugin plugin=...>
    plugin = spec.add_plugin(name=name, plugin_name=NAME, active=True)
    plugin.config = dict(config)
    return plugin


def declare_host(spec, loads: int = 0):
    """Declare the host's instance (``model: host``): the fluid that quadroar_mj registers for the
    compiled model (drag.PluginDrag), and no drag before it does. loads: state numbers for the coupled
    path to keep each step's loads in (6 per disk and the power; mj.stepper reads them), or none."""
    return declare(spec, {"model": "host", "loads": str(int(loads))} if loads else {"model": "host"})


def bodies(model, data, instance: int = 0) -> tuple[tuple[str, ...], np.ndarray]:
    """(site names, principal resistances (n, 6)) that an instance applies from its configuration:
    translation along each site's x, y, z, then rotation about them (empty for ``model: host``)."""
    import mujoco

    from . import native

    lib = native.library()
    n = model.nsite
    sites = np.zeros(max(n, 1), dtype=np.int32)
    coefs = np.zeros((max(n, 1), 6))
    got = lib.qm_plugin_bodies(
        ctypes.c_void_p(data._address),
        instance,
        n,
        sites.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
        coefs.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
    )
    if got < 0:
        raise ValueError(f"plugin instance {instance} has no configuration in this MjData")
    names = tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, int(s)) for s in sites[:got])
    return names, coefs[:got].copy()


def ellipsoid_resistance(semi_axes, mu: float) -> np.ndarray:
    """The plugin's resistances (6,) of an ellipsoid with these semi-axes (one may be 0: a disk), along
    and about its axes: the C function, for tests and tools."""
    from . import native

    s = np.ascontiguousarray(semi_axes, dtype=float)
    out = np.zeros(6)
    native.library().qm_ellipsoid_resistance(
        s.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
        float(mu),
        out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
    )
    return out


if __name__ == "__main__":  # python -m quadroar_mj.mj.plugin: the library for other hosts' plugin folders
    print(library_path())
