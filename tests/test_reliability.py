"""Reliability: bounded memory of PyBullet scene builds, admissible task parameters, and the
training CLI's handling of existing runs, resumes, interrupts and bad input."""

from __future__ import annotations

import gc
import itertools
import math
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from wag_gym.envs.tasks import RANGES as FAMILY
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
