"""Reliability: bounded memory of PyBullet scene builds, admissible task parameters, and the
training CLI's handling of existing runs, resumes, interrupts and bad input."""

from __future__ import annotations

import csv
import gc
import itertools
import math
import multiprocessing
import os
import signal
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
import yaml
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from agents import callbacks, envs, train
from agents import config as agent_config
from wag_gym.envs.task_family import RANGES as FAMILY
from wag_gym.evaluation import sb3
from wag_gym.grasp import initial_grasp
from wag_gym.sim import scene as scene_module
from wag_gym.sim.scene import GraspScene, object_mesh
from wag_gym.task import ADMISSIBLE, DEFAULT_TASK, MAX_STEPS, TaskParams

ROOT = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------------------- 1. scene memory
def _scene_bytes(snapshot: tracemalloc.Snapshot) -> int:
    """Bytes of live Python objects allocated in ``wag_gym/sim/scene.py``."""
    flt = tracemalloc.Filter(True, scene_module.__file__)
    return sum(s.size for s in snapshot.filter_traces([flt]).statistics("filename"))


def test_scene_rebuilds_allocate_no_python_objects_that_pybullet_keeps():
    # PyBullet keeps references to the mesh sequences passed to createCollisionShape and
    # createVisualShape; fresh lists on every rebuild kept ~50 KB per reset alive.
    with GraspScene(DEFAULT_TASK) as scene:
        scene.reset(DEFAULT_TASK.q_start, np.zeros(4))
        gc.collect()
        tracemalloc.start()
        try:
            before = _scene_bytes(tracemalloc.take_snapshot())
            for _ in range(20):
                scene.reset(DEFAULT_TASK.q_start, np.zeros(4))
            gc.collect()
            after = _scene_bytes(tracemalloc.take_snapshot())
        finally:
            tracemalloc.stop()
    assert after - before < 4096, f"{after - before} bytes retained by 20 scene rebuilds"


def test_object_mesh_is_built_once_per_geometry():
    a, b = DEFAULT_TASK.semi_axes
    n = 96
    first = object_mesh(a, b, n)
    assert object_mesh(a, b, n) is first
    hull, verts, idx = first
    assert len(hull) == 2 * n and len(verts) == 2 * n + 2 and len(idx) == 4 * 3 * n
    assert all(isinstance(v, tuple) and len(v) == 3 for v in hull + verts)
    assert min(idx) == 0 and max(idx) == 2 * n + 1
    with GraspScene(DEFAULT_TASK) as scene:  # the scene builds with the cached mesh
        assert scene.mesh_vertex_count == n
        scene.reset(DEFAULT_TASK.q_start, np.zeros(4))
    assert object_mesh(a, b, n) is first
    assert object_mesh(a, 0.9 * b, n) is not first  # another geometry, another mesh


# ---------------------------------------------------------------------------- 2. task ranges
@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("link_length", 2.5),
        ("link_length", 0.001),
        ("link_mass", 150.0),
        ("link_mass", 0.0),
        ("link_inertia", 1e3),
        ("link_com", -0.01),
        ("link_radius", 0.06),
        ("link_radius", -0.001),
        ("palm_length", 5.0),
        ("semi_axes", (0.185, 1.5)),
        ("semi_axes", (0.001, 0.15)),
        ("object_mass", 1e3),
        ("object_inertia", 200.0),
        ("mu", 2.5),
        ("mu", -0.1),
        ("gravity", (0.0, 200.0)),
        ("q_start", (0.0, 0.30, 4.0)),
        ("q_start", (0.0, -0.05, 0.0)),
        ("q_goal", (3.0, 0.15, 0.0)),
        ("q_goal", (0.0, 0.15, float("nan"))),
        ("t_goal", 1e6),
        ("t_goal", 200.0),
        ("t_goal", -1.0),
        ("dt", 1e-5),
        ("dt", 0.02),
        ("initial_contacts", ()),
        ("initial_contacts", ("x",)),
        ("initial_contacts", None),
    ],
)
def test_out_of_range_task_fields_raise_one_line_errors_naming_them(field, value):
    with pytest.raises(ValueError) as exc:
        DEFAULT_TASK.replace(**{field: value})
    message = str(exc.value)
    assert field in message and "\n" not in message, message


