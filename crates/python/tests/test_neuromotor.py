"""The installed neuromotor package: dynamics on arrays, fit / predict, the controller and
plants, maps and planning, and its errors."""

import math
from pathlib import Path

import numpy as np
import pytest

import neuromotor as nm

ROOT = Path(__file__).resolve().parents[3]
PANDA = ROOT / "crates" / "robot" / "tests" / "data" / "urdf" / "panda.urdf"


def states(arm, n, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1, 1, (n, arm.dof)) for _ in range(3)]


def test_the_built_in_arms_are_listed_and_an_unknown_one_is_an_error():
    assert "sm2" in nm.models() and "tsuji-ito" in nm.models()
    with pytest.raises(nm.NeuromotorError, match="no built-in model named 'nope'"):
        nm.Arm.builtin("nope")


def test_batched_rnea_equals_one_state_at_a_time_and_the_mass_matrix():
    arm = nm.Arm.builtin("seven-dof")
    q, qd, qdd = states(arm, 200)
    tau = arm.rnea(q, qd, qdd)
    assert tau.shape == (200, 7)
    for r in (0, 57, 199):
        np.testing.assert_array_equal(tau[r], arm.rnea(q[r], qd[r], qdd[r]))
    # τ(q, 0, q̈) − τ(q, 0, 0) = M(q) q̈.
    z = np.zeros_like(q)
    m = arm.mass_matrix(q)
    assert m.shape == (200, 7, 7)
    lhs = arm.rnea(q, z, qdd) - arm.rnea(q, z, z)
    np.testing.assert_allclose(lhs, np.einsum("nij,nj->ni", m, qdd), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(m, np.transpose(m, (0, 2, 1)), atol=1e-12)


def test_aba_inverts_rnea_and_the_regressor_gives_rnea():
    arm = nm.Arm.from_urdf(PANDA)
    q, qd, qdd = states(arm, 50, seed=3)
    tau = arm.rnea(q, qd, qdd)
    np.testing.assert_allclose(arm.aba(q, qd, tau), qdd, rtol=1e-8, atol=1e-8)
    y = arm.regressor(q, qd, qdd)
    pi = np.array(arm.standard_parameters())
    assert y.shape == (50, arm.dof, pi.size)
    np.testing.assert_allclose(y @ pi, tau, rtol=1e-9, atol=1e-9)


def test_the_two_link_arm_matches_its_closed_form():
    # Tsuji & Ito's arm in the horizontal plane: M = [[p1 + 2 p3 c2, p2 + p3 c2], [p2 + p3 c2, p2]].
    arm = nm.Arm.builtin("tsuji-ito")
    q = np.array([[0.3, 0.7], [-1.0, 2.0]])
    m = arm.mass_matrix(q)
    c = np.cos(q[:, 1])
    p2 = m[:, 1, 1]
    p3 = (m[:, 0, 1] - p2) / c
    p1 = m[:, 0, 0] - 2 * p3 * c
    assert np.allclose(p1, p1[0]) and np.allclose(p2, p2[0]) and np.allclose(p3, p3[0])


def test_bad_arrays_are_value_errors_naming_the_argument():
    arm = nm.Arm.builtin("sm2")
    good = np.zeros((4, 3))
    with pytest.raises(ValueError, match=r"qd: expected shape \(N, 3\) or \(3,\), got \[4, 2\]"):
        arm.rnea(good, np.zeros((4, 2)), good)
    bad = good.copy()
    bad[2, 1] = math.nan
    with pytest.raises(ValueError, match="qdd: row 2, column 1 is not finite"):
        arm.rnea(good, good, bad)
    with pytest.raises(ValueError, match="have 4, 4 and 5 rows"):
        arm.rnea(good, good, np.zeros((5, 3)))
    with pytest.raises(nm.NeuromotorError, match="no/such.urdf"):
        nm.Arm.from_urdf("/no/such.urdf")


def test_a_urdf_arm_and_its_tool():
    arm = nm.Arm.from_urdf(PANDA)
    assert arm.dof == len(arm.joint_names) and arm.dof >= 7
    p = arm.tool_position(np.zeros(arm.dof))
    assert p.shape == (3,) and p[2] > 0.5
    assert "<robot" in arm.to_urdf()


def two_link_log(n, seed):
    arm = nm.Arm.builtin("tsuji-ito")
    t = np.arange(n) * 0.01
    rng = np.random.default_rng(seed)
    w, ph = rng.uniform(0.5, 2.0, 2), rng.uniform(0, 6, 2)
    q = np.stack([np.sin(w[j] * t + ph[j]) for j in range(2)], 1)
    qd = np.stack([w[j] * np.cos(w[j] * t + ph[j]) for j in range(2)], 1)
    qdd = np.stack([-w[j] ** 2 * np.sin(w[j] * t + ph[j]) for j in range(2)], 1)
    return arm, q, qd, qdd, arm.rnea(q, qd, qdd)


def test_fit_on_arrays_recovers_the_arm_and_predict_agrees(tmp_path):
    arm, q, qd, qdd, tau = two_link_log(1500, 1)
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(arm.to_urdf())
    model = nm.fit_arrays(q, qd, qdd, tau, tmp_path / "m.json", urdf=urdf, method="rigid-body,linear")
    assert model.dof == 2 and model.outputs == 2
    assert (tmp_path / "m.comparison.csv").exists()
    pred = model.predict(q[:100], qd[:100], qdd[:100])
    np.testing.assert_allclose(pred, tau[:100], rtol=1e-6, atol=1e-6)
    again = nm.Model.load(tmp_path / "m.json")
    np.testing.assert_array_equal(again.predict(q[:5], qd[:5], qdd[:5]), pred[:5])
    with pytest.warns(UserWarning, match="training range"):
        model.predict(q[:3] * 10, qd[:3], qdd[:3])


def test_fit_arrays_is_fit_on_the_same_rows(tmp_path):
    # The same rows as arrays (straight to the library) and as a CSV log (through the
    # command line): the same saved model and the same predictions, to the bit.
    arm, q, qd, qdd, tau = two_link_log(600, 2)
    log = tmp_path / "log.csv"
    header = ",".join(f"{g}{j + 1}" for g in ("q", "qd", "qdd", "tau") for j in range(2))
    np.savetxt(log, np.hstack([q, qd, qdd, tau]), delimiter=",", header=header, comments="", fmt="%.17g")
    a = nm.fit_arrays(q, qd, qdd, tau, tmp_path / "a.json", method="linear,features", seed=3)
    b = nm.fit(log, tmp_path / "b.json", method="linear,features", seed=3)
    assert a.method == b.method
    np.testing.assert_array_equal(a.predict(q[:50], qd[:50], qdd[:50]), b.predict(q[:50], qd[:50], qdd[:50]))
    with pytest.raises(ValueError, match="takes no option 'colums'"):
        nm.fit_arrays(q, qd, qdd, tau, tmp_path / "c.json", colums="x")
    with pytest.raises(nm.NeuromotorError, match="'magic' is not a method"):
        nm.fit_arrays(q, qd, qdd, tau, tmp_path / "c.json", method="magic")


def test_fit_errors_carry_the_clis_messages(tmp_path):
    log = tmp_path / "bad.csv"
    log.write_text("q1,qd1,qdd1,tau1\n0,0,0,1\n0,0,x,1\n")
    with pytest.raises(nm.NeuromotorError, match="bad.csv"):
        nm.fit(log, tmp_path / "m.json")
    with pytest.raises(nm.NeuromotorError, match="required"):
        nm.run(["fit"])
    with pytest.raises(nm.NeuromotorError, match="not a model file|not JSON"):
        (tmp_path / "x.json").write_text("{}")
        nm.Model.load(tmp_path / "x.json")


def test_feedback_error_learning_from_python_lowers_the_tracking_error():
    # The Tsuji-Ito arm at 200 Hz, PID + networks over the arm's regressor features, a
    # sinusoidal reference; learning off against learning on, the last 10 s of 60 s.
    arm = nm.Arm.builtin("tsuji-ito")
    dt = 0.005

    def reference(t):
        a, w = np.array([0.8, 0.6]), np.array([1.3, 1.7])
        return a * np.sin(w * t), a * w * np.cos(w * t), -a * w * w * np.sin(w * t)

    def run(lr, seconds=60.0):
        plant = nm.Plant(arm, q0=[0.0, 0.0])
        fel = nm.Fel(arm, kp=[60, 20], kd=[4, 1.5], ki=[120, 40], torque_limit=[60, 20],
                     features="regressor", learning_rate=lr)
        refs = [reference(t) for t in np.arange(0, 20, dt)]
        fel.calibrate(*[np.array([r[k] for r in refs]) for k in range(3)])
        w0 = fel.weights()
        se, k = 0.0, 0
        for i in range(int(seconds / dt)):
            q_ref, qd_ref, qdd_ref = reference(i * dt)
            tau = fel.control(plant.q, plant.qd, list(q_ref), list(qd_ref), list(qdd_ref), dt)
            plant.step(tau, dt)
            if i * dt > seconds - 10:
                se += float(np.sum((np.array(plant.q) - q_ref) ** 2))
                k += 1
        assert abs(plant.time - seconds) < 1e-6
        return se / k, fel, w0

    still, fel0, w0 = run(0.0)
    assert fel0.weights() == w0 and fel0.updates == 0
    learnt, fel1, _ = run(0.01)
    assert fel1.updates > 10000 and not fel1.diverged
    assert fel1.weights() != w0
    assert any(abs(v) > 1e-3 for v in fel1.network_torque)
    assert learnt < 0.5 * still, (learnt, still)
    fel1.reset_weights()
    assert fel1.weights() == w0
    with pytest.raises(nm.NeuromotorError, match="learning_rate"):
        fel1.learning_rate = -1.0
    with pytest.raises(ValueError, match="features"):
        nm.Fel(arm, kp=[1, 1], kd=[1, 1], features="magic")


def test_the_flexible_plant_steps_from_python():
    plant = nm.Plant(nm.Arm.builtin("sm2"), q0=[0.0, -0.4, 0.9])
    for _ in range(25):
        plant.step([5.0, 0.0, 0.0], 0.04)
    assert abs(plant.time - 1.0) < 1e-9 and plant.q[0] > 0.0
    with pytest.raises(nm.NeuromotorError):
        plant.step([1.0, 2.0], 0.04)


def test_a_map_orders_itself_on_the_unit_square():
    rng = np.random.default_rng(1)
    data = rng.uniform(0, 1, (4000, 2))
    som = nm.Som(10, 10, 2, seed=1)
    before = som.quantization_error(data)
    som.train(data, 20000, gain=(0.5, 0.01), radius=(5, 1))
    assert som.weights.shape == (100, 2)
    assert som.quantization_error(data) < 0.1 * before
    assert som.topographic_error(data) < 0.1
    assert 0 <= som.winner([0.5, 0.5]) < 100
    with pytest.raises(ValueError, match="data"):
        som.train(np.zeros((5, 3)), 10)


def test_the_motion_map_plans_around_an_obstacle():
    mm = nm.MotionMap.train(size=(16, 16), trials=30000, seed=1)
    assert mm.weights.shape == (256, 4)
    p = mm.plan((0.2, 0.3), (0.5, 1.6), obstacles=[("circle", 1.1, 1.0, 0.2)])
    assert p["collision_free"] and p["length"] > 0
    assert p["waypoints"].shape[1] == 2 and len(p["times"]) == p["waypoints"].shape[0]
    with pytest.raises(ValueError, match="obstacles"):
        mm.plan((0.2, 0.3), (0.5, 1.6), obstacles=[("triangle", 1, 2)])
    with pytest.raises(nm.NeuromotorError):
        mm.plan((0.2, 0.3), (5.0, 5.0))


def test_a_sweep_on_a_local_ray_cluster_gathers_the_same_table_as_the_local_run(tmp_path):
    ray = pytest.importorskip("ray")
    text = 'command = "reproduce"\nexperiment = "dynamics"\nseeds = [1, 2, 3]\nout = "{}"\n'
    (tmp_path / "local.toml").write_text(text.format("local"))
    (tmp_path / "ray.toml").write_text(text.format("ray"))
    cells = nm.sweep(tmp_path / "local.toml")
    assert [c["done"] for c in cells] == [True] * 3
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        cells = nm.sweep(tmp_path / "ray.toml", engine="ray")
    finally:
        ray.shutdown()
    assert [c["seed"] for c in cells] == [1, 2, 3] and all(c["done"] for c in cells)
    local = (tmp_path / "local" / "tables" / "checks.csv").read_text()
    remote = (tmp_path / "ray" / "tables" / "checks.csv").read_text()
    assert local == remote and len(local.splitlines()) > 3
    with pytest.raises(ValueError, match="engine"):
        nm.sweep(tmp_path / "local.toml", engine="dask")
    with pytest.raises(nm.NeuromotorError, match="seeds"):
        (tmp_path / "bad.toml").write_text('command = "reproduce"\nexperiment = "dynamics"\nseeds = []\nout = "x"\n')
        nm.sweep_cells(tmp_path / "bad.toml")
