"""Reliability: bounded memory of PyBullet scene builds, admissible task parameters, and the
training CLI's handling of existing runs, resumes, interrupts and bad input."""

from __future__ import annotations

import gc
import tracemalloc
from pathlib import Path

import numpy as np

from wag_gym.sim import scene as scene_module
from wag_gym.sim.scene import GraspScene, object_mesh
from wag_gym.task import DEFAULT_TASK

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
