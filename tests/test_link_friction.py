"""Per-link friction (``TaskParams.link_mu``, docs/modeling.md §4): model, scene and checks.

``link_mu=None`` (every link has ``mu``) must be today's model bit for bit, four equal values the
scalar bit for bit; with unequal values every contact uses its own link's coefficient in the
friction pyramid (eq. 4-5), in the sliding friction force (eq. 9-11, 19) and so in eq. 12-13,
the force problem (eq. 32) and the energy the sliding contacts dissipate.
"""

from __future__ import annotations

import hashlib
import json

import gymnasium as gym
import numpy as np
import pytest
from test_inverse import _energy, _per_segment_integral, _residuals

import wag_gym as wg
from wag_gym.envs.mismatch import PlantDraw
from wag_gym.mechanics.feasibility import check_feasibility_batch
from wag_gym.modes import ContactMode, mode_index
from wag_gym.plan import load_task
from wag_gym.sim.scene import GraspScene
from wag_gym.task import _N_PACKED, P_MU

#: A per-link task whose scalar ``mu`` (0.3) is no link's coefficient, so a kernel that read
#: ``mu`` or another link's value anywhere would differ: finger 1's distal link is smooth (0.12),
#: finger 2's padded (0.45).
LINK_MU = (0.15, 0.12, 0.25, 0.45)
TASK_PL = wg.DEFAULT_TASK.replace(mu=0.3, link_mu=LINK_MU)
#: The paper's S1R2 after rolling: finger 1 slides on its smooth link 1, finger 2 rolls on its
#: padded link 3 (with one mu of 0.2 the rolling contact leaves its pyramid at the switch,
#: results/paper); finger 1's first link touches at 1.771 s and joins sliding.
PLAN_PL = (["-R-R", "-S-R"], [1.0])

#: Today's model (before ``link_mu`` existed) on the default task and at ``mu=0.35``: the initial
#: grasp (theta, mu_required) and, for each of :data:`PLANS`, its cost, its largest torque, its
#: final joint angles' sum and whether it is feasible. They held bit for bit at b5481a8 on the
#: machine that first pinned them (as a SHA-256 of the arrays); numba compiles for the host
#: CPU, so another host differs in the last bits, and the figures are compared to 1e-9.
TODAY = {
    0.2: [2.3632970766107935, -1.5452771234808649, 0.9924599634403332, 1.1626972878531578,
          0.0490463141569375, 105.83204335492445, 5.782683943333, 3.021065237163205, 1.0,
          128.1902693238532, 6.3811913799767215, 3.181432652700998, 1.0, 65.00973509881771,
          6.115912316012169, 3.0925368972972596, 0.0],
    0.35: [2.3632970766107935, -1.5452771234808649, 0.9924599634403332, 1.1626972878531578,
           0.0490463141569375, 83.0254380449612, 5.1891168831345995, 3.021065237163205, 1.0,
           58.564962914082074, 7.170585804710624, 3.0958954612347753, 0.0, 47.94126302982145,
           6.784898504235504, 3.0925368972972596, 0.0],
}  # fmt: skip
#: The plans of :func:`_digest` and :func:`_figures`: modes and switching times.
PLANS = ((["-R-R"], []), (["-R-R", "-R-S"], [1.0]), (["-R-R", "-S-R"], [1.2]))


def _figures(task: wg.TaskParams) -> list[float]:
    """The figures of :data:`TODAY` for ``task``."""
    grasp = wg.initial_grasp(task)
    out = [*map(float, grasp.theta), float(grasp.mu_required)]
    for modes, times in PLANS:
        r = wg.evaluate_plan(task, modes, times, theta0=grasp.theta)
        out += [r.cost, float(np.abs(r.tau).max()), float(r.theta[-1].sum()), float(r.feasible)]
    return out