def test_out_of_range_errors_name_the_value_and_the_range():
    with pytest.raises(ValueError, match=r"t_goal = 1000000.0 is outside .* \(0, 10\] s"):
        DEFAULT_TASK.replace(t_goal=1e6)
    with pytest.raises(ValueError, match=r"dt = 1e-05 is outside .* \[0.0001, 0.01\] s"):
        DEFAULT_TASK.replace(dt=1e-5)
    with pytest.raises(ValueError, match=r"mu = 2.5 is outside .* \[0, 2\]"):
        DEFAULT_TASK.replace(mu=2.5)


def test_accepted_tasks_have_a_bounded_number_of_steps():
    lo_dt, hi_t = ADMISSIBLE["dt"][0], ADMISSIBLE["t_goal"][1]
    assert round(hi_t / lo_dt) <= MAX_STEPS
    longest = DEFAULT_TASK.replace(t_goal=hi_t, dt=lo_dt)  # the extreme corner is admitted
    assert round(longest.t_goal / longest.dt) == MAX_STEPS


def _family_task(u: dict, phi_goal_deg: float = 0.0, goal_shift: float = 0.0) -> TaskParams:
    a, b, m = u["a"], u["b"], u["object_mass"]
    phi_goal = math.radians(phi_goal_deg)
    lowest = math.sqrt((a * math.sin(phi_goal)) ** 2 + (b * math.cos(phi_goal)) ** 2)
    return DEFAULT_TASK.replace(
        q_start=(u["x_start"], u["z_start"], math.radians(u["phi_start_deg"])),
        q_goal=(u["x_goal"] + goal_shift, lowest + u["z_goal_clearance"] + goal_shift, phi_goal),
        semi_axes=(a, b),
        object_mass=m,
        object_inertia=m * (a * a + b * b) / 4.0,
        mu=u["mu"],
        link_radius=u["link_radius"],
    )


def test_the_default_task_and_every_corner_of_the_families_are_admitted():
    assert TaskParams() == DEFAULT_TASK
    names = list(FAMILY)
    for corner in itertools.product(*(FAMILY[k] for k in names)):
        _family_task(dict(zip(names, corner)))  # the randomized family's extremes
    # a wider family: goal rotations of +-45 deg, goal shifts of +-5 cm, mu down to 0.1
    low = {k: v[0] for k, v in FAMILY.items()}
    high = {k: v[1] for k, v in FAMILY.items()}
    for u, phi, shift in itertools.product((low, high), (-45.0, 45.0), (-0.05, 0.05)):
        _family_task({**u, "mu": 0.1}, phi_goal_deg=phi, goal_shift=shift)
    DEFAULT_TASK.replace(link_radius=0.0, mu=0.0, gravity=(0.0, 0.0))  # the paper's lines


def test_initial_grasp_of_a_short_task_ranks_with_an_admissible_step():
    # the ranking plans used dt = 5 ms, which a task shorter than 50 ms does not admit
    task = DEFAULT_TASK.replace(t_goal=0.02)
    grasp = initial_grasp(task)  # (moving 15 cm in 20 ms is beyond any grasp: it stops early)
    assert grasp.n_candidates > 0 and 0.0 < grasp.rolling_reach <= task.t_goal


@pytest.mark.parametrize(
    ("option", "value"),
    [("n_points", 10**6), ("n_points", 2.5), ("s_margin", 0.2), ("reach_dt", 0.0)],
)
def test_initial_grasp_options_out_of_range_are_named(option, value):
    with pytest.raises(ValueError, match=option):
        initial_grasp(DEFAULT_TASK, **{option: value})


def test_scene_names_an_ellipse_too_elongated_for_its_hull_margin():
    with pytest.raises(ValueError, match="semi_axes"):
        GraspScene(DEFAULT_TASK.replace(semi_axes=(1.0, 0.02)))


# ---------------------------------------------------------------------------- 3-4. training CLI
TINY = [
    "--algo", "maskable_ppo",
    "--env-id", "WholeArmGraspDiscrete-v0",
    "--timesteps", "32",
    "--n-envs", "1",
    "--set", "vec_env=dummy",
    "--set", "progress_bar=false",
    "--set", "eval.freq=32",
    "--set", "eval.n_episodes=1",
    "--set", "checkpoint.freq=0",
    "--set", "n_steps=16",
    "--set", "batch_size=16",
    "--set", "n_epochs=1",
]  # fmt: skip


