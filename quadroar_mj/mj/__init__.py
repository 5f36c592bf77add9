"""The MuJoCo engine behind the MuJoCo backend (``quadroar_mj.backends.mujoco``), one job a module:

- ``names``: the names the model is edited, driven and read by (joints, servos, geoms), poses into qpos;
- ``build``: the MJCF model for any geometry (MjSpec edits of models/quadroar.xml), servos, contacts;
- ``regime``: inertia matched to the drag, the Stokes number, the step checks (warnings, errors);
- ``drag``: fluids in MuJoCo: disks found by name, Python and native mjcb_passive callbacks, actuators;
- ``native``: the C callback (drag.c), built on first use;
- ``stepper``: one run at one step: servos following a program, rollout in chunks, contact and warning
  records;
- ``accuracy``: runs at halved steps combined by Romberg extrapolation until the error estimate meets the
  tolerance, the fewest side by side on threads;
- ``session``: a run advanced piece by piece by its caller (the environments);
- ``run``: the old entry module, re-exporting the names above for one release.

The scenes it runs in are ``quadroar_mj.scene``'s; its settings are ``quadroar_mj.regime``'s. It reads
no Scenario: the backend does (``backends.mujoco.simulate``), and ``run.integrate`` takes a swimmer, a
program, a fluid model and sample times.
"""

# mujoco first, before any module here: its import runs its plugin entry points, ours among them
# (mj.plugin), which build and load this package's native library; were mujoco first imported from inside
# mj.native, that entry point would find mj.native half initialised and fail with a RuntimeWarning.
import mujoco  # noqa: E402, F401