def _digest(task: wg.TaskParams) -> str:
    """SHA-256 over the grasp, three plans' arrays, a batch of verdicts and mode matrices."""
    h = hashlib.sha256()
    grasp = wg.initial_grasp(task)
    h.update(grasp.theta.tobytes())
    h.update(np.float64(grasp.mu_required).tobytes())
    for modes, times in PLANS:
        r = wg.evaluate_plan(task, modes, times, theta0=grasp.theta)
        for name in (
            "theta",
            "theta_dot",
            "tau",
            "f_n",
            "f_t",
            "smallest_singular_values",
            "min_principal_minor",
        ):
            h.update(np.ascontiguousarray(getattr(r, name)).tobytes())
        h.update(np.float64(r.cost).tobytes())
    modes = np.array(
        [ContactMode(m).codes for m in ("-R-R", "-R-S", "-S-R", "-S-S", "RR-R", "SS-R")]
    )
    for out in check_feasibility_batch(task, task.q_start, grasp.theta, modes, forces=True):
        h.update(np.ascontiguousarray(out).tobytes())
    for m in ("-R-R", "-R-S", "SR-R"):
        mm = wg.mode_matrices(task, task.q_start, grasp.theta, m)
        for X in (mm.G_Amu, mm.J_Amu, mm.B_mu, mm.A):
            h.update(np.ascontiguousarray(X).tobytes())
    return h.hexdigest()


@pytest.fixture(scope="module")
def grasp_pl():
    return wg.initial_grasp(TASK_PL)


@pytest.fixture(scope="module")
def plan_pl(grasp_pl):
    return wg.evaluate_plan(TASK_PL, *PLAN_PL, theta0=grasp_pl.theta)


# ------------------------------------------------------------------- None and equal values
@pytest.mark.parametrize("mu", sorted(TODAY))
def test_none_is_today(mu):
    task = wg.DEFAULT_TASK.replace(mu=mu)
    assert task.link_mu is None and task.link_friction == (mu,) * 4
    np.testing.assert_allclose(_figures(task), TODAY[mu], rtol=1e-9, atol=1e-12)


def test_packed_layout_keeps_every_earlier_offset():
    """numba's cache keeps compiled offsets of unchanged modules (wag_gym/task.py): the offsets
    before per-link friction stay, the per-link mu goes at the end."""
    from wag_gym import task as t

    before = {"P_LEN": 0, "P_MASS": 4, "P_INERTIA": 8, "P_COM": 12, "P_BASE_X": 16,
              "P_BASE_Z": 18, "P_A": 20, "P_B": 21, "P_MO": 22, "P_IO": 23, "P_R": 25,
              "P_GX": 26, "P_GZ": 27}  # fmt: skip
    assert {k: getattr(t, k) for k in before} == before and P_MU == 28 == _N_PACKED - 4
    p = wg.DEFAULT_TASK.packed()
    assert p.shape == (_N_PACKED,) and np.all(p[P_MU : P_MU + 4] == 0.2)
    q = TASK_PL.packed()
    assert tuple(q[P_MU : P_MU + 4]) == LINK_MU
    # only the friction slots differ from the scalar task's
    other = np.ones(_N_PACKED, bool)
    other[P_MU : P_MU + 4] = False
    assert np.array_equal(q[other], wg.DEFAULT_TASK.packed()[other])


@pytest.mark.parametrize("mu", [0.2, 0.35])
def test_equal_link_mu_is_the_scalar_bit_for_bit(mu):
    task = wg.DEFAULT_TASK.replace(mu=mu)
    assert _digest(task.replace(link_mu=(mu,) * 4)) == _digest(task)


