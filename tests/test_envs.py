"""The Gymnasium environments: the API checker, seeds, and the physics of their steps."""

import math

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import quadroar_mj.envs as envs  # noqa: E402
from quadroar_mj import analytic, lie, paper  # noqa: E402
from quadroar_mj.envs import core  # noqa: E402
from quadroar_mj.programs import PiecewiseLinear  # noqa: E402

IDS = list(envs.IDS)


@pytest.mark.parametrize("backend", ["analytic", "mujoco"])
@pytest.mark.parametrize("action", ["continuous", "discrete"])
@pytest.mark.parametrize("env_id", IDS)
def test_every_environment_passes_the_api_checker(env_id, action, backend):
    env = gym.make(env_id, action=action, backend=backend)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_seeds_make_episodes_reproducible(env_id):
    def episode(seed):
        env = gym.make(env_id, action="continuous")
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(12):
            obs, reward, *_ = env.step(env.action_space.sample())
            out.append(np.append(obs, reward))
        env.close()
        return out

    a, b, c = episode(3), episode(3), episode(4)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    assert not np.array_equal(a[0], c[0])  # another seed, another goal


def test_continuous_steps_are_the_solver_on_the_same_shape_path():
    """Eight steps of constant shape rates are the analytic solver run once over the same shape path."""
    env = core.PointToPointEnv(action="continuous")
    env.reset(seed=0)
    action = np.array([0.8, 0.5, 0.5, -0.5, -0.5], dtype=np.float32)
    times, shapes = [0.0], [np.zeros(5)]
    for _ in range(8):
        env.step(action)
        times.append(env.time)
        shapes.append(env.shape.copy())
    program = PiecewiseLinear(tuple(times), tuple(map(tuple, shapes)), unit=2 * math.pi)
    traj = analytic.integrate(env.swimmer, program, np.array(times))
    np.testing.assert_allclose(env.position, traj.position[-1], atol=1e-12)
    np.testing.assert_allclose(env.quaternion, traj.quaternion[-1], atol=1e-12)
    # the stroke stops at the geometry's limit, whatever the action asks
    for _ in range(40):
        env.step(np.array([1, 0, 0, 0, 0], dtype=np.float32))
    assert env.shape[0] == pytest.approx(env.swimmer.stroke_max)


@pytest.mark.parametrize("backend, rel, turn", [("analytic", 1e-9, 1e-12), ("mujoco", 1e-2, 5e-3)])
def test_a_direct_primitive_is_the_papers_cycle(backend, rel, turn):
    """MuJoCo steps at 32 per period without extrapolation here: first order, 0.2 % per cycle."""
    env = core.PointToPointEnv(action="discrete", backend=backend)
    env.reset(seed=0)
    expected = paper.cycle_displacement(env.swimmer, "direct", core.STROKE)
    for k in range(1, 4):
        env.step(0)  # one direct cycle forwards
        assert env.position[0] == pytest.approx(k * expected, rel=rel)
    assert lie.rotation_angle(env.quaternion, [1, 0, 0, 0]) < turn
    env.step(1)  # reversed: back by one cycle
    assert env.position[0] == pytest.approx(2 * expected, rel=rel)
    env.close()


def test_reaching_the_goal_ends_the_episode_with_the_bonus():
    env = core.PointToPointEnv(action="discrete", tolerance=1.0)
    env.reset(seed=0)
    env.goal = env.position + np.array([3 * paper.cycle_displacement(env.swimmer, "direct", core.STROKE), 0, 0])
    rewards, terminated = [], False
    while not terminated:
        _, reward, terminated, truncated, info = env.step(0)
        rewards.append(reward)
        assert not truncated
    assert len(rewards) <= 3 and rewards[-1] > 10 and info["distance"] <= 1.0


def test_near_the_wall_the_analytic_swimmer_cannot_cross_it_and_is_penalised():
    env = core.NearWallEnv(action="discrete", backend="analytic", wall_gap=(0.3, 0.3))
    env.reset(seed=0)
    start = env.position.copy()
    # transverse strokes go along body x3, which points at the wall (+X1) in this start
    contacts = []
    for _ in range(6):
        _, reward, *_, info = env.step(2)
        contacts.append(info["contact"])
    assert any(contacts)
    assert env.position[0] < 15.0 and env.position[0] >= start[0] - 1e-9
    assert reward < -0.5 or not contacts[-1]


