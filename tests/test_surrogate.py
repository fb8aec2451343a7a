"""The surrogate: pulses in a few numbers, the interpolant, the adaptive design (on an
analytic pulse family, no FE), and a study with --surrogate against FE."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from hailfem.cli import main
from hailfem.errors import UsageError
from hailfem.surrogate import (
    Box,
    OutsideTraining,
    Pulse,
    SurrogateOptions,
    features_of,
    fit,
    pulse_of,
    rebuild,
    train,
)

RHO = 900.0


def analytic_pulse(g1, g2, tilt, v) -> Pulse:
    """A smooth pulse family with the physics' scaling: F ~ rho v^2 g1^2 f(shape)."""
    f = RHO * v**2 * g1**2 * (0.8 + 0.3 * (g2 / g1) - 0.1 * np.cos(tilt))
    tau = np.linspace(0, 1, 24)
    shape = np.sin(np.pi * tau) ** 2
    impulse = RHO * np.pi / 6 * g1**3 * v
    duration = impulse / (f * np.trapezoid(shape, tau))  # consistent: F_p x area x T = I
    return Pulse(f, 0.5 * duration, duration, impulse, shape)


def test_pulse_round_trip_keeps_peak_and_impulse():
    p = analytic_pulse(0.02, 0.005, 0.3, 40.0)
    force, filt = rebuild(p, 1e-6)
    q = pulse_of(force, filt, 1e-6)
    assert np.sum(force) * 1e-6 == pytest.approx(p.impulse_Ns, rel=1e-12)
    assert q.peak_N == pytest.approx(p.peak_N, rel=0.02)
    assert q.duration_s == pytest.approx(p.duration_s, rel=0.05)


def candidates(n=400, seed=0):
    rng = np.random.default_rng(seed)
    g1 = rng.uniform(0.006, 0.03, n)
    g2 = rng.uniform(0, 0.5, n) * g1
    tilt = rng.uniform(0, np.pi / 2, n)
    v = rng.uniform(15.0, 40.0, n)
    return g1, g2, tilt, v


def test_adaptive_design_reaches_its_tolerance_on_an_analytic_family():
    g1, g2, tilt, v = candidates()
    x = features_of(g1, g2, tilt, v)
    box = Box.around(x)
    pulses = [analytic_pulse(*a) for a in zip(g1, g2, tilt, v, strict=True)]
    ran: list[int] = []

    def fit_from(idx):
        return fit(box, x[idx], [pulses[i] for i in idx], RHO)

    opts = SurrogateOptions(tolerance=0.01, initial=12, budget=80, batch=6)
    sur, idx, log = train(box, x, ran.extend, fit_from, opts)
    assert log.rounds[-1]["loo_rms_peak_error"] <= 0.01
    assert len(idx) < 80 and len(set(idx)) == len(idx) == len(ran)
    # and the held-out error is honest: stones it never saw are as good
    rest = np.setdiff1d(np.arange(len(g1)), idx)
    pred = sur.pulses(g1[rest], g2[rest], tilt[rest], v[rest])
    err = np.array([p.peak_N / pulses[i].peak_N - 1 for p, i in zip(pred, rest, strict=True)])
    assert np.sqrt(np.mean(err**2)) <= 2 * 0.01


@pytest.mark.parametrize("method", ["rbf", "gp"])
def test_both_interpolants_predict_and_leave_one_out(method):
    """Both methods the benchmark compares fit, predict and give their held-out error (the GP
    once returned a 1-D array for the single leave-one-out target)."""
    if method == "gp":
        pytest.importorskip("sklearn")
    g1, g2, tilt, v = candidates(40)
    x = features_of(g1, g2, tilt, v)
    pulses = [analytic_pulse(*a) for a in zip(g1, g2, tilt, v, strict=True)]
    sur = fit(Box.around(x), x, pulses, RHO, method=method)
    err = sur.loo_peak_errors()
    assert err.shape == (40,) and np.sqrt(np.mean(err**2)) < 0.05  # a smooth analytic family
    (p,) = sur.pulses(g1[:1], g2[:1], tilt[:1], v[:1])
    assert p.peak_N == pytest.approx(pulses[0].peak_N, rel=1e-2)