def test_equal_link_mu_reference_engine_bit_for_bit(grasp_pl):
    task = wg.DEFAULT_TASK.replace(mu=0.35)
    grasp = wg.initial_grasp(task)
    a = wg.evaluate_plan(task, ["-R-R", "-R-S"], [1.0], theta0=grasp.theta, engine="reference")
    b = wg.evaluate_plan(
        task.replace(link_mu=(0.35,) * 4),
        ["-R-R", "-R-S"],
        [1.0],
        theta0=grasp.theta,
        engine="reference",
    )
    for name in ("theta", "tau", "f_n", "f_t"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name


# ------------------------------------------------------------------- per-link mechanics
def test_per_link_plan_differs_from_every_uniform_mu(grasp_pl, plan_pl):
    assert plan_pl.feasible, plan_pl.failure
    assert [(e.link, e.joined_as) for e in plan_pl.events] == [(0, "S")]
    for mu in sorted(set(LINK_MU) | {0.3}):
        uniform = wg.evaluate_plan(wg.DEFAULT_TASK.replace(mu=mu), *PLAN_PL, theta0=grasp_pl.theta)
        n = min(len(uniform.t), len(plan_pl.t))
        assert np.abs(uniform.tau[:n] - plan_pl.tau[:n]).max() > 1e-3, mu


def test_kernel_agrees_with_reference(grasp_pl, plan_pl):
    ref = wg.evaluate_plan(TASK_PL, *PLAN_PL, theta0=grasp_pl.theta, engine="reference")
    n = len(ref.t)  # the reference stops at the first contact event (1.771 s)
    assert n > 1700
    for name in ("theta", "theta_dot", "tau", "f_n", "f_t"):
        a, b = getattr(plan_pl, name)[:n], getattr(ref, name)[:n]
        assert np.abs(a - b).max() <= 1e-8 * max(1.0, np.abs(b).max()), name
    assert np.allclose(
        plan_pl.smallest_singular_values[:n], ref.smallest_singular_values[:n], atol=1e-9
    )
    assert np.allclose(plan_pl.min_principal_minor[:n], ref.min_principal_minor[:n], atol=1e-9)


def test_newton_euler_residuals_eq_12_13(plan_pl):
    r12, r13 = _residuals(TASK_PL, plan_pl)
    assert r12.max() < 1e-8 and r13.max() < 1e-8


def test_friction_laws_use_the_contacts_link(plan_pl):
    """Rolling: ``|f_T| <= mu_k f_N``, and link 3 needs more than links 0 and 1 have (0.15,
    0.12); sliding: ``f_T = -mu_k sign(v_T) f_N`` on link k."""
    r = plan_pl
    n_sliding = {0: 0, 1: 0}
    use3 = []
    for i in range(len(r.t)):
        mode = ContactMode(r.modes[i])
        for k in mode.contacts:
            mu = LINK_MU[k]
            assert r.f_n[i, k] >= -1e-7
            if mode.text[k] == "R":
                assert abs(r.f_t[i, k]) <= mu * r.f_n[i, k] + 1e-7
                if k == 3 and r.segment[i] == 1:
                    use3.append(abs(r.f_t[i, k]) / r.f_n[i, k])
            elif abs(r.slip_velocity[i, k]) > 1e-6:
                n_sliding[k] += 1
                assert r.f_t[i, k] == pytest.approx(
                    -mu * r.f_n[i, k] * np.sign(r.slip_velocity[i, k]), abs=1e-12
                )
    assert n_sliding[1] > 500 and n_sliding[0] > 100
    assert max(use3) > max(LINK_MU[:2])  # outside the pyramid of finger 1's coefficients


def test_work_energy_with_sliding_equals_per_link_dissipation(plan_pl):
    r = plan_pl
    stop = int(np.searchsorted(r.t, r.events[0].time)) - 1  # before the first-link touch
    seg1 = np.nonzero(r.segment == 1)[0]
    assert stop > seg1[0] + 100
    work = _per_segment_integral(r, np.einsum("ij,ij->i", r.tau, r.theta_dot), stop)
    dE = _energy(TASK_PL, r, stop - 1) - _energy(TASK_PL, r, 0)
    sliding = np.array([[m[k] == "S" for k in range(4)] for m in r.modes])
    power = np.array(LINK_MU) * r.f_n * np.abs(r.slip_velocity) * sliding
    diss = _per_segment_integral(r, np.sum(power, axis=1), stop)
    assert diss > 0.01 * abs(work)
    assert work - dE == pytest.approx(diss, rel=0.01)
    wrong = _per_segment_integral(
        r, np.sum(TASK_PL.mu * r.f_n * np.abs(r.slip_velocity) * sliding, axis=1), stop
    )
    assert work - dE != pytest.approx(wrong, rel=0.01)


def test_friction_pyramid_rows_use_each_links_mu(grasp_pl):
    """``B_mu`` (eq. 7, 4-5) of ``SR-R``: rows ``f_NS0, f_N1, f_N3, f_T1, f_T3``; a tangential force
    of 0.3 per unit normal force is inside link 3's pyramid (0.45), outside link 1's (0.12)."""
    mm = wg.mode_matrices(TASK_PL, TASK_PL.q_start, grasp_pl.theta, "SR-R", slip=[1, 0, 0, 0])
    B = mm.B_mu
    assert np.all(B @ np.array([1.0, 1.0, 1.0, 0.0, 0.3]) >= 0)  # f_T3 = 0.3 f_N3
    assert np.any(B @ np.array([1.0, 1.0, 1.0, 0.3, 0.0]) < 0)  # f_T1 = 0.3 f_N1
    assert np.all(B @ np.array([1.0, 1.0, 1.0, -0.12, -0.45]) >= 0)  # both on the edge
    # the sliding column of link 0: G_N + U_TS G_T with U_TS = -mu_0 sign(v_T) (eq. 9-11)
    np.testing.assert_array_equal(mm.G_Amu[:, 0], mm.G_N[0] - 0.15 * mm.G_T[0])


def test_pyramid_decides_feasibility_at_the_switch(grasp_pl, plan_pl):
    """Eq. 32 at the switch to ``-S-R`` (the env's pre-check): feasible with the padded link 3,
    refused with the pyramid (link 3) when only link 3's coefficient is the smooth one."""
    i = int(np.nonzero(plan_pl.segment == 1)[0][0])
    state = (plan_pl.q[i], plan_pl.theta[i], plan_pl.q_dot[i], plan_pl.theta_dot[i])
    ok = wg.check_feasibility(TASK_PL, *state[:2], "-S-R", *state[2:], forces=True)
    assert ok.feasible, ok.condition
    swapped = TASK_PL.replace(link_mu=(0.15, 0.12, 0.25, 0.12))
    bad = wg.check_feasibility(swapped, *state[:2], "-S-R", *state[2:], forces=True)
    assert bad.code == int(wg.FailureCode.OUTSIDE_FRICTION_PYRAMID), bad.condition


@pytest.mark.parametrize(
    "kw, feasible",
    [
        ({"mu": 0.2}, False),
        ({"mu": 0.4}, False),
        ({"mu": 0.6}, False),
        ({"link_mu": (0.2, 0.6, 0.2, 0.6)}, False),  # both distal links padded alike
        ({"link_mu": (0.2, 0.2, 0.2, 0.3)}, True),  # the rolling partner padded
        ({"link_mu": (0.2, 0.1, 0.2, 0.2)}, True),  # the sliding link smooth
    ],
)
def test_paper_s1r2_needs_unequal_link_friction(grasp, kw, feasible):
    """docs/modeling.md §4: from the paper's grasp, ``-R-R`` to 1 s then ``-S-R`` fails at the
    switch with link 3 outside its pyramid for any one mu, and works with unequal ones."""
    r = wg.evaluate_plan(wg.DEFAULT_TASK.replace(**kw), *PLAN_PL, theta0=grasp.theta)
    assert r.feasible == feasible, r.failure
    if not feasible:
        assert r.failure.code == wg.FailureCode.OUTSIDE_FRICTION_PYRAMID and r.failure.link == 3


# ------------------------------------------------------------------- PyBullet and mismatch
def test_scene_sets_each_links_lateral_friction():
    with GraspScene(TASK_PL) as s:
        for k in range(4):
            assert s.client.getDynamicsInfo(s.hand_id, k)[1] == LINK_MU[k]
        assert s.client.getDynamicsInfo(s.object_id, 2)[1] == 1.0


def test_model_and_pybullet_agree_on_a_per_link_task():
    """The per-link plan in PyBullet: within 5 mm / 1 deg of the plan, cost within 15 %. The
    plan needs link 3's padded pyramid: a scene with one mu for every link drifts at once."""
    env = gym.make("WholeArmGrasp-v0").unwrapped
    env.reset(seed=0, options={"task": TASK_PL})
    planned = executed = 0.0
    for m, u in (("-R-R", 0.5), ("-S-R", 1.0)):
        _, _, term, _, info = env.step((mode_index(m), np.array([u], dtype=np.float32)))
        planned += info["planned_cost"]
        executed += info["cost"]
    env.close()
    assert term and info["is_success"], info["failure"]
    assert info["pose_error_mm"] < 5.0 and info["pose_error_deg"] < 1.0
    assert abs(executed - planned) <= 0.15 * planned


def test_mismatch_scales_every_links_mu():
    draw = PlantDraw(1.0, 1.0, 1.2, 0.0, (0.0,) * 4, 0.0, 0.0, 0)
    plant = draw.plant_task(TASK_PL)
    assert plant.mu == pytest.approx(0.36)
    np.testing.assert_allclose(plant.link_mu, np.array(LINK_MU) * 1.2)
    assert draw.plant_task(wg.DEFAULT_TASK).link_mu is None


# ------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "value, match",
    [
        ((0.2, 0.3), r"link_mu must be a sequence of 4 numbers, got \(0.2, 0.3\) .*\[0, 2\]"),
        ((0.2,) * 5, r"link_mu must be a sequence of 4 numbers"),
        ("0.2", r"link_mu must be a sequence of 4 numbers, got '0.2'"),
        ((0.2, 0.3, 2.5, 0.2), r"link_mu = \(0.2, 0.3, 2.5, 0.2\): 2.5 is outside .* \[0, 2\]"),
        ((0.2, -0.1, 0.2, 0.2), r"link_mu = .*: -0.1 is outside the admissible range \[0, 2\]"),
        ((0.2, float("nan"), 0.2, 0.2), r"link_mu must be finite"),
    ],
)
def test_validation(value, match):
    with pytest.raises(ValueError, match=match) as exc:
        wg.DEFAULT_TASK.replace(link_mu=value)
    assert "\n" not in str(exc.value)