def test_near_the_wall_in_mujoco_contact_is_felt_and_penalised():
    env = core.NearWallEnv(action="discrete", backend="mujoco", wall_gap=(0.3, 0.3))
    env.reset(seed=0)
    rewards, contacts = [], []
    for _ in range(6):
        _, reward, *_, info = env.step(2)
        rewards.append(reward)
        contacts.append(info["contact"])
    assert any(contacts) and min(rewards) < -0.5
    assert env.position[0] < 15.0  # the wall holds it
    env.close()


def test_rgb_array_rendering():
    env = gym.make("Quadroar/PointToPoint-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (480, 640, 3) and frame.std() > 5
    env.close()


def test_bad_arguments_are_refused():
    for kw, word in (
        ({"backend": "comsol"}, "backend"),
        ({"action": "joystick"}, "action"),
        ({"fluid": "honey"}, "fluid"),
    ):
        with pytest.raises(ValueError, match=word):
            core.PointToPointEnv(**kw)
    env = core.PointToPointEnv(action="discrete")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(99)


def test_the_docs_example_runs():
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "docs" / "envs.md").read_text()
    block = next(b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "gym.make" in b)
    exec(block, {})


def test_the_batched_vector_environment_gives_the_single_environments_transitions():
    """Copy i seeded with seed + i steps exactly as a single environment seeded so, autoresets included."""
    n = 6
    batched = gym.make_vec(
        "Quadroar/PointToPoint-v0", num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=5
    )
    singles = [gym.make("Quadroar/PointToPoint-v0", max_episode_steps=5) for _ in range(n)]
    obs, _ = batched.reset(seed=11)
    for i, env in enumerate(singles):
        np.testing.assert_array_equal(env.reset(seed=11 + i)[0], obs[i])
    rng = np.random.default_rng(0)
    done = [False] * n
    resets = 0
    for _ in range(14):
        actions = rng.uniform(-1, 1, (n, 5)).astype(np.float32)
        obs, rewards, terminated, truncated, _ = batched.step(actions)
        for i, env in enumerate(singles):
            if done[i]:  # Gymnasium's next-step autoreset
                expected, reward, term, trunc = env.reset()[0], 0.0, False, False
                resets += 1
            else:
                expected, reward, term, trunc, _ = env.step(actions[i])
            done[i] = term or trunc
            np.testing.assert_array_equal(obs[i], expected)
            assert (rewards[i], terminated[i], truncated[i]) == (reward, term, trunc)
    assert resets >= n  # every copy went through an autoreset
    with pytest.raises(ValueError, match="sync"):
        gym.make_vec("Quadroar/PointToPoint-v0", num_envs=2, vectorization_mode="vector_entry_point", backend="mujoco")


def test_the_closed_loop_planner_reaches_the_goals():
    from quadroar_mj.envs import policy

    env = gym.make("Quadroar/PointToPoint-v0", action="discrete")
    planner = policy.ClosedLoop(env)
    results = [policy.episode(env, planner, seed) for seed in range(8)]
    assert all(r["success"] for r in results), results


def test_near_a_wall_the_closed_loop_planner_keeps_its_clearance():
    from quadroar_mj.envs import policy

    env = gym.make("Quadroar/NearWall-v0", action="discrete")
    planner = policy.ClosedLoop(env, clearance=1.0)
    results = [policy.episode(env, planner, seed) for seed in (0, 3, 9)]
    assert all(r["success"] and r["contacts"] == 0 for r in results), results


@pytest.mark.parametrize("fluid", ["free_space", "oseen", "stokes"])
def test_the_closed_loop_planner_reaches_the_goals_in_mujoco_whatever_the_fluid(fluid):
    """Its predictions are the paper's model; MuJoCo and the interacting disks move otherwise, and the
    measured pose after every cycle corrects for it."""
    from quadroar_mj.envs import policy

    env = gym.make("Quadroar/PointToPoint-v0", action="discrete", backend="mujoco", fluid=fluid)
    planner = policy.ClosedLoop(env)
    results = [policy.episode(env, planner, seed) for seed in (0, 4)]
    env.close()
    assert all(r["success"] for r in results), results