def test_a_surrogate_refuses_to_extrapolate():
    g1, g2, tilt, v = candidates(60)
    x = features_of(g1, g2, tilt, v)
    sur = fit(
        Box.around(x), x, [analytic_pulse(*a) for a in zip(g1, g2, tilt, v, strict=True)], RHO
    )
    with pytest.raises(OutsideTraining, match="outside the surrogate's training box"):
        sur.pulses([0.05], [0.0], [0.0], [30.0])


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"tolerance": 0.0}, "tolerance"),
        ({"initial": 30, "budget": 20}, "budget"),
        ({"method": "nn"}, "method"),
    ],
)
def test_bad_surrogate_options(kw, match):
    with pytest.raises(UsageError, match=match):
        SurrogateOptions(**kw)


def run_cli(argv):
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


@pytest.mark.parametrize(
    "extra, word",
    [
        (["--surrogate-tol", "0"], "--surrogate-tol"),
        (["--surrogate-initial", "30", "--surrogate-budget", "20"], "budget"),
    ],
)
def test_bad_surrogate_input_one_line_exit_2(extra, word, tmp_path, capsys):
    code = run_cli(["study", "--surrogate", "--out", str(tmp_path / "s"), *extra])
    err = capsys.readouterr().err
    assert code == 2 and word in err and len(err.strip().splitlines()) == 1


def test_study_with_surrogate_then_show_and_check(tmp_path, monkeypatch, capsys):
    """Tiny storm at k = 5: counts add up, predicted stones are marked, the surrogate is
    cached, and FE on held-out stones of fresh fields agrees within its own held-out error
    (3x the leave-one-out RMS: a real check on a fit it never saw)."""
    monkeypatch.setenv("HAILFEM_CACHE", str(tmp_path / "cache"))
    common = ["-k", "5", "--executor", "serial", "--no-progress"]
    out = tmp_path / "s"
    argv = [
        "study",
        "--fields",
        "12",
        "--surrogate",
        "--surrogate-initial",
        "10",
        "--surrogate-budget",
        "24",
        "--surrogate-tol",
        "0.05",
        "--out",
        str(out),
        "--v0",
        "40",
        *common,
    ]
    assert main(argv) == 0
    d = json.loads((out / "study.json").read_text())
    c = d["stone_counts"]
    assert c["fe"] + c["predicted"] == c["distinct"] and c["predicted"] > 0
    held = d["surrogate"]["held_out_rms_peak_error"]
    # the results store marks each stone: distinct keys per source are the FE and predicted counts
    with open(out / "stones.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    keys = {
        src: {r["cache_key"] for r in rows if r["source"] == src} for src in ("fe", "surrogate")
    }
    assert len(rows) == c["stones"] and {r["source"] for r in rows} == {"fe", "surrogate"}
    assert (len(keys["fe"]), len(keys["surrogate"])) == (c["fe"], c["predicted"])
    assert all(int(r["n_elements"]) == 0 for r in rows if r["source"] == "surrogate")
    assert all(r["peak_force_raw_kN"] == "nan" for r in rows if r["source"] == "surrogate")
    # FE where the design load lives: no predicted stone, raised by the surrogate's largest
    # held-out error, reaches the tail level; the largest peaks of the study are FE peaks
    tail = d["surrogate"]["tail"]
    assert tail["run_by_fe"] >= 1 and not tail["capped_by_budget"]
    peak = f"peak_force_{d['signal']}_kN"
    predicted = [float(r[peak]) for r in rows if r["source"] == "surrogate"]
    assert max(predicted) * (1 + tail["error_bound"]) < tail["level_kN"]
    assert max(rows, key=lambda r: float(r[peak]))["source"] == "fe"
    assert tail["thresholds_on_fe_alone_kN"] == [
        f for f in (1.0, 2.0, 3.0, 4.0) if f > tail["highest_predicted_upper_bound_kN"]
    ]
    capsys.readouterr()
    assert main(["surrogate", "show", *common]) == 0
    assert "held-out (leave-one-out)" in capsys.readouterr().out
    chk = tmp_path / "chk"
    assert (
        main(
            [
                "surrogate",
                "check",
                "--seed",
                "7",
                "--fields",
                "6",
                "--stones",
                "6",
                "--v0",
                "40",
                "--out",
                str(chk),
                *common,
            ]
        )
        == 0
    )
    r = json.loads((chk / "surrogate_check.json").read_text())
    assert r["held_out_stones"] >= 3
    assert r["rms_peak_error"] <= max(3 * held, 0.05)
    # the floor: every held-out stone (at most 10) ran again on another mesh of it (another
    # mesh for certain: its fingerprint differs), and the scatter is what the pairs say
    n = r["fe_mesh_scatter_stones"]
    assert n == len(r["remeshed_of"]) and 0 < n <= min(r["held_out_stones"], 10)
    a = np.array(r["fe_peak_kN"])[r["remeshed_of"]]
    b = np.array(r["remeshed_peak_kN"])
    assert np.all(a != b)  # another mesh, another peak
    assert np.all(np.abs(a - b) < 0.5 * (a + b))  # the same stone: not another stone's peak
    pairs = np.abs(a - b) / (np.sqrt(2) * (a + b) / 2)
    assert r["fe_mesh_scatter"] == pytest.approx(np.sqrt(np.mean(pairs**2)), rel=1e-12)
    beyond = r["rms_peak_error_beyond_mesh_scatter"]
    assert beyond**2 == pytest.approx(max(r["rms_peak_error"] ** 2 - r["fe_mesh_scatter"] ** 2, 0))
    assert "FE scatter over meshes of the same stone" in capsys.readouterr().out
    # the tail held out: the stones of the same fields with the largest predicted peaks
    top = tmp_path / "top"
    argv = ["surrogate", "check", "--seed", "7", "--fields", "6", "--stones", "3"]
    assert (
        main([*argv, "--largest", "--remesh", "0", "--v0", "40", "--out", str(top), *common]) == 0
    )
    t = json.loads((top / "surrogate_check.json").read_text())
    assert t["selection"] == "largest predicted peaks" and "fe_mesh_scatter" not in t
    assert t["candidates_inside_the_box"] == r["candidates_inside_the_box"]
    # the same prediction of the same stone, matched by key: none of the random draw that
    # the largest left out is predicted above them
    top_keys = set(t["held_out_keys"])
    pairs = zip(r["held_out_keys"], r["predicted_peak_kN"], strict=True)
    rest = [p for k, p in pairs if k not in top_keys]
    assert all(p <= min(t["predicted_peak_kN"]) * (1 + 1e-9) for p in rest)


