"""Every function of the Python API against the CLI's `--json` for the same inputs:
the numbers must be identical (the same code and the same serialiser), not merely close."""

import threading
import time

import numpy as np
import pytest

import pumpgrind as pg

MATLAB_NUM, MATLAB_DEN = [1, 5, 5], [1, 1.65, 5, 6.5, 2]  # MATLAB's stepinfo example


def test_params_match_the_cli(cli):
    doc = cli("params")["parameters"]
    p = pg.params()
    assert set(p) == set(doc)
    for k, e in doc.items():
        if p[k] is not None:  # derived ones are null in the Python mapping
            assert p[k] == e["value"], k
        assert p.entries[k]["unit"] == e["unit"], k


def test_params_overrides_and_file_reach_the_plant(cli, tmp_path):
    f = tmp_path / "mass.json"
    f.write_text('{"load_mass_kg": 10}')
    want = cli("tf", "--bore", "80", "--stroke", "100", "--params", str(f))
    by_file = pg.plant(80, 100, params=pg.params(file=str(f)))
    by_dict = pg.plant(80, 100, params=pg.params({"load_mass_kg": 10}))
    for p in (by_file, by_dict):
        assert p.coefficients == want["coefficients"]
        assert p.position.den.tolist() == want["position"]["den"]
    assert pg.params({"load_mass_kg": 10})["load_mass_kg"] == 10
    assert pg.params({"load_mass_kg": 10}).entries["load_mass_kg"]["origin"] == "overrides"


def _poles(v):
    return [complex(z["re"], z["im"]) if isinstance(z, dict) else complex(*z) for z in v]


@pytest.mark.parametrize(
    "args,kw",
    [
        (["--bore", "80", "--stroke", "100"], dict(bore_mm=80, stroke_mm=100)),
        (["--bore", "40", "--rod", "16", "--stroke", "50"], dict(bore_mm=40, stroke_mm=50, rod_mm=16)),
        (["--bore", "32", "--stroke", "200", "--variant", "corrected"], dict(bore_mm=32, stroke_mm=200, variant="corrected")),
    ],
)
def test_plant_matches_tf_json(cli, args, kw):
    want = cli("tf", *args)
    p = pg.plant(**kw)
    assert (p.bore_mm, p.rod_mm, p.stroke_mm) == tuple(
        want["cylinder"][k] for k in ("bore_mm", "rod_mm", "stroke_mm")
    )
    assert p.coefficients == want["coefficients"]
    for name in ("position", "load", "force"):
        tf = getattr(p, name)
        assert tf.num.tolist() == want[name]["num"], name
        assert tf.den.tolist() == want[name]["den"], name
        assert tf.poles().tolist() == _poles(want[name]["poles"]), name
    assert p.contact_force.den.tolist() == want["contact"]["force"]["den"]
    assert p.contact_sensed.num.tolist() == want["contact"]["sensed"]["num"]
    assert p.poles().tolist() == _poles(want["position"]["poles"])


def test_plant_arrays_are_float64_and_poles_complex128():
    p = pg.plant(80, 100)
    for tf in (p.position, p.load, p.force, p.contact_force, p.contact_sensed):
        assert tf.num.dtype == np.float64 and tf.num.ndim == 1
        assert tf.den.dtype == np.float64 and tf.den.ndim == 1
        assert tf.poles().dtype == np.complex128
        assert tf.poles().shape == (tf.den.size - 1,)
    assert p.position.den.shape == (4,)  # third order: M·V1·V2 s³ + … + a1·s (Eq. 24)


# Every key of one case of `hurwitz --json` (docs/json.md): the Python dict has them all.
HURWITZ_KEYS = {
    "label", "characteristic", "normalized", "scaling", "hurwitz_matrix", "minors",
    "relative_minors", "stable", "marginal", "verdict", "reason", "rhp_roots", "imag_roots",
    "count_method", "root_check", "routh", "routh_special", "routh_scaled", "routh_overflow",
    "steady_state",
}
CYLINDER_KEYS = {"bore_mm", "rod_mm", "stroke_mm", "loop", "variant", "f_min", "k_crit", "w_crit"}


@pytest.mark.parametrize(
    "poly", ["1 2 3", "1 2 3 4", "1 2 8 12 20 16 16", "1,2,2,4,11,10", "1 0 1", "1 1 -2", "1 -1 2"]
)
def test_hurwitz_poly_is_the_clis_json(cli, poly):
    want = cli("hurwitz", "--poly", poly)
    coeffs = [float(x) for x in poly.replace(",", " ").split()]
    got = pg.hurwitz(coeffs)
    assert set(got) == HURWITZ_KEYS
    assert got == want
    assert got["steady_state"] is None and got["root_check"] is not None
    rows = pg.routh(np.array(coeffs))
    assert rows.dtype == np.float64 and rows.shape[0] == len(coeffs)
    assert [r[: len(w)].tolist() for r, w in zip(rows, want["routh"])] == want["routh"]


