"""SAC IK: the reach environment, a short real training run, the policy file and the ``sac`` solver in a suite."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from conftest import REPO, require_learning, write_suite

require_learning("torch", "torchrl", "gymnasium")

import gymnasium  # noqa: E402
import torch  # noqa: E402

from egbench.errors import ConfigError  # noqa: E402
from egbench.hands.folders import gripper_by_name_or_folder  # noqa: E402
from egbench.hands.workspace import fingertip_workspace  # noqa: E402
from egbench_sac import ENV_ID  # noqa: E402 (importing egbench_sac registers the environment)
from egbench_sac.policy import Policy, shipped_policy_path  # noqa: E402

pytestmark = [pytest.mark.mujoco, pytest.mark.usefixtures("one_torch_thread")]


def _env(gripper="parallel_jaw", **kwargs):
    return gymnasium.make(ENV_ID, gripper=gripper, **kwargs).unwrapped


def test_env_passes_gymnasiums_checker():
    from gymnasium.utils.env_checker import check_env

    env = _env(max_steps=5)
    check_env(env, skip_render_check=True)
    env.close()


def test_reward_is_minus_the_sum_of_squared_fingertip_errors_in_m2():
    env = _env("barrett_bh8_280")
    ws = fingertip_workspace(env.gripper, rows=4096, seed=0)
    row = 17
    offset = np.array([0.01, 0.0, 0.0])  # 1 cm off on every finger
    env.reset(seed=0, options={"targets_palm": ws.tips_palm[row] + offset})
    _, reward, terminated, truncated, info = env.step(env.normalisation.to_action(ws.actuators[row]))
    n = env.gripper.n_fingers
    assert reward < 0
    assert reward == pytest.approx(-n * 1e-4, rel=0.05)  # the hand reaches the row to well under a millimetre
    assert reward == pytest.approx(-float(np.sum(info["error_per_finger_m"] ** 2)))
    env.reset(seed=0, options={"targets_palm": ws.tips_palm[row]})
    _, on_target, *_ = env.step(env.normalisation.to_action(ws.actuators[row]))
    assert -1e-6 < on_target <= 0 and not terminated and not truncated
    env.close()


def test_same_seed_same_episodes_other_seed_other_targets():
    def rollout(seed):
        env = _env(seed=seed, max_steps=3)
        out = []
        for _ in range(2):
            obs, _ = env.reset()
            out.append(obs)
            for a in (-0.5, 0.3, 0.9):
                obs, _, _, truncated, _ = env.step(np.full(env.action_space.shape, a, np.float32))
                out.append(obs)
            assert truncated
        env.close()
        return np.array(out)

    first = rollout(3)
    np.testing.assert_array_equal(first, rollout(3))
    assert not np.array_equal(first, rollout(4))


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    from egbench_sac.training import TrainConfig, train

    out = tmp_path_factory.mktemp("sac")
    rows = []
    config = TrainConfig(frames=600, init_random_frames=200, checkpoint_every=6, eval_targets=64)
    policy = train("parallel_jaw", out, config, on_epoch=rows.append)
    return out, policy, rows, config


def test_a_short_training_run_lowers_the_held_out_error(short_run):
    _, policy, rows, _ = short_run
    first, last = rows[0]["median_mm"], rows[-1]["median_mm"]
    assert last < 0.3 * first and last < 3.0, (first, last)
    assert policy.metadata["frames"] == 600


def test_the_policy_file_round_trips_and_matches_the_torchrl_actor(short_run, tmp_path):
    out, policy, _, _ = short_run
    gripper = gripper_by_name_or_folder("parallel_jaw")
    loaded = Policy.load(out / "policy.pt", gripper)
    obs = np.random.default_rng(0).uniform(-1, 1, (16, policy.network[0].in_features))
    np.testing.assert_array_equal(loaded.actions(obs), policy.actions(obs))
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from egbench_sac.training import networks

    _, actor, _ = networks(obs.shape[1], gripper.n_actuators, loaded.hidden, mlp=loaded.network)
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        td = actor(TensorDict({"observation": torch.as_tensor(obs, dtype=torch.float32)}, batch_size=[16]))
    np.testing.assert_allclose(td["action"].numpy(), loaded.actions(obs), atol=1e-6)  # what training optimised
    assert loaded.normalisation.to_dict() == policy.normalisation.to_dict()
    assert loaded.content_hash == gripper.content_hash and loaded.metadata["frames"] == 600
    assert (out / "policy.pt").stat().st_size < 1_000_000


def test_training_resumes_from_its_checkpoint(short_run, tmp_path):
    from egbench_sac.training import TrainConfig, train

    out, _, rows, config = short_run
    resumed_dir = tmp_path / "resumed"
    shutil.copytree(out, resumed_dir)
    more = []
    policy = train("parallel_jaw", resumed_dir, TrainConfig(frames=700), resume=True, on_epoch=more.append)
    assert [r["epoch"] for r in more] == [rows[-1]["epoch"] + 1, rows[-1]["epoch"] + 2]
    assert more[0]["median_mm"] < 3.0  # the trained weights came back (an untrained actor misses by ~10 mm)
    assert more[0]["alpha"] == pytest.approx(rows[-1]["alpha"], rel=0.2)
    assert policy.metadata["frames"] == 700 and policy.metadata["config"]["init_random_frames"] == 200
    with pytest.raises(ConfigError, match="--resume"):
        train("parallel_jaw", resumed_dir, config)


class _RunsCode:
    """Unpickling this creates ``marker``: what a booby-trapped checkpoint would do with any code."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        from pathlib import Path

        return (Path.touch, (self.marker,))