def test_surrogate_refuses_slow_sliding_stones_in_one_line(tmp_path, monkeypatch, capsys):
    """A real storm's grazing stones (v_n down to mm/s, 17 m/s along the panel) are beyond FE
    training (their runs last 3 g1 / v_n): refused before any FE, naming value and range."""
    monkeypatch.setenv("HAILFEM_CACHE", str(tmp_path / "cache"))
    argv = ["study", "--fields", "5", "--surrogate", "--fall-speed", "heymsfield2020"]
    argv += ["--wind", "15", "--panel-tilt", "30", "-k", "5", "--executor", "serial"]
    code = run_cli([*argv, "--no-progress", "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "normal speed = " in err and "out of the surrogate's range" in err
    assert not (tmp_path / "cache").exists() or not any((tmp_path / "cache").rglob("*.npz"))


def test_a_surrogate_without_friction_is_the_four_coordinate_one():
    """Stones without friction have both tangential coordinates at 0: inactive, and the
    predictions are those of the four-coordinate model (thin-plate RBF on the unit box, as
    before the tangential coordinates) to the bit; a table of four columns loads as the same."""
    from scipy.interpolate import RBFInterpolator

    from hailfem.surrogate import Surrogate

    g1, g2, tilt, v = candidates(50, seed=4)
    x = features_of(g1, g2, tilt, v)
    pulses = [analytic_pulse(*a) for a in zip(g1, g2, tilt, v, strict=True)]
    box = Box.around(x)
    sur = fit(box, x, pulses, RHO)
    assert x.shape == (50, 6) and box.active.tolist() == [True] * 4 + [False] * 2
    assert not sur.tangential and sur.loo_tangential_errors() is None
    q = features_of(*candidates(30, seed=5))
    q = q[~box.outside(q)]
    lo, hi = np.asarray(box.low)[:4], np.asarray(box.high)[:4]
    old = RBFInterpolator(
        (x[:, :4] - lo) / (hi - lo), sur.y, kernel="thin_plate_spline", degree=1, smoothing=1e-3
    )
    assert np.array_equal(sur.predict(q), old((q[:, :4] - lo) / (hi - lo)))
    a = sur.to_arrays()
    assert "yt" not in a
    four = {**a, "low": a["low"][:4], "high": a["high"][:4], "x": a["x"][:, :4]}
    assert np.array_equal(Surrogate.from_arrays(four).predict(q), sur.predict(q))
    assert all(p.tangential_Ns == (0.0, 0.0) for p in sur.pulses(*candidates(3, seed=4)))


MU = 0.1


def sliding_pulse(g1, g2, tilt, vn, vt, angle) -> Pulse:
    """The analytic family with a friction impulse: ratio to mu I rising to 1 with the
    obliquity (gross sliding), turned off the velocity by a few degrees for a leaning stone."""
    p = analytic_pulse(g1, g2, tilt, vn)
    ratio = np.tanh(3.0 * vt / vn)
    turn = 0.08 * (g2 / g1) * np.sin(tilt) * np.sin(angle)
    ev, ep = np.array([np.sin(angle), -np.cos(angle)]), np.array([np.cos(angle), np.sin(angle)])
    jt = MU * p.impulse_Ns * ratio * (np.cos(turn) * ev + np.sin(turn) * ep)
    return Pulse(p.peak_N, p.time_to_peak_s, p.duration_s, p.impulse_Ns, p.shape, tuple(jt))


def sliding_candidates(n, seed):
    g1, g2, tilt, vn = candidates(n, seed)
    rng = np.random.default_rng(seed + 100)
    return g1, g2, tilt, vn, vn * rng.uniform(0.2, 3.0, n), rng.uniform(0.0, np.pi, n)


def test_friction_impulse_is_learnt_held_out_and_bounded_by_coulomb():
    """Six coordinates: the friction impulse of stones the fit never saw within 5 % RMS; no
    predicted friction impulse exceeds mu times the predicted normal impulse (the ratio is
    cut at Coulomb's bound, here reached by the fit's overshoot near ratio 1); the rebuilt
    friction force carries exactly that impulse."""
    from hailfem.surrogate import rebuild_tangential

    c = sliding_candidates(120, seed=1)
    x = features_of(*c)
    box = Box.around(x)
    assert box.active.all()
    pulses = [sliding_pulse(*a) for a in zip(*c, strict=True)]
    sur = fit(box, x, pulses, RHO, friction=MU)
    assert sur.tangential
    loo = sur.loo_tangential_errors()
    assert loo.shape == (120,) and np.sqrt(np.mean(loo**2)) < 0.05
    h = sliding_candidates(200, seed=2)
    inside = ~box.outside(features_of(*h))
    h = [a[inside] for a in h]
    pred = sur.pulses(*h)
    fe = [sliding_pulse(*a) for a in zip(*h, strict=True)]
    err = [
        np.linalg.norm(np.subtract(p.tangential_Ns, q.tangential_Ns)) / np.hypot(*q.tangential_Ns)
        for p, q in zip(pred, fe, strict=True)
    ]
    assert len(err) > 50 and np.sqrt(np.mean(np.square(err))) < 0.05
    ratio = [np.hypot(*p.tangential_Ns) / (MU * p.impulse_Ns) for p in pred]
    assert max(ratio) <= 1.0 + 1e-12
    force, _ = rebuild(pred[0], 1e-6)
    ft = rebuild_tangential(pred[0], force, 1e-6)
    assert ft.shape == (len(force), 2)
    assert np.allclose(ft.sum(axis=0) * 1e-6, pred[0].tangential_Ns, rtol=1e-12, atol=0)


def test_next_batch_is_the_broadcast_rule_in_linear_memory():
    """Deterministic: the candidates picked with the nearest training stone kept up to date
    one stone at a time are those of the (N, n, d) broadcast, ties included."""
    from hailfem.surrogate import next_batch

    g1, g2, tilt, v = candidates(600, seed=3)
    x = features_of(g1, g2, tilt, v)
    x = np.vstack([x, x[:40]])  # equal candidates: ties
    idx = list(range(0, 600, 23))
    sur = fit(
        Box.around(x),
        x[idx],
        [analytic_pulse(g1[i], g2[i], tilt[i], v[i]) for i in idx],
        RHO,
    )
    errors = sur.loo_peak_errors()
    trained = np.zeros(len(x), dtype=bool)
    trained[idx] = True

    def broadcast(batch):
        u, ut, e = sur.box.unit(x), sur.box.unit(sur.x), errors
        free, chosen = ~trained.copy(), []
        for _ in range(batch):
            d = np.linalg.norm(u[:, None, :] - ut[None, :, :], axis=2)
            near = np.argmin(d, axis=1)
            score = np.where(free, np.abs(e[near]) * d[np.arange(len(u)), near], -np.inf)
            i = int(np.argmax(score))
            if not np.isfinite(score[i]) or score[i] <= 0:
                break
            chosen.append(i)
            free[i] = False
            ut, e = np.vstack([ut, u[i]]), np.append(e, 0.0)
        return chosen

    for batch in (1, 8, 30):
        assert next_batch(sur, errors, x, trained, batch) == broadcast(batch)


def test_fe_oblique_stones_held_out_friction_impulse_within_5_percent():
    """Eight FE stones sliding with friction 0.1 (20 mm, 20 m/s normal, 60-100 m/s along the
    target: gross sliding, as in a real storm's v_t / v_n >= 3) train the surrogate; two
    stones it never saw get their FE friction impulse within 5 % (vector error), their peak
    within 10 %; FE and predicted friction impulses respect Coulomb's |J_t| <= mu I_n."""
    from scipy.stats import qmc

    from hailfem.fem.settings import SolverSettings
    from hailfem.run.record import record_from_result
    from hailfem.stone.simulate import simulate_stone
    from hailfem.stone.spec import MeshOptions, StoneModel, StoneSpec

    model = StoneModel(
        mesh=MeshOptions(size_factor=5), settings=SolverSettings().with_options(friction=MU)
    )
    u = qmc.Sobol(4, scramble=True, seed=3).random_base2(3)  # 8 training points
    u = np.vstack([u, [[0.45, 0.55, 0.5, 0.35], [0.6, 0.4, 0.45, 0.7]]])  # 2 held out
    g1 = 0.02
    specs = [
        StoneSpec(
            g1,
            g1 * (0.1 + 0.3 * a),
            np.radians(20 + 50 * b),
            20.0,
            60.0 + 40.0 * c,
            model,
            np.pi * d,
        )
        for a, b, c, d in u
    ]
    recs = [record_from_result(s.key(), simulate_stone(s)) for s in specs]
    pulses = [pulse_of(r.force, r.filtered, r.interval, r.tangential) for r in recs]
    for p in pulses:  # Coulomb in the FE histories (bin means of mu F_n)
        assert 0.9 * MU * p.impulse_Ns < np.hypot(*p.tangential_Ns) <= MU * p.impulse_Ns * 1.001
    params = np.array(
        [(s.g1, s.g2, s.tilt, s.speed, s.tangential_speed, s.tangential_angle) for s in specs]
    )
    x = features_of(*params.T)
    box = Box.around(x[:8])
    assert box.active.tolist() == [False, True, True, False, True, True]
    sur = fit(box, x[:8], pulses[:8], specs[0].material.density, friction=MU)
    pred = sur.pulses(*params[8:].T)
    for p, q in zip(pred, pulses[8:], strict=True):
        err = np.linalg.norm(np.subtract(p.tangential_Ns, q.tangential_Ns)) / np.hypot(
            *q.tangential_Ns
        )
        assert err < 0.05
        assert p.peak_N == pytest.approx(q.peak_N, rel=0.10)
        assert np.hypot(*p.tangential_Ns) <= MU * p.impulse_Ns * (1 + 1e-12)