@pytest.mark.parametrize(
    "num,den,amplitude", [("4", "1 2 0", 1.0), ("1 5", "1 2 3 0 0", 2.0), ("1", "1 0 0 0", -0.5)]
)
def test_hurwitz_of_a_loop_is_the_clis_json(cli, num, den, amplitude):
    want = cli("hurwitz", "--num", num, "--den", den, "--amplitude", str(amplitude))
    n = [float(x) for x in num.split()]
    d = [float(x) for x in den.split()]
    for got in (
        pg.hurwitz(n, d, amplitude=amplitude),
        pg.hurwitz(pg.TransferFunction(n, d), amplitude=amplitude),
    ):
        assert set(got) == HURWITZ_KEYS
        assert got == want
    assert want["steady_state"]["amplitude"] == amplitude


@pytest.mark.parametrize(
    "args,kw",
    [
        ([], {}),
        (["--loop", "force", "--variant", "corrected"], dict(loop="force", variant="corrected")),
        (["--loop", "force", "--contact", "none"], dict(loop="force", contact="none")),
    ],
)
def test_hurwitz_of_every_cylinder_is_the_clis_json(cli, args, kw):
    want = cli("hurwitz", *args)
    got = pg.hurwitz(**kw)
    assert got == want
    assert len(got["cylinders"]) == 16
    for case in got["cylinders"]:
        assert set(case) == HURWITZ_KEYS | CYLINDER_KEYS


def test_hurwitz_of_a_plant_is_the_clis_json(cli, tmp_path):
    want = cli("hurwitz", "--bore", "80", "--stroke", "100", "--amplitude", "3")
    assert pg.hurwitz(pg.plant(80, 100), amplitude=3) == want
    want = cli("hurwitz", "--bore", "63", "--rod", "20", "--stroke", "150", "--loop", "force")
    assert pg.hurwitz(pg.plant(63, 150, rod_mm=20), loop="force") == want
    f = tmp_path / "p.json"
    f.write_text('{"load_mass_kg": 5, "supply_pressure_mpa": 0.6}')
    want = cli("hurwitz", "--params", str(f), "--bore", "50", "--stroke", "80", "--variant", "corrected")
    p = pg.plant(50, 80, variant="corrected", params=pg.params(file=str(f)))
    assert pg.hurwitz(p) == want
    assert want["cylinders"][0]["variant"] == "corrected"


@pytest.mark.parametrize("band", [0.02, 0.05])
def test_step_info_matches_step_json(cli, band):
    want = cli("step", "--num", "1 5 5", "--den", "1 1.65 5 6.5 2", "--settle-band", str(band))
    assert pg.step_info(MATLAB_NUM, MATLAB_DEN, band=band) == want["cases"][0]["step_info"]


def test_step_info_of_the_matlab_example_is_the_continuous_one():
    # The continuous-time overshoot of MATLAB's stepinfo example is 7.5130 % (MATLAB prints
    # 7.4915 % read off its sample grid); the final value is num(0)/den(0) = 5/2.
    s = pg.step_info(np.array(MATLAB_NUM), np.array(MATLAB_DEN))
    assert abs(s["overshoot"] - 7.5130) < 5e-4
    assert s["steady_state"] == 2.5


def test_step_matches_the_cli_csv(cli_csv):
    header, rows = cli_csv("step", "--num", "1 5 5", "--den", "1 1.65 5 6.5 2")
    t, y = pg.step(MATLAB_NUM, MATLAB_DEN)
    assert header[:2] == ["t", "y"]
    assert t.dtype == np.float64 and y.dtype == np.float64
    assert t.shape == y.shape == (len(rows),)
    assert t.tolist() == [r[0] for r in rows]
    assert y.tolist() == [r[1] for r in rows]


def test_step_on_a_given_grid(cli_csv):
    _, rows = cli_csv("step", "--num", "1", "--den", "1 1", "--t-final", "5s", "--samples", "501")
    t, y = pg.step([1], [1, 1], t=np.linspace(0, 5, 501))
    assert t.shape == (501,) and t[-1] == 5.0
    assert y.tolist() == [r[1] for r in rows]
    # y = 1 − e^(−t), written out.
    assert np.max(np.abs(y - (1 - np.exp(-t)))) < 1e-9


