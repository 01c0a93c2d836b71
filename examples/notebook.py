# %% [markdown]
# # pumpgrind in a notebook
#
# A plain script with cells (`# %%`, as VS Code, Spyder and Jupytext read them). It tunes the
# D = 80 mm / L = 100 mm cylinder's position loop, plots its step response with matplotlib if
# it is installed, and compares with python-control's own `step_response` on the same
# transfer function if that is installed. Run: `python examples/notebook.py` after
# `pip install .` (docs/python.md). Units: mm for the cylinder, SI for the rest.

# %%
import numpy as np

import pumpgrind as pg

plant = pg.plant(bore_mm=80, stroke_mm=100)
print(plant)
print("Y/U  num", plant.position.num, "den", plant.position.den)
print("poles", plant.poles())

# %% Tune a PI controller to settle in 2 s (Table 3's target), the GIL released meanwhile.
row = pg.tune(plant, form="pi", target_settle=2.0)[0]
g = row["pid"]
print("PI:", g, "met:", row["met"], "settling", row["step_info"]["settling_time"], "s")
print("margins:", row["margins"])

# %% The closed loop and its step response (numpy arrays), with the exact metrics.
closed = pg.closed_loop(plant.position, pid=(g["kp"], g["ki"], g["kd"], g["tf"]))
t, y = pg.step(closed)
info = pg.step_info(closed)
print(f"{t.size} samples over {t[-1]:.3f} s; overshoot {info['overshoot']:.4f} %")

# %% Every cylinder of Table 2, with a progress callback.
rows = pg.tune(None, progress=lambda done, total: print(f"\rtuned {done}/{total}", end=""))
print()
for r in rows:
    print(f"D={r['bore_mm']:>4} L={r['stroke_mm']:>5}  Kp={r['pid']['kp']:.4g}  Ki={r['pid']['ki']:.4g}  met={r['met']}")

# %% python-control on the same transfer function, if installed.
try:
    import control
except ImportError:
    control = None
    print("python-control is not installed (pip install control): comparison skipped")
if control is not None:
    sys = pg.to_control(closed)
    ref = control.step_response(sys, T=t)
    diff = np.max(np.abs(np.squeeze(ref.outputs) - y))
    print(f"python-control step_response vs pumpgrind.step: max |Δy| = {diff:.3e}")
    sampled = control.step_info(sys, T=t)
    print("python-control step_info (sampled):", {k: round(v, 6) for k, v in sampled.items()})

# %% Plot, if matplotlib is installed.
try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    plt = None
    print("matplotlib is not installed: no plot")
if plt is not None:
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, y, label="pumpgrind.step")
    if control is not None:
        ax.plot(t, np.squeeze(ref.outputs), "--", label="control.step_response")
    ax.axhline(1 + info["band"], color="grey", lw=0.5)
    ax.axhline(1 - info["band"], color="grey", lw=0.5)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("y / r")
    ax.set_title("D = 80 mm, L = 100 mm position loop, PI tuned to 2 s")
    ax.legend()
    fig.savefig("notebook_step.png", dpi=120)
    print("wrote notebook_step.png")