def _config(run: Path) -> dict:
    return yaml.safe_load((run / "config.yaml").read_text())


def _eval_rows(run: Path) -> list[dict]:
    with (run / "evaluations.csv").open() as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    """A finished 32-step MaskablePPO run (not to be modified by the tests)."""
    return train.main([*TINY, "--out", str(tmp_path_factory.mktemp("runs") / "tiny")])


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("python -m agents.train: "), err
    return lines[0]


def test_an_existing_run_is_refused_unless_overwrite_which_clears_it(tmp_path, capsys):
    out = tmp_path / "run"
    train.main([*TINY, "--out", str(out)])
    model = (out / "model.zip").read_bytes()
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        train.main([*TINY, "--out", str(out), "--seed", "1"])
    assert exc.value.code == 2
    assert "already holds a run" in _one_error_line(capsys)
    assert (out / "model.zip").read_bytes() == model and _config(out)["seed"] == 0
    (out / "stale.txt").write_text("from the first run")
    train.main([*TINY, "--out", str(out), "--seed", "1", "--overwrite"])
    assert not (out / "stale.txt").exists() and _config(out)["seed"] == 1
    assert [r["timesteps"] for r in _eval_rows(out)] == ["32"]  # one run, no mixing
    assert _config(out)["interrupted"] is False and _config(out)["num_timesteps"] == 32


def test_overwrite_only_replaces_a_run_directory(tmp_path, capsys):
    other = tmp_path / "notes"
    other.mkdir()
    (other / "keep.txt").write_text("not a run")
    with pytest.raises(SystemExit) as exc:
        train.main([*TINY, "--out", str(other), "--overwrite"])
    assert exc.value.code == 2 and "holds no config.yaml" in _one_error_line(capsys)
    assert (other / "keep.txt").read_text() == "not a run"


def test_resume_writes_a_new_directory_and_records_its_source(tiny_run, capsys):
    source = tiny_run / "model.zip"
    before = source.read_bytes()
    first = train.main([*TINY, "--resume", str(source)])
    assert first == tiny_run.with_name("tiny-resumed")
    second = train.main([*TINY, "--resume", str(source)])
    assert second == tiny_run.with_name("tiny-resumed-2")
    assert source.read_bytes() == before and _config(tiny_run)["num_timesteps"] == 32
    config = _config(first)
    assert config["resumed_from"] == str(source) and config["resumed_from_num_timesteps"] == 32
    assert config["num_timesteps"] == 64
    capsys.readouterr()
    for out in (tiny_run, tiny_run.parent):  # its folder, or a folder containing it
        with pytest.raises(SystemExit) as exc:
            train.main([*TINY, "--resume", str(source), "--out", str(out), "--overwrite"])
        assert exc.value.code == 2 and "folder of the --resume checkpoint" in _one_error_line(
            capsys
        )
    assert source.read_bytes() == before


class _InterruptAt(BaseCallback):
    """Raise KeyboardInterrupt (as Ctrl-C does) at the ``n``-th step of the training."""

    n = 5

    def _on_step(self) -> bool:
        if self.n_calls == self.n:
            raise KeyboardInterrupt
        return True


