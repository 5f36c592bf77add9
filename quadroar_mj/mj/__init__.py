"""The MuJoCo engine behind the MuJoCo backend (``quadroar_mj.backends.mujoco``), one job a module:

- ``names``: the names the model is edited, driven and read by (joints, servos, geoms), poses into qpos;
- ``build``: the MJCF model for any geometry (MjSpec edits of models/quadroar.xml), servos, contacts;
- ``regime``: inertia matched to the drag, the Stokes number, the step checks (warnings, errors);
- ``drag``: fluids in MuJoCo: disks found by name, Python and native mjcb_passive callbacks, actuators;
- ``native``: the C callback (drag.c), built on first use;
- ``run``: servos following a program, rollout, the accuracy control (Romberg), contact and warning records.

The scenes it runs in are ``quadroar_mj.scene``'s; its settings are ``quadroar_mj.regime``'s. It reads
no Scenario: the backend does (``backends.mujoco.simulate``), and ``run.integrate`` takes a swimmer, a
program, a fluid model and sample times.
"""