@pytest.mark.parametrize(
    "fluid",
    # the interacting fluids take 12-17 s each: in the slow run (-m slow), the paper's model in every run
    ["free_space", pytest.param("oseen", marks=pytest.mark.slow), pytest.param("stokes", marks=pytest.mark.slow)],
)
def test_closed_loop_waypoints_are_reached_in_mujoco(fluid):
    """path3d's waypoints, and a seeded random set, within their tolerance (0.5) in MuJoCo, whatever the
    fluid model: the open-loop plan misses them by up to 0.16 in MuJoCo, and more with interacting disks."""
    from quadroar_mj import scenario
    from quadroar_mj.envs import policy

    steps = scenario.load("path3d").data["program"]["steps"][0]
    result = policy.follow(steps["waypoints"], tolerance=steps["tolerance"], backend="mujoco", fluid=fluid)
    assert (result["errors"] <= steps["tolerance"]).all(), result["errors"]
    rng = np.random.default_rng(5)
    random = np.cumsum(rng.uniform(-6, 6, (3, 3)), axis=0)
    result = policy.follow(random, tolerance=0.5, backend="mujoco", fluid=fluid)
    assert (result["errors"] <= 0.5).all() and (result["cycles"] < 400).all(), result


def test_near_a_wall_in_mujoco_the_planner_predicting_with_the_wall_fluid_keeps_clear():
    """predict="fluid": each primitive simulated from the measured pose with the wall's hydrodynamics;
    in MuJoCo, no contact while it keeps its clearance."""
    from quadroar_mj.envs import policy

    env = gym.make("Quadroar/NearWall-v0", action="discrete", backend="mujoco")
    planner = policy.ClosedLoop(env, predict="fluid", clearance=1.0)
    result = policy.episode(env, planner, 3)
    env.close()
    assert result["success"] and result["contacts"] == 0, result
    with pytest.raises(ValueError, match="predict"):
        policy.ClosedLoop(env, predict="oracle")


def test_quadroar_follow_runs_a_scenarios_waypoints_closed_loop(tmp_path, capsys):
    from quadroar_mj import cli
    from quadroar_mj.trajectory import Trajectory

    out = tmp_path / "f.npz"
    code = cli.main(["follow", "path3d", "--backend", "mujoco", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 0 and err.count("reached") == 4, err
    traj = Trajectory.load(out)
    loop = traj.metadata["closed_loop"]
    assert max(loop["error"]) <= 0.5 and traj.metadata["backend"] == "mujoco"
    np.testing.assert_allclose(traj.position[-1], [0, 0, 6], atol=0.5)
    code = cli.main(["follow", "tour", "-o", str(out)])
    assert code == 2 and "program.steps[0]" in capsys.readouterr().err


def test_episodes_are_cut_by_gymnasiums_time_limit():
    """gymnasium.make puts a TimeLimit of max_episode_steps around the environment (400 by default, the
    registry's); the environment itself never truncates."""
    env = gym.make("Quadroar/PointToPoint-v0", action="discrete", max_episode_steps=3)
    env.reset(seed=0)
    flags = [env.step(0)[3] for _ in range(3)]
    assert flags == [False, False, True]
    assert gym.spec("Quadroar/PointToPoint-v0").max_episode_steps == core.MAX_EPISODE_STEPS
    bare = core.PointToPointEnv(action="discrete", goal_distance=(1e3, 1e3))
    bare.reset(seed=0)
    assert not any(bare.step(0)[3] for _ in range(4))


def test_reset_options_goal_and_lookahead_are_public():
    """What the closed-loop follower needs is the environments' API: a start pose by reset options, a goal
    set mid-episode, a primitive planned without committing it."""
    env = core.PointToPointEnv(action="discrete")
    q = lie.rpy_to_quat([0.1, 0.2, 0.3])
    env.reset(seed=0, options={"position": [1.0, 2.0, 3.0], "quaternion": q})
    assert env.position.tolist() == [1.0, 2.0, 3.0] and np.array_equal(env.quaternion, q)
    with pytest.raises(ValueError, match="unknown"):
        env.reset(seed=0, options={"goal": [0, 0, 0]})
    env.reset(seed=0)
    env.set_goal([4.0, 0.0, 0.0], 0.25)
    assert env.goal.tolist() == [4.0, 0.0, 0.0] and env.tolerance == 0.25
    phases = len(env.planner.phases)
    looked, duration = env.primitive_program(0, commit=False)
    assert len(env.planner.phases) == phases  # the episode's plan is untouched
    committed, same = env.primitive_program(0)
    assert duration == same and np.array_equal(looked.shapes, committed.shapes)
    assert len(env.planner.phases) > phases