def test_link_mu_from_a_task_file(tmp_path):
    spec = tmp_path / "task.yaml"
    spec.write_text("mu: 0.3\nlink_mu: [0.15, 0.12, 0.25, 0.45]\n")
    task = load_task(str(spec))
    assert task == TASK_PL and task.link_mu == LINK_MU and hash(task) == hash(TASK_PL)


# ------------------------------------------------------------------- the lever's experiment
def test_link_friction_quick_run_writes_its_files(tmp_path, capsys):
    from experiments import link_friction as lf

    out = tmp_path / "lf"
    assert lf.main(["--quick", "--out", str(out), "--no-progress"]) == 0
    assert "# Per-link friction as a lever" in capsys.readouterr().out
    for name in ("table.md", "summary.json", "records.jsonl"):
        assert (out / name).stat().st_size > 0, name
    s = json.loads((out / "summary.json").read_text())
    assert s["quick"] and s["n_draws"] == 1 and s["machine"]["cpus"] >= 1 and s["wall_time"] > 0
    assert len(s["config_sha256"]) == 64 and len(s["records_sha256"]) == 64
    (rec,) = [json.loads(line) for line in (out / "records.jsonl").read_text().splitlines()]
    assert rec["study_least"] == "rolling_1"  # the quick draw: solved, so the control runs
    res = rec["frictions"]["padded distal"]
    assert res["link_mu"] == [rec["mu"], 0.6, rec["mu"], 0.6]
    assert res["solved_by"] == "modes_grasps" and res["levers"]["modes_grasps"]["plan"]
    assert rec["controls"]["uniform 0.6"]["link_mu"] == [0.6] * 4
    assert s["frictions"][0]["solved"] == 1 and s["controls"][0]["runs"] == 1
    table = (out / "table.md").read_text()
    assert s["machine"]["commit"] in table and s["config_sha256"][:12] in table


