"""The first run's helper process (quadroar_mj.warm): it compiles exactly the kernels the run calls, with
the run's argument types (else the run would compile them again), and it never holds a run up."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numba
import numpy as np
import pytest

from quadroar_mj import analytic, lie, resistance, warm
from quadroar_mj.fluids import make
from quadroar_mj.mj import native
from quadroar_mj.programs import Continuous
from quadroar_mj.swimmer import Swimmer


def _types(args) -> tuple:
    return tuple(numba.typeof(a) for a in args)


def test_the_helpers_kernels_have_the_runs_argument_types():
    """After an analytic run on the Magnus path (the paper's fluid, oseen's coupled twists, and oseen in C:
    its batches' twists), the signature each warmer compiles is one the run compiled or loaded: the
    helper's cache entry is the run's. Negative control: record rows as int32 are another signature,
    which the check tells apart."""
    sw = Swimmer()
    program = Continuous(omega=1.0, s0=2.0, nu=(0.5, 0.47, -0.52, -0.49))
    t = np.linspace(0.0, 2.0, 5)
    analytic.integrate(sw, program, t)
    analytic.integrate(sw, program, t, fluid=make("oseen", mu=sw.mu, swimmer=sw))
    native_oseen = make("oseen", mu=sw.mu, swimmer=sw)
    assert native_oseen.use_native(native.library())
    analytic.integrate(sw, program, t, fluid=native_oseen)
    assert _types(warm.magnus_args()) in lie.compose_magnus.signatures
    assert _types(warm.coupled_twist_args()) in resistance.twist_from_coupled.signatures
    assert _types(warm.coupled_twists_args()) in analytic.twists_from_coupled.signatures
    wrong = list(warm.magnus_args())
    wrong[4] = wrong[4].astype(np.int32)
    assert _types(wrong) not in lie.compose_magnus.signatures


def test_the_helper_compiles_prints_and_refuses_unknown_names():
    done = subprocess.run([sys.executable, "-m", "quadroar_mj.warm", "magnus"], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.split() == ["magnus"], done.stderr
    bad = subprocess.run([sys.executable, "-m", "quadroar_mj.warm", "nope"], capture_output=True, text=True)
    assert bad.returncode == 2 and "nope" in bad.stderr and "magnus" in bad.stderr and not bad.stdout


def test_start_and_wait(monkeypatch):
    """No helper where the kernels are cached or warming is off, and wait then returns at once; with a
    kernel taken for uncached, one helper, which wait follows to the kernel's name (and not for a kernel
    the helper was not asked for), and stop ends."""
    monkeypatch.delenv(warm.DISABLE, raising=False)  # (conftest turns the helpers off for the suite)
    monkeypatch.setattr(warm, "_helper", None)
    monkeypatch.setattr(warm, "_ready", set())
    monkeypatch.setattr(warm, "_asked", set())
    lie.compose_magnus(*warm.magnus_args())  # compiled or loaded here: cached
    assert warm.cached(lie.compose_magnus) and not warm.start(["magnus"])
    warm.wait("magnus")  # no helper: at once
    monkeypatch.setattr(warm, "cached", lambda kernel: kernel is lie.compose_magnus)  # the one beside: cached
    assert not warm.start(["magnus"], beside=lie.compose_magnus)  # nothing to go beside
    monkeypatch.setattr(warm, "cached", lambda kernel: False)
    monkeypatch.setenv(warm.DISABLE, "1")
    assert not warm.start(["magnus"])
    monkeypatch.delenv(warm.DISABLE)
    try:
        assert warm.start(["magnus"]) and not warm.start(["magnus"])  # one helper a process
        helper = warm._helper
        warm.wait("coupled_twist")  # not asked of this helper: at once, its output left unread
        assert not warm._ready
        warm.wait("magnus")
        assert "magnus" in warm._ready and helper.wait(timeout=60) == 0
        assert warm.start(["magnus"]) and warm._helper is not helper  # another once the last has ended
        warm.wait("magnus")
    finally:
        warm.stop()
    assert warm._helper is None


@pytest.mark.parametrize("name", sorted(warm.KERNELS))
def test_each_warmer_runs_in_process(name):
    kernel, args = warm.kernel(name), warm.KERNELS[name][2]()
    kernel(*args)
    assert _types(args) in kernel.signatures


def _is_helper(process) -> bool:
    import psutil

    try:
        return "quadroar_mj.warm" in " ".join(process.cmdline())
    except psutil.Error:  # gone, or a zombie, between the listing and the look
        return False


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_during_a_first_run_leaves_no_helper_and_no_output(tmp_path, signum, code):
    """A first run (its own empty kernel cache, helpers on) signalled while its helper compiles: the
    command exits 130 (SIGINT) or 143 (SIGTERM), writes nothing, and the helper is gone with it (no orphan
    compiling on). How soon is not asserted: that depends on the machine's load. Negative control, by
    hand: without warm.stop at exit the helper outlives the command by the seconds its compile takes, and
    this fails."""
    import psutil

    env = {k: v for k, v in os.environ.items() if k != warm.DISABLE}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba")
    out = tmp_path / "o.npz"
    cmd = [sys.executable, "-m", "quadroar_mj", "run", "fig4_k2", "--out", str(out), "-q"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    helper = None
    deadline = time.monotonic() + 120
    while helper is None and proc.poll() is None and time.monotonic() < deadline:
        helper = next((k for k in psutil.Process(proc.pid).children() if _is_helper(k)), None)
        time.sleep(0.02)
    assert helper is not None, "the first run started no helper"
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, (proc.returncode, err)
    # gone when the command is (stopped at exit), not later once its compile ends and its output breaks
    psutil.wait_procs([helper], timeout=0.5)
    assert not helper.is_running() or helper.status() == psutil.STATUS_ZOMBIE
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["numba"]
