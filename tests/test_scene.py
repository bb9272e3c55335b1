"""The PyBullet scene mirrors the analytic model (wag_gym.sim.scene)."""

from __future__ import annotations

import math

import numpy as np
import pybullet
import pytest

from wag_gym.mechanics.contact import (
    CF_GAP,
    CF_GN,
    CF_GT,
    CF_JN,
    CF_JT,
    N_FIELDS,
    contact_kinematics,
    point_ellipse_distance,
)
from wag_gym.mechanics.hand import hand_dynamics, link_points
from wag_gym.sim.scene import (
    HULL_MARGIN,
    MAX_DT,
    MESH_TOLERANCE,
    OBJECT_DEPTH,
    GraspScene,
    ellipse_vertex_count,
    hull_vertices_2d,
    outline_error_bound,
)
from wag_gym.task import DEFAULT_TASK, TaskParams

TASK = DEFAULT_TASK
P = TASK.packed()
THETA_GRASP = np.radians([118.73076801, -66.37753855, 54.93507329, 69.75463401])
THETA_AWAY = np.array([-np.pi / 2, 0.0, -np.pi / 2, 0.0])  # fingers behind the palm


@pytest.fixture(scope="module")
def scene():
    s = GraspScene(TASK)
    yield s
    s.close()


def _rot(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def _static_torque(task: TaskParams, q, theta, links=(1, 3), friction_use=0.5):
    """Model torques holding the object at rest with contacts on ``links`` (rolling).

    The contact forces are the least-norm solution of the object's equilibrium ``G f = -m g``
    with ``|f_T| <= friction_use * mu * f_N`` at every contact (the squeeze is the null space
    of ``G``; each friction constraint is linear in its coefficient, which gives an interval).

    Returns:
        ``(tau, gaps)``: ``tau = g_a + J^T f`` and the model's gaps of ``links``.
    """
    p = task.packed()
    rec = np.zeros(N_FIELDS)
    G, J, gaps = [], [], []
    for k in links:
        contact_kinematics(p, np.asarray(q, float), np.zeros(3), theta, np.zeros(4), k, rec)
        G += [rec[CF_GN : CF_GN + 3].copy(), rec[CF_GT : CF_GT + 3].copy()]
        J += [rec[CF_JN : CF_JN + 4].copy(), rec[CF_JT : CF_JT + 4].copy()]
        gaps.append(rec[CF_GAP])
    G, J = np.array(G).T, np.array(J)
    m = task.object_mass
    f0 = np.linalg.lstsq(G, -m * np.array([task.gravity[0], task.gravity[1], 0.0]), rcond=None)[0]
    null = np.linalg.svd(G)[2][-1]  # f = f0 + lam * null, |f|^2 = |f0|^2 + lam^2
    mu = friction_use * task.mu
    lo, hi = -np.inf, np.inf
    for i in range(len(links)):
        for row in (np.array([1.0, 0.0]), np.array([mu, -1.0]), np.array([mu, 1.0])):
            c0, c1 = row @ f0[2 * i : 2 * i + 2], row @ null[2 * i : 2 * i + 2]  # c0 + lam c1 >= 0
            if c1 > 0:
                lo = max(lo, -c0 / c1)
            elif c1 < 0:
                hi = min(hi, -c0 / c1)
            else:
                assert c0 >= 0
    assert lo <= hi, "no static force solution"
    f = f0 + float(np.clip(0.0, lo, hi)) * null
    _, ga = hand_dynamics(p, theta, np.zeros(4))
    return ga + J.T @ f, np.array(gaps)


def _hold(scene, theta_ref, tau_ref, n, kp=300.0, kd=3.0):
    for _ in range(n):
        th, thd = scene.joint_state()
        scene.apply_torques(tau_ref + kp * (theta_ref - th) - kd * thd)
        scene.step()


# ---------------------------------------------------------------------- dynamics vs model
def test_mass_matrix_matches_model(scene):
    rng = np.random.default_rng(1)
    for _ in range(8):
        theta = rng.uniform(-np.pi, np.pi, 4)
        M_model = hand_dynamics(P, theta, np.zeros(4))[0]
        np.testing.assert_allclose(scene.mass_matrix(theta), M_model, rtol=0, atol=1e-9)


def test_inverse_dynamics_matches_model(scene):
    rng = np.random.default_rng(2)
    for _ in range(8):
        theta, thd, thdd = (rng.uniform(-3, 3, 4) for _ in range(3))
        Ma, ga = hand_dynamics(P, theta, thd)
        np.testing.assert_allclose(
            scene.inverse_dynamics(theta, thd, thdd), Ma @ thdd + ga, rtol=0, atol=1e-8
        )


def test_inverse_dynamics_follows_task_gravity():
    task = TASK.replace(gravity=(3.0, -7.0))
    with GraspScene(task) as s:
        theta, thd = np.array([0.3, -0.5, 2.0, 0.7]), np.array([1.0, -2.0, 0.5, 3.0])
        Ma, ga = hand_dynamics(task.packed(), theta, thd)
        np.testing.assert_allclose(s.inverse_dynamics(theta, thd, np.zeros(4)), ga, atol=1e-8)


def test_forward_kinematics_matches_link_points(scene):
    rng = np.random.default_rng(3)
    for _ in range(5):
        theta = rng.uniform(-np.pi, np.pi, 4)
        scene.reset(TASK.q_start, theta)
        np.testing.assert_array_equal(scene.joint_state()[0], theta)
        pts = link_points(P, theta)
        for k in range(4):
            origin, angle = scene.link_frame(k)
            tip = origin + TASK.link_length * np.array([math.cos(angle), math.sin(angle)])
            np.testing.assert_allclose(origin, pts[k, 0], rtol=0, atol=1e-9)
            np.testing.assert_allclose(tip, pts[k, 1], rtol=0, atol=1e-9)


# ---------------------------------------------------------------------- object
def test_object_pose_round_trip(scene):
    q = np.array([0.01, 0.3, 0.35])
    qd = np.array([0.2, -0.1, 0.5])
    scene.reset(q, THETA_AWAY, q_dot=qd)
    q_out, qd_out = scene.object_state()
    np.testing.assert_array_equal(q_out, q)
    np.testing.assert_array_equal(qd_out, qd)
    a, b = TASK.semi_axes
    pos, R = scene.object_frame()
    np.testing.assert_allclose(pos, [q[0], 0.0, q[1]], atol=1e-12)
    for psi in np.linspace(0.0, 2 * np.pi, 13):
        body = np.array([a * math.cos(psi), b * math.sin(psi)])
        expected = q[:2] + _rot(q[2]) @ body
        world = pos + R @ np.array([body[0], 0.0, body[1]])
        np.testing.assert_allclose(world[[0, 2]], expected, atol=1e-12)
        assert abs(world[1]) < 1e-15
    # the planar joints make the object's generalized mass exactly diag(m, m, I)
    np.testing.assert_allclose(
        scene.client.calculateMassMatrix(scene.object_id, [float(v) for v in q]),
        np.diag([TASK.object_mass, TASK.object_mass, TASK.object_inertia]),
        rtol=0,
        atol=1e-12,
    )
    # the collision hull's vertices lie on the margin-compensated outline, posed like the model
    c = scene.client
    n_vert, verts = c.getMeshData(scene.object_id, GraspScene.OBJECT_LINK)
    n = scene.mesh_vertex_count
    assert n_vert == 2 * n
    hull = hull_vertices_2d(a, b, n)
    for v in verts:
        # Bullet's hull computer moves the vertices by a few 1e-5 m (observed <= 4e-5, inward)
        local = np.array([v[0], v[2]])
        assert np.min(np.linalg.norm(hull - local, axis=1)) < 1e-4
        assert -HULL_MARGIN - 1e-4 < point_ellipse_distance(a, b, *local) < -HULL_MARGIN + 1e-9
        assert abs(abs(v[1]) - 0.5 * OBJECT_DEPTH) < 1e-12
        world = pos + R @ np.asarray(v)
        np.testing.assert_allclose(world[[0, 2]], q[:2] + _rot(q[2]) @ local, atol=1e-12)


@pytest.mark.parametrize("gravity", [(0.0, 9.81), (2.0, -5.0)])
def test_free_fall_is_planar(gravity):
    task = TASK.replace(gravity=gravity)
    q0 = np.array([0.01, 0.3, 0.35])
    with GraspScene(task) as s:
        s.reset(q0, THETA_AWAY)
        n = 100
        s.step(n)
        assert s.contacts() == []
        q, qd = s.object_state()
    t = n * task.dt
    for i, g in ((0, gravity[0]), (1, gravity[1])):
        if g == 0.0:
            assert q[i] == q0[i] and qd[i] == 0.0
        else:
            assert abs((q[i] - q0[i]) - 0.5 * g * t * t) < 1e-3
            assert abs(qd[i] - g * t) < 1e-9
    assert q[2] == q0[2] and qd[2] == 0.0


def test_mesh_outline_error():
    a, b = TASK.semi_axes
    n = ellipse_vertex_count(a, b)
    bound = outline_error_bound(a, b, n)
    assert bound < 0.5e-3
    assert outline_error_bound(a, b, n - 1) > MESH_TOLERANCE  # n is the smallest such count
    # exact outline error of (hull + margin) against the ellipse, by dense sampling
    hull = hull_vertices_2d(a, b, n)
    psi = np.linspace(0.0, 2 * np.pi, 4000, endpoint=False)
    E = np.stack([a * np.cos(psi), b * np.sin(psi)], axis=1)
    A, B = hull, np.roll(hull, -1, axis=0)
    AB = B - A
    t = np.clip(np.einsum("pij,ij->pi", E[:, None, :] - A[None], AB) / np.sum(AB * AB, 1), 0, 1)
    d = np.linalg.norm(E[:, None, :] - (A[None] + t[..., None] * AB[None]), axis=2).min(axis=1)
    err = d - HULL_MARGIN  # hull + margin lies inside the ellipse
    assert np.all(err >= -1e-12)
    assert err.max() < 1.05 * bound
    # and what Bullet actually sees: sphere probes just outside the ellipse along its normals
    with GraspScene(TASK) as s:
        q = np.array([0.02, 0.3, 0.4])
        s.reset(q, THETA_AWAY)
        c = s.client
        rs, d0 = 0.002, 0.005
        probe = c.createMultiBody(0.0, c.createCollisionShape(pybullet.GEOM_SPHERE, radius=rs))
        measured = []
        for ps in np.linspace(0.0, 2 * np.pi, 181):
            e = np.array([a * math.cos(ps), b * math.sin(ps)])
            nrm = np.array([b * math.cos(ps), a * math.sin(ps)])
            x = q[:2] + _rot(q[2]) @ (e + (d0 + rs) * nrm / np.linalg.norm(nrm))
            c.resetBasePositionAndOrientation(probe, (x[0], 0.0, x[1]), (0, 0, 0, 1))
            pts = c.getClosestPoints(s.object_id, probe, 0.05, linkIndexA=GraspScene.OBJECT_LINK)
            measured.append(min(pt[8] for pt in pts))
        dev = np.array(measured) - d0  # > 0: Bullet's outline lies inside the ellipse
        print(f"probe outline error: {dev.min():.2e} .. {dev.max():.2e} m, bound {bound:.2e}")
        assert np.abs(dev).max() < 0.5e-3
        assert dev.min() > -1e-6
        assert dev.max() < bound + 1e-4


# ---------------------------------------------------------------------- lifetime
def test_scenes_are_independent_and_close_cleanly():
    s1, s2 = GraspScene(TASK), GraspScene(TASK)
    assert s1.client_id != s2.client_id
    s1.reset(TASK.q_start, THETA_AWAY)
    s2.reset(TASK.q_start, THETA_AWAY)
    before = s2.object_state()
    s1.step(50)
    assert s1.object_state()[0][1] > TASK.q_start[1]
    after = s2.object_state()
    np.testing.assert_array_equal(before[0], after[0])
    np.testing.assert_array_equal(before[1], after[1])
    ids = [s1.client_id, s2.client_id]
    s1.close()
    s1.close()
    s2.close()
    del s2
    for cid in ids:
        assert pybullet.getConnectionInfo(physicsClientId=cid)["isConnected"] == 0
    with pytest.raises(RuntimeError):
        s1.step()
    ids = []
    for _ in range(200):
        s = GraspScene(TASK)
        ids.append(s.client_id)
        s.close()
    assert all(
        pybullet.getConnectionInfo(physicsClientId=cid)["isConnected"] == 0 for cid in set(ids)
    )
    assert len(set(ids)) < 200  # ids are released and reused


def test_dt_limit():
    with pytest.raises(ValueError, match="physics step"):
        GraspScene(TASK.replace(dt=2 * MAX_DT))


def test_deterministic_reset(scene):
    tau, _ = _static_torque(TASK, TASK.q_start, THETA_GRASP)

    def run(s):
        s.reset(TASK.q_start, THETA_GRASP)
        _hold(s, THETA_GRASP, tau, 80)
        return np.concatenate(s.object_state() + s.joint_state())

    first = run(scene)
    scene.step(30)  # history that a reset must forget
    np.testing.assert_array_equal(run(scene), first)
    with GraspScene(TASK) as other:
        np.testing.assert_array_equal(run(other), first)


def test_torque_is_held_between_steps():
    tau = np.array([0.5, -0.3, 0.2, 0.1])
    with GraspScene(TASK) as a, GraspScene(TASK) as b:
        for s in (a, b):
            s.reset(TASK.q_start, THETA_AWAY)
            s.apply_torques(tau)
        a.step(20)
        for _ in range(20):
            b.step()
        np.testing.assert_array_equal(a.joint_state()[0], b.joint_state()[0])
        assert np.all(np.abs(a.joint_state()[0] - THETA_AWAY) > 1e-4)


# ---------------------------------------------------------------------- contacts
def test_initial_grasp_contacts(scene):
    q0 = np.asarray(TASK.q_start)
    tau, gaps = _static_torque(TASK, q0, THETA_GRASP)
    assert np.all(np.abs(gaps) < 1e-6)  # the model's gap of links 1 and 3 is ~0
    scene.reset(q0, THETA_GRASP)
    _hold(scene, THETA_GRASP, tau, 100)
    recs = scene.contacts()
    links = {r.link for r in recs}
    assert links == {1, 3}
    q, _ = scene.object_state()
    assert np.abs(q - q0).max() < 5e-3  # held near the start pose
    for r in recs:
        assert r.normal_force > 0.0
        assert abs(r.friction_force) <= TASK.mu * r.normal_force * (1 + 1e-6)
        assert abs(r.distance) < 1e-3
        np.testing.assert_allclose(np.linalg.norm(r.normal), 1.0)
        assert abs(r.tangential_velocity) < 1e-3  # rolling (held)
    # the reported forces balance gravity on the object (checks the sign conventions)
    _hold(scene, THETA_GRASP, tau, 100)
    F, M = np.zeros(2), 0.0
    n_avg = 20
    for _ in range(n_avg):
        _hold(scene, THETA_GRASP, tau, 1)
        q, _ = scene.object_state()
        for r in scene.contacts():
            f = r.normal_force * r.normal + r.friction_force * r.tangent
            F += f / n_avg
            arm = r.point - q[:2]
            M += (arm[0] * f[1] - arm[1] * f[0]) / n_avg
    weight = TASK.object_mass * np.asarray(TASK.gravity)
    np.testing.assert_allclose(F, -weight, atol=0.02 * np.linalg.norm(weight))
    assert abs(M) < 0.05


def test_sliding_contact_reports_velocity_and_friction():
    """Push link 1 along the fixed object harder than friction allows: it slides."""
    q0 = np.asarray(TASK.q_start)
    theta0 = np.concatenate([THETA_GRASP[:2], THETA_AWAY[2:]])
    f_n, f_t = 10.0, 4.0  # |f_t| > mu f_n
    rec = np.zeros(N_FIELDS)
    with GraspScene(TASK) as s:
        s.reset(q0, theta0)
        c = s.client
        c.setJointMotorControlArray(
            s.object_id,
            [0, 1, 2],
            pybullet.VELOCITY_CONTROL,
            targetVelocities=[0.0] * 3,
            forces=[1e5] * 3,
        )
        hit = []
        for i in range(60):
            th, thd = s.joint_state()
            contact_kinematics(P, q0, np.zeros(3), th, thd, 1, rec)
            _, ga = hand_dynamics(P, th, thd)
            tau = ga + f_n * rec[CF_JN : CF_JN + 4] + f_t * rec[CF_JT : CF_JT + 4]
            tau[2:] = ga[2:] + 50.0 * (theta0[2:] - th[2:]) - 2.0 * thd[2:]
            s.apply_torques(tau)
            s.step()
            if i >= 20:
                hit += [r for r in s.contacts() if r.link == 1]
        assert len(hit) >= 20
        assert {r.link for r in s.contacts()} == {1}
    for r in hit:
        assert r.tangential_velocity < -1e-3  # the link runs ahead along +T
        # friction on the object drags it along +T, at the Coulomb limit
        np.testing.assert_allclose(r.friction_force, TASK.mu * r.normal_force, rtol=1e-6)
        assert r.normal_force > 1.0


# ---------------------------------------------------------------------- rendering
def test_render_rgb(scene):
    scene.reset(TASK.q_start, THETA_GRASP)
    scene.set_link_colors([(1, 0, 0, 1), (0, 1, 0, 1), (0, 0, 1, 1), (1, 1, 0, 1)])
    img = scene.render_rgb(160, 120)
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.std() > 5.0
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 10
