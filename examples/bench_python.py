"""Time `pumpgrind.step_info` from Python, call overhead included, against python-control's
`step_info` on the same loop: the D = 80/L = 100 position loop under a PID tuned to 2 s,
closed with unity feedback. Prints the median of each (µs per call).

Needs a release build of the extension (`maturin develop --release`, or `pip install .`) and
python-control (`pip install control`). Run: `python examples/bench_python.py`.
"""

import statistics
import time

import pumpgrind as pg


def median_us(f, calls: int, repeats: int = 7) -> float:
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            f()
        runs.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(runs)


def main() -> None:
    plant = pg.plant(80, 100)
    g = pg.tune(plant, form="pid")[0]["pid"]
    loop = pg.closed_loop(plant.position, pid=(g["kp"], g["ki"], g["kd"], g["tf"]))
    num, den = loop.num, loop.den
    print(f"loop: D = 80 mm, L = 100 mm, PID {g}, closed loop of order {den.size - 1}")
    ours = median_us(lambda: pg.step_info(num, den), calls=2000)
    print(f"pumpgrind.step_info: {ours:10.1f} µs per call (median of 7 runs of 2000)")
    try:
        import control
    except ImportError:
        print("python-control is not installed (pip install control): no comparison")
        return
    sys = control.tf(num, den)
    theirs = median_us(lambda: control.step_info(sys), calls=20)
    print(f"control.step_info:   {theirs:10.1f} µs per call (median of 7 runs of 20)")
    print(f"ratio: {theirs / ours:.0f}×")


if __name__ == "__main__":
    main()