def test_margins_match_bode_json(cli):
    for num, den in [("10", "1 3 3 1"), ("1", "1 2 1"), ("4", "1 2 0")]:
        want = cli("bode", "--num", num, "--den", den)["margins"]
        got = pg.margins([float(x) for x in num.split()], [float(x) for x in den.split()])
        assert got == want, (num, den)
    # 10/(s+1)³: the phase crosses −180° at ω = √3, where |L| = 10/8: GM = 20·log10(0.8).
    m = pg.margins([10], [1, 3, 3, 1])
    assert abs(m["phase_crossover"] - 3 ** 0.5) < 1e-9
    assert abs(m["gain_margin_db"] - 20 * np.log10(0.8)) < 1e-9


def test_closed_loop_is_the_unity_feedback_of_the_pid(cli):
    # P controller 2 on 1/(s+1): 2/(s+3).
    cl = pg.closed_loop([1], [1, 1], pid=(2, 0, 0, 0))
    assert (cl.num / cl.den[0]).tolist() == [2.0] and (cl.den / cl.den[0]).tolist() == [1.0, 3.0]


def test_tune_one_cylinder_matches_tune_json(cli):
    want = cli("tune", "--bore", "80", "--stroke", "100")["results"]
    assert pg.tune(pg.plant(80, 100)) == want
    want = cli("tune", "--bore", "50", "--stroke", "80", "--form", "p")["results"]
    assert pg.tune(pg.plant(50, 80), form="p") == want


def test_tune_paper_matches_tune_paper_json(cli):
    want = cli("tune", "--paper", code=1)["results"]
    assert pg.tune(None, paper=True) == want


def test_tune_all_cylinders_with_progress_matches_tune_json(cli):
    want = cli("tune")["results"]
    seen = []
    got = pg.tune(None, progress=lambda done, total: seen.append((done, total)))
    assert got == want
    assert len(got) == 16
    assert sorted(seen) == [(i, 16) for i in range(1, 17)]


def test_tune_releases_the_gil():
    # While one thread tunes all 16 cylinders, this one keeps running Python code.
    done = threading.Event()
    ticks = 0
    t = threading.Thread(target=lambda: (pg.tune(None), done.set()))
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    assert ticks > 20, ticks


def test_a_progress_callback_that_raises_raises_after_the_work():
    def boom(done, total):
        raise KeyError("stop")

    with pytest.raises(KeyError):
        pg.tune(pg.plant(80, 100), progress=boom)


def test_tune_any_transfer_function():
    p = pg.plant(80, 100)
    want = pg.tune(p)[0]
    got = pg.tune(p.position)
    for k in ("form", "pid", "step_info", "margins", "met", "stop_reason", "evaluations"):
        assert got[k] == want[k], k
    assert pg.tune((p.position.num, p.position.den)) == got


def test_table3_rows_match_tune_and_tune_paper(cli):
    tuned = cli("tune")["results"]
    paper = cli("tune", "--paper", code=1)["results"]
    t = pg.table3()
    assert [r["tuned"] for r in t["rows"]] == [
        {k: v for k, v in r.items() if k != "peak_control"} | {"peak_control": None} for r in tuned
    ]
    assert [{k: v for k, v in r.items() if k != "peak_control"} for r in t["paper"]] == [
        {k: v for k, v in r.items() if k != "peak_control"} for r in paper
    ]


def test_fig19_matches_disturb_json(cli):
    for args, kw in [
        (["--bore", "80", "--stroke", "50"], dict(bore_mm=80, stroke_mm=50)),
        (["--bore", "80", "--stroke", "100", "--contact", "none"], dict(bore_mm=80, stroke_mm=100, contact="none")),
    ]:
        want = cli("disturb", *args)["cases"]
        got = pg.fig19(**kw)["cases"]
        assert len(got) == len(want) == 3
        for g, w in zip(got, want):
            o = g["outcome"]
            assert o["stable"] == w["stable"]
            assert o["average_error_pct"] == w["average_error_pct"]
            assert o["peak_error_pct"] == w["peak_error_pct"]
            assert o["recovery_times"] == w["recovery_times"]
            assert o["settle_from"] == w["averaged_from"]
            assert g["paper_average_error_pct"] == w["paper_average_error_pct"]


def test_compare_is_made_of_the_other_studies():
    c = pg.compare()
    f = pg.fig19(80, 100, contact="none")
    assert [p["ours"] for p in c["fig19"]] == [k["outcome"]["average_error_pct"] for k in f["cases"]]
    for pair in c["position_without_pid"]:
        cl = pg.closed_loop(pg.plant(pair["bore_mm"], 100).position, pid=(1, 0, 0, 0))
        ts = pg.step_info(cl)["settling_time"]
        assert pair["ours"] == pytest.approx(ts, rel=1e-9), pair
    assert {"position_without_pid", "force_without_pid", "fig13", "fig19"} <= set(c)
