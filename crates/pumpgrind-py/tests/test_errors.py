"""Bad input raises PumpgrindInputError (a ValueError) with the CLI's one-line message for
the same input (the cases of tests/cli.rs), the refused parameter named by its keyword
argument where the CLI names its flag."""

import pytest

import pumpgrind as pg

# The CLI's flag → the Python keyword argument that sets the same parameter.
KEYWORDS = [
    ("--pid TF", "tf"),
    ("--rod MM", "rod_mm=MM"),
    ("--bore", "bore_mm"),
    ("--rod", "rod_mm"),
    ("--stroke", "stroke_mm"),
    ("--settle-band", "band"),
    ("--poly", "poly"),
    ("--amplitude", "amplitude"),
    ("--num", "num"),
    ("--den", "den"),
]


def in_python_words(line: str) -> str:
    for flag, kw in KEYWORDS:
        line = line.replace(flag, kw)
    return line


CASES = [
    (["tf", "--bore", "50", "--rod", "50", "--stroke", "80"], lambda: pg.plant(50, 80, rod_mm=50)),
    (["tf", "--bore", "50", "--rod", "60", "--stroke", "80"], lambda: pg.plant(50, 80, rod_mm=60)),
    (["tf", "--bore", "50", "--stroke", "0"], lambda: pg.plant(50, 0)),
    (["tf", "--bore", "50", "--stroke", "-5"], lambda: pg.plant(50, -5)),
    (["tf", "--bore", "50", "--stroke", "NaN"], lambda: pg.plant(50, float("nan"))),
    (["tf", "--bore", "40", "--stroke", "50"], lambda: pg.plant(40, 50)),
    (["tf", "--bore", "1e308", "--rod", "1", "--stroke", "1"], lambda: pg.plant(1e308, 1, rod_mm=1)),
    (["tf", "--bore", "40", "--rod", "10", "--stroke", "1e300"], lambda: pg.plant(40, 1e300, rod_mm=10)),
    (["tf", "--bore", "80", "--rod", "1e-10", "--stroke", "100"], lambda: pg.plant(80, 100, rod_mm=1e-10)),
    (["hurwitz", "--bore", "0.5", "--rod", "0.2", "--stroke", "10"], lambda: pg.plant(0.5, 10, rod_mm=0.2)),
    (["hurwitz", "--poly", "0 1 2"], lambda: pg.hurwitz([0, 1, 2])),
    (["hurwitz", "--poly", "1 NaN"], lambda: pg.hurwitz([1, float("nan")])),
    (["hurwitz", "--poly", "1 inf"], lambda: pg.hurwitz([1, float("inf")])),
    (["hurwitz", "--num", "1", "--den", "0 1"], lambda: pg.hurwitz([1], [0, 1])),
    (["hurwitz", "--num", "1", "--den", "1 1", "--amplitude", "0"], lambda: pg.hurwitz([1], [1, 1], amplitude=0)),
    (["hurwitz", "--poly", "1 1", "--amplitude", "inf"], lambda: pg.hurwitz([1, 1], amplitude=float("inf"))),
    (["hurwitz", "--amplitude", "NaN"], lambda: pg.hurwitz(amplitude=float("nan"))),
    (["step", "--num", "1", "--den", "1 1", "--settle-band=0.9"], lambda: pg.step_info([1], [1, 1], band=0.9)),
    (["bode", "--num", "1", "--den", "1 1", "--pid", "1,0,1,-1"], lambda: pg.closed_loop([1], [1, 1], pid=(1, 0, 1, -1))),
]


@pytest.mark.parametrize("args,call", CASES, ids=[" ".join(a) for a, _ in CASES])
def test_bad_input_has_the_clis_message(cli_error, args, call):
    want = in_python_words(cli_error(*args))
    with pytest.raises(pg.PumpgrindInputError) as e:
        call()
    assert str(e.value) == want
    assert isinstance(e.value, ValueError)
    assert "\n" not in str(e.value)