def test_link_friction_config_selects_the_studys_hard_draws():
    from experiments import link_friction as lf
    from experiments.reachable_set import least_capability, read_records
    from wag_gym.evaluation.config import load_config

    cfg = lf._check_config(load_config(lf.LINK_FRICTION_CONFIG, lf.CONFIG_KEYS))
    study = read_records(lf.REPO / cfg["records"])
    least = [least_capability(r) or lf.UNSOLVED for r in study]
    chosen = [x for x in least if x in cfg["select"]]
    assert len(study) == 200 and least.count(lf.UNSOLVED) == 98 and len(chosen) == 111
    task = lf.link_task(wg.DEFAULT_TASK, "draw", 0.6)
    assert task.link_mu == (0.2, 0.6, 0.2, 0.6)


@pytest.mark.parametrize(
    "old, new, words",
    [
        ("levers: [modes_grasps]", "levers: [event_decisions]", "extends 'modes_grasps'"),
        ("distal: 0.6}", "distal: 2.5}", "coefficients in [0, 2]"),
        ("max_draws: 0", "max_draws: -1", "max_draws must be"),
    ],
)
def test_link_friction_bad_config_gives_one_line_error(tmp_path, capsys, old, new, words):
    from experiments import link_friction as lf

    path = tmp_path / "bad.yaml"
    text = lf.LINK_FRICTION_CONFIG.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    assert lf.main(["--config", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and words in err and len(err.splitlines()) == 1