def test_a_checkpoint_that_would_run_code_is_refused_without_running_it(tmp_path):
    from egbench_sac.training import CHECKPOINT, PROGRESS, TrainConfig, train

    marker = tmp_path / "code_ran"
    (tmp_path / PROGRESS).write_text("epoch\n")
    torch.save({"loss": _RunsCode(marker), "content_hash": "x"}, tmp_path / CHECKPOINT)
    with pytest.raises(ConfigError, match=r"checkpoint.pt: not a checkpoint this trainer wrote, refused") as err:
        train("parallel_jaw", tmp_path, TrainConfig(frames=700), resume=True)
    assert not marker.exists() and "\n" not in str(err.value)
    (tmp_path / CHECKPOINT).write_bytes(b"not a checkpoint")
    with pytest.raises(ConfigError, match=r"checkpoint.pt: not a checkpoint this trainer wrote"):
        train("parallel_jaw", tmp_path, TrainConfig(frames=700), resume=True)


def test_a_replay_buffer_that_would_run_code_is_refused_without_running_it(tmp_path):
    import pickle
    import warnings

    from tensordict import NonTensorData, TensorDict
    from torchrl.data import LazyTensorStorage, ReplayBuffer

    from egbench_sac.training import _load_replay

    marker = tmp_path / "code_ran"
    buffer = ReplayBuffer(storage=LazyTensorStorage(8), batch_size=2)
    buffer.extend(TensorDict({"observation": torch.zeros(3, 2)}, batch_size=[3]))
    buffer.dumps(tmp_path / "plain")
    _load_replay(ReplayBuffer(storage=LazyTensorStorage(8), batch_size=2), tmp_path / "plain")  # what training writes
    with (tmp_path / "plain" / "prefetch.pkl").open("wb") as f:
        pickle.dump({"queue": (_RunsCode(marker),)}, f)
    with pytest.raises(ConfigError, match=r"prefetch.pkl: not plain data"):
        _load_replay(ReplayBuffer(storage=LazyTensorStorage(8), batch_size=2), tmp_path / "plain")
    trapped = ReplayBuffer(storage=LazyTensorStorage(8), batch_size=2)
    fields = {"observation": torch.zeros(3, 2), "note": NonTensorData(_RunsCode(marker), batch_size=[3])}
    trapped.extend(TensorDict(fields, batch_size=[3]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        trapped.dumps(tmp_path / "trapped")
    with pytest.raises(ConfigError, match=r"trapped: holds pickled data"):
        _load_replay(ReplayBuffer(storage=LazyTensorStorage(8), batch_size=2), tmp_path / "trapped")
    assert not marker.exists()


def test_every_torch_load_in_the_repository_is_weights_only():
    import re

    from conftest import REPO

    calls = []
    for path in [*REPO.glob("egbench/**/*.py"), *REPO.glob("plugins/**/*.py"), *REPO.glob("benchmarks/**/*.py")]:
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if re.search(r"torch\.load\(", line):
                calls.append((path.relative_to(REPO), number, "weights_only=True" in line))
    assert calls and all(safe for *_, safe in calls), calls


def test_a_policy_for_another_version_of_the_gripper_is_refused_in_one_line(short_run, tmp_path):
    out, *_ = short_run
    folder = tmp_path / "parallel_jaw"
    shutil.copytree(gripper_by_name_or_folder("parallel_jaw").folder, folder)
    with (folder / "gripper.yaml").open("a") as f:
        f.write("# edited\n")
    with pytest.raises(ConfigError, match=r"retrain with: egbench train ik --gripper parallel_jaw") as info:
        Policy.load(out / "policy.pt", gripper_by_name_or_folder(str(folder)))
    assert "\n" not in str(info.value)
    with pytest.raises(ConfigError, match="no SAC policy at"):
        Policy.load(tmp_path / "missing.pt", gripper_by_name_or_folder(str(folder)))


@pytest.mark.parametrize(
    "name", sorted(p.name for p in (REPO / "grippers").iterdir() if (p / "gripper.yaml").is_file())
)
def test_every_built_in_gripper_has_a_shipped_policy_for_its_folder_as_it_is_now(name):
    """A gripper folder edited without retraining its policy would leave `sac` refusing that gripper."""
    Policy.load(shipped_policy_path(name), gripper_by_name_or_folder(name))


def test_the_sac_solver_plans_with_the_shipped_policy(registry):
    from egbench.geometry import apply, make_transform, rpy_matrix
    from egbench.interfaces import ContactSet, ObjectCloud

    gripper = gripper_by_name_or_folder("parallel_jaw")
    assert shipped_policy_path("parallel_jaw").is_file()
    solver_cls = registry.get("ik_solvers", "sac")
    solver = solver_cls(solver_cls.Config())
    ws = fingertip_workspace(gripper, rows=4096, seed=1)
    T_palm_world = make_transform(rpy_matrix([np.pi, 0.0, 0.3]), np.array([0.5, 0.0, 0.25]))  # palm facing down
    tips, pads = gripper.fingertip_frames_palm(ws.actuators[100][None])
    points = apply(T_palm_world, tips[0])
    normals = -(pads[0] @ T_palm_world[:3, :3].T)
    centre = points.mean(axis=0)
    cloud = ObjectCloud(points=np.vstack([points, centre]), normals=np.vstack([normals, [0.0, 0.0, 1.0]]))
    plan = solver.solve(gripper, ContactSet(points, normals, 1.0), cloud)
    assert plan.residual_per_finger.shape == (gripper.n_fingers,)
    assert plan.residual_per_finger.max() < 0.005 and plan.reachable
    np.testing.assert_allclose(plan.predicted_tips_world, plan.targets_world, atol=0.005)


def test_a_suite_runs_trials_with_the_sac_solver_end_to_end(tmp_path, registry):
    from egbench.config.suite import load_suite
    from egbench.results.runner import run_suite
    from egbench.results.store import ResultStore

    suite = write_suite(
        tmp_path / "s.yaml", ik_solvers=["sac"], object_sets=[{"name": "primitives", "count": 2}], trials_per_object=1
    )
    summary = run_suite(load_suite(suite), tmp_path / "out", registry, record=False)
    assert summary.ran == 2 and summary.errors == 0
    store = ResultStore(tmp_path / "out", create=False)
    rows = list(store.rows())
    store.close()
    assert {r["ik_solver"] for r in rows} == {"sac"}
    assert all(r["ik_error_mm"] is not None and np.isfinite(r["ik_error_mm"]) for r in rows)


def test_the_cli_trains_evaluates_and_reports_a_missing_policy_in_one_line(tmp_path):
    from test_cli import egbench

    out = egbench("train", "ik", "--gripper", "parallel_jaw", "--frames", "100", "--out", tmp_path / "run")
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "run" / "policy.pt").is_file()
    assert len((tmp_path / "run" / "progress.csv").read_text().splitlines()) == 1 + 2  # header + two epochs

    measured = egbench("eval", "ik", "--gripper", "parallel_jaw", "--solver", "analytic", "--targets", "20")
    assert measured.returncode == 0, measured.stderr
    assert "(kinematic): 20 targets × 2 fingers" in measured.stdout and "median" in measured.stdout
    missing = egbench("eval", "ik", "--gripper", "parallel_jaw", "--solver", "sac", "--policy", tmp_path / "no.pt")
    assert missing.returncode == 2 and len(missing.stderr.strip().splitlines()) == 1
    assert "egbench train ik --gripper parallel_jaw" in missing.stderr


def test_on_an_arm_the_policy_also_commands_the_last_joint(tmp_path):
    """Mounted on the UR5, the action is the actuators plus the last arm joint; the task frame is the palm's with
    that joint at home, where the simulated fingertips turn about the joint as the arm's kinematics say."""
    from gymnasium.utils.env_checker import check_env

    from egbench_sac.solver import SacIKSolver
    from egbench_sac.training import TrainConfig, train

    env = _env("ruth", arm="ur5", max_steps=3)  # a closed loop on the arm
    check_env(env, skip_render_check=True)
    A = env.gripper.n_actuators
    assert env.action_space.shape == (A + 1,)
    env.reset(seed=0)
    action = np.linspace(-0.6, 0.6, A + 1).astype(np.float32)
    env.step(action)
    command = env.normalisation.to_actuators(action)
    predicted = env.mount.tips_in_task(env.gripper.fingertips_palm(command[None, :A]), command[None, A:])[0]
    assert np.linalg.norm(env.tips_palm() - predicted, axis=1).max() < 1e-3
    home = env.mount.tips_in_task(env.gripper.fingertips_palm(command[None, :A]), env.mount.extra_home[None])[0]
    assert np.linalg.norm(predicted - home, axis=1).min() > 5e-3  # the joint really turned the hand
    env.close()

    policy = train("parallel_jaw", tmp_path / "run", TrainConfig(frames=100, init_random_frames=50), arm="ur5")
    assert policy.metadata["arm"] == "ur5" and policy.network[-1].out_features == 2 * 2
    solver = SacIKSolver(SacIKSolver.Config(policy=str(tmp_path / "run" / "policy.pt")))
    with pytest.raises(ConfigError, match="floating-hand policy"):
        solver.policy_for(gripper_by_name_or_folder("parallel_jaw"))