PARAMS_FILES = [
    ("nan.json", '{"supply_pressure_mpa": NaN}'),
    ("string.json", '{"supply_pressure_mpa": "high"}'),
    ("unknown.json", '{"suply_pressure_mpa": 0.7}'),
    ("below.json", '{"supply_pressure_mpa": 0.05}'),
    ("mu.json", '{"flow_coefficient": 1.5}'),
    ("neg.json", '{"load_mass_kg": -5}'),
    ("dup.json", '{"load_mass_kg": 5, "load_mass_kg": 6}'),
]


@pytest.mark.parametrize("name,text", PARAMS_FILES, ids=[n for n, _ in PARAMS_FILES])
def test_a_bad_params_file_has_the_clis_message(cli_error, tmp_path, name, text):
    f = tmp_path / name
    f.write_text(text)
    want = cli_error("params", "--params", str(f))
    with pytest.raises(pg.PumpgrindInputError) as e:
        pg.params(file=str(f))
    assert str(e.value) == want


def test_bad_overrides_name_the_key_and_the_range():
    with pytest.raises(pg.PumpgrindInputError, match=r"did you mean `supply_pressure_mpa`"):
        pg.params({"suply_pressure_mpa": 0.7})
    with pytest.raises(pg.PumpgrindInputError, match=r"load_mass_kg.*-5.*\[0.001, 10000\] kg"):
        pg.params({"load_mass_kg": -5})
    with pytest.raises(pg.PumpgrindInputError, match=r"overrides: load_mass_kg"):
        pg.params({"load_mass_kg": "heavy"})


def test_bad_choices_and_shapes_are_input_errors():
    for call in [
        lambda: pg.plant(80, 100, variant="exact"),
        lambda: pg.tune(pg.plant(80, 100), form="pidd"),
        lambda: pg.tune(pg.plant(80, 100), loop="speed"),
        lambda: pg.tune(pg.plant(80, 100), target_settle=0.0),
        lambda: pg.tune(pg.plant(80, 100), overshoot=float("nan")),
        lambda: pg.fig19(contact="glue"),
        lambda: pg.step([1], [1, 1], t=[0.0, 1.0, 3.0]),
        lambda: pg.step([1], [1, 1], t=[1.0, 2.0]),
        lambda: pg.step_info([[1, 2]], [1, 1]),
        lambda: pg.step_info([], [1, 1]),
        lambda: pg.plant(80, 100, params={"load_mass_kg": 3}),
        lambda: pg.margins("1 2", [1, 1]),
    ]:
        with pytest.raises(ValueError):
            call()


def test_target_errors_name_the_keyword():
    with pytest.raises(pg.PumpgrindInputError, match=r"^target_settle = 0"):
        pg.tune(pg.plant(80, 100), target_settle=0.0)
    with pytest.raises(pg.PumpgrindInputError, match=r"^band = 0.7"):
        pg.tune(pg.plant(80, 100), band=0.7)


def test_the_exception_classes_are_exported():
    assert issubclass(pg.PumpgrindInputError, ValueError)
    assert issubclass(pg.PumpgrindNumericalError, RuntimeError)
    assert not issubclass(pg.PumpgrindNumericalError, ValueError)


# G = 1/(1e300·s² + 1e-300): every coefficient finite, but its scaled companion realisation
# leaves the f64 range (ω_n = √(1e-300/1e300) = 1e-300 rad/s needs the time scale
# α = 2^-997, and α² = 2^-1994 is below the smallest f64), so the core refuses to simulate
# it: a numerical failure (exit 1), not a bad input.
OVERFLOW = (["1"], ["1e300", "0", "1e-300"])


@pytest.mark.parametrize(
    "call",
    [
        lambda: pg.step_info([1], [1e300, 0, 1e-300]),
        lambda: pg.step([1], [1e300, 0, 1e-300]),
    ],
    ids=["step_info", "step"],
)
def test_a_numerical_failure_has_the_clis_message(cli_error, call):
    num, den = OVERFLOW
    want = cli_error("step", "--num", " ".join(num), "--den", " ".join(den), code=1)
    assert "f64 range" in want
    with pytest.raises(pg.PumpgrindNumericalError) as e:
        call()
    assert str(e.value) == want
    assert isinstance(e.value, RuntimeError) and not isinstance(e.value, ValueError)
