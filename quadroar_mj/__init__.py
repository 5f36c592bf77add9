"""quadroar-mj: the Quadroar low-Reynolds-number swimmer, as an exact resistive model and in MuJoCo.

The public API (README, "From Python")::

    import quadroar_mj as qm

    qm.gallery()                                   # the gallery's scenario names
    scn = qm.load("fig8", overrides={"duration.periods": 50})   # a name or a path; or qm.loads(text)
    traj = qm.run(scn, backend="analytic")         # or "mujoco"; a Trajectory with its metadata
    traj.save("fig8.npz")                          # .npz or .csv; qm.Trajectory.load reads them back
    qm.render(scn, "fig8.mp4", max_frames=200)     # or a Trajectory; offscreen, .mp4 or .gif
    fig = qm.plot("fig8.npz")                      # a matplotlib figure of a saved run (or a scenario)
    u = qm.flow(scn, 2.5, points)                  # the fluid velocity (P, 3) at points (P, 3) at t = 2.5
    ds = qm.sweep("fig4_k2", "k2.zarr", axes={"geometry.b": [4, 5, 6]})   # an xarray Dataset (Dask, Zarr)

Names are imported on first use, so that ``import quadroar_mj`` stays cheap (and imports no mujoco).
"""

__version__ = "0.1.0"

#: name -> (module, attribute) of the public API
_API = {
    "gallery": ("scenario", "gallery"),
    "load": ("scenario", "load"),
    "loads": ("scenario", "loads"),
    "Scenario": ("scenario", "Scenario"),
    "ScenarioError": ("scenario", "ScenarioError"),
    "ScenarioWarning": ("scenario", "ScenarioWarning"),
    "run": ("runner", "run"),
    "RunError": ("runner", "RunError"),
    "BACKENDS": ("runner", "BACKENDS"),
    "Trajectory": ("trajectory", "Trajectory"),
    "Scene": ("scene", "Scene"),
    "render": ("rendering", "video"),
    "plot": ("trajectory_plots", "plot"),
    "flow": ("flowfield", "flow"),
    "flow_snapshot": ("flowfield", "snapshot"),
    "optimize": ("optimizer", "optimize"),
    "sweep": ("sweeps", "sweep"),
    "open_sweep": ("sweeps", "open_dataset"),
    "RenderError": ("rendering", "RenderError"),
}

__all__ = ["__version__", *_API]


def __getattr__(name):
    if name in _API:
        import importlib

        module, attribute = _API[name]
        value = getattr(importlib.import_module(f".{module}", __name__), attribute)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'quadroar_mj' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_API))