def test_ctrl_c_saves_a_consistent_run_and_exits_130(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(callbacks, "EpisodeCostCallback", _InterruptAt)
    out = tmp_path / "interrupted"
    with pytest.raises(SystemExit) as exc:
        train.main([*TINY, "--out", str(out)])
    assert exc.value.code == train.EXIT_INTERRUPTED == 130
    line = _one_error_line(capsys)
    assert "interrupted after 5 steps" in line and str(out / "model.zip") in line
    config = _config(out)
    assert config["num_timesteps"] == 5 and config["interrupted"] is True
    model = sb3.load_model(sb3.ALGOS["maskable_ppo"], out / "model.zip")
    assert model.num_timesteps == 5


def _worker_survives_sigint() -> None:
    """In a child process: make a worker env, get SIGINT, then step it (exit code 0 if alive).
    The child starts from the default handler, as a terminal's process does (a background job
    without job control inherits SIGINT ignored)."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    env = envs.make_env("WholeArmGraspDiscrete-v0", ignore_sigint=True, physics="model")
    env.reset(seed=0)
    os.kill(os.getpid(), signal.SIGINT)  # a terminal's Ctrl-C reaches every worker too
    env.step(int(np.flatnonzero(env.unwrapped.action_masks())[0]))
    env.close()


def test_subproc_workers_ignore_sigint_and_the_learner_does_not(tiny_run, monkeypatch):
    # (tiny_run: the parent has the default task's grasp cached, so the forked child is fast)
    child = multiprocessing.get_context("fork").Process(target=_worker_survives_sigint)
    child.start()
    child.join(timeout=60)
    assert child.exitcode == 0  # the default handler would have raised KeyboardInterrupt
    # only SubprocVecEnv workers are asked to ignore it; the learner's own envs are not
    seen = []
    monkeypatch.setattr(envs, "make_vec_env", lambda *a, **kw: seen.append(kw) or "venv")
    for vec_env, n_envs in (("subproc", 2), ("subproc", 1), ("dummy", 2)):
        settings = agent_config.run_settings({"vec_env": vec_env})
        envs.make_train_env("WholeArmGraspDiscrete-v0", n_envs, 0, settings)
    assert [kw["env_kwargs"]["ignore_sigint"] for kw in seen] == [True, False, False]
    assert seen[0]["vec_env_cls"] is SubprocVecEnv and seen[2]["vec_env_cls"] is DummyVecEnv
    # from the default handler (the suite may run with SIGINT ignored, as a background job
    # without job control), the learner's own env leaves it in place
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        envs.make_env("WholeArmGraspDiscrete-v0", physics="model").close()
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
        envs.make_env("WholeArmGraspDiscrete-v0", physics="model", ignore_sigint=True).close()
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN  # what a worker asks for
    finally:
        signal.signal(signal.SIGINT, previous)


@pytest.mark.parametrize(
    ("extra", "expected"),
    [
        (["--set", "learning_rate=abc"], "learning_rate must be a finite number"),
        (["--set", "batch_size=-4"], "batch_size must be an integer >= 1, got -4"),
        (["--set", "n_epochs=0"], "n_epochs must be an integer >= 1, got 0"),
        (["--set", "gamma=1.5"], "gamma must be a number in [0, 1], got 1.5"),
        (["--set", "normalize_advantage=yes please"], "normalize_advantage must be true or false"),
        (["--set", "batch_size=1"], "batch_size = 1 must be >= 2 with normalize_advantage"),
        (["--out", "/proc/x"], "--out '/proc/x' cannot be written"),
        (["--set", "policy_kwargs.net_arch=abc"], "cannot build MaskablePPO from the config"),
    ],
)
def test_bad_training_input_is_one_line_with_exit_status_2(tmp_path, capsys, extra, expected):
    out = tmp_path / "never"
    argv = [*TINY, "--out", str(out), *extra] if "--out" not in extra else [*TINY, *extra]
    with pytest.raises(SystemExit) as exc:
        train.main(argv)
    assert exc.value.code == 2
    assert expected in _one_error_line(capsys)
    assert not out.exists()  # a refused run leaves nothing behind


def test_resume_must_be_a_checkpoint_of_the_same_algorithm(tiny_run, tmp_path, capsys):
    bad = tmp_path / "notes.zip"
    bad.write_text("not a zip")
    dqn = ["--algo", "dqn", *TINY[2:12]]  # the env, steps and run settings, no PPO sizes
    cases = [
        ([*TINY, "--resume", str(tiny_run / "config.yaml")], "is not a Stable-Baselines3 model"),
        ([*TINY, "--resume", str(bad)], "is not a Stable-Baselines3 model"),
        (
            [*dqn, "--resume", str(tiny_run / "model.zip")],
            "is a maskable_ppo checkpoint, not dqn",
        ),
    ]
    for argv, expected in cases:
        with pytest.raises(SystemExit) as exc:
            train.main([*argv, "--out", str(tmp_path / "out")])
        assert exc.value.code == 2 and expected in _one_error_line(capsys)


def test_cli_errors_in_a_real_process_are_one_line():
    proc = subprocess.run(
        [sys.executable, "-m", "agents.train", *TINY, "--set", "learning_rate=abc"],
        capture_output=True,
        text=True,
        check=False,
        cwd=ROOT,
    )
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [
        "python -m agents.train: error: hyperparameter learning_rate must be a finite number "
        "for MaskablePPO, got 'abc'"
    ]
