"""Cost of one batched §1.2.1 contact solve for 12 wheels, next to a bare ``mj_step``.

The 12 wheels are S1002 on UIC60 1:40 (gauge 1435, tape circles 1500 mm apart, r0 = 0.46 m),
six wheelsets at lateral offsets spread over ±6 mm, yaw ±5 mrad, each at its touching roll and
height (from the wheelset kinematic analysis). *Cold*: no warm start (scan + Newton from the
regula-falsi points). *Warm*: the previous step's result, after a 10 µm lateral move of every
wheelset, the per-step case of a simulation.

Both backends are timed: ``numpy`` (the batched reference path) and ``numba`` (the compiled
kernel of wheelrail_mj.kernels, the default), plus the numba per-step packed entry point.

The reference model is a bare 12-wheel vehicle in MJCF, built in this script: six wheelset
bodies with free joints, each carrying two wheel bodies on hinge joints about the axle (12
hinges) with a joint equality coupling the two hinges of each axle (a rigid axle), no collision
geometry (the wheel/rail contact is the package's job), default RK4-free Euler integrator,
dt = 5e-4 s. Its ``mj_step`` is the floor a per-step contact layer is compared against.
Printed: medians [µs] of many repeats and the ratio solve / mj_step, measured in the same run.
"""

from __future__ import annotations

import statistics
import time

import mujoco
import numpy as np

from wheelrail_mj import geometry as geo
from wheelrail_mj.geometry import solve_contact
from wheelrail_mj.profiles import s1002, uic60
from wheelrail_mj.wheelset import _replicate, solve_wheelset, wheelset_pose, wheelset_setup

REPEATS = 2000
N_WHEELSETS = 6


def vehicle_mjcf() -> str:
    bodies = []
    for i in range(N_WHEELSETS):
        x = 2.5 * i
        bodies.append(f"""
    <body name="ws{i}" pos="{x} 0 0.46">
      <freejoint/>
      <inertial pos="0 0 0" mass="600" diaginertia="300 30 300"/>
      <body name="wl{i}" pos="0 0.75 0">
        <joint name="hl{i}" type="hinge" axis="0 1 0"/>
        <geom type="cylinder" size="0.46 0.07" euler="90 0 0" contype="0" conaffinity="0"
              mass="400"/>
      </body>
      <body name="wr{i}" pos="0 -0.75 0">
        <joint name="hr{i}" type="hinge" axis="0 1 0"/>
        <geom type="cylinder" size="0.46 0.07" euler="90 0 0" contype="0" conaffinity="0"
              mass="400"/>
      </body>
    </body>""")
    eqs = "".join(f'\n    <joint joint1="hl{i}" joint2="hr{i}"/>' for i in range(N_WHEELSETS))
    return f"""<mujoco model="bench12">
  <option timestep="5e-4" gravity="0 0 0"/>
  <worldbody>{''.join(bodies)}
  </worldbody>
  <equality>{eqs}
  </equality>
</mujoco>"""


def median_us(fn, repeats: int = REPEATS) -> float:
    for _ in range(50):
        fn()
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples) * 1e6


def main() -> None:
    st = wheelset_setup(s1002(), uic60(), inclination="1:40", gauge=1.435, flange_back=1.360,
                        r0=0.46)
    u2 = np.linspace(-0.006, 0.006, N_WHEELSETS)
    yaw = np.linspace(-0.005, 0.005, N_WHEELSETS)
    S = _replicate(st.surfaces, N_WHEELSETS)

    def poses(du: float):
        sol = solve_wheelset(st, u2 + du, yaw)
        x, RG, _ = wheelset_pose(sol.u2, sol.z, sol.roll, sol.yaw, st.half_tape_distance)
        return x.reshape(-1, 3), RG.reshape(-1, 3, 3)

    x0, RG0 = poses(0.0)
    x1, RG1 = poses(1e-5)
    model = mujoco.MjModel.from_xml_string(vehicle_mjcf())
    data = mujoco.MjData(model)
    data.qvel[:] = 0.0
    step = median_us(lambda: mujoco.mj_step(model, data), REPEATS * 5)
    print(f"bare mj_step, 12-wheel model ({model.nbody - 1} bodies, {model.njnt} joints, "
          f"{model.neq} joint equalities, nv = {model.nv}): {step:.1f} µs")
    for backend in ("numpy", "numba"):
        prev = solve_contact(S, x0, RG0, backend=backend)
        reps = REPEATS // 4 if backend == "numpy" else REPEATS
        cold = median_us(lambda b=backend: solve_contact(S, x1, RG1, backend=b), reps)
        warm = median_us(lambda b=backend, p=prev: solve_contact(S, x1, RG1, warm=p, backend=b),
                         reps)
        a = solve_contact(S, x1, RG1, backend=backend)
        b = solve_contact(S, x1, RG1, warm=prev, backend=backend)
        assert np.allclose(a.w, b.w, atol=1e-8)
        print(f"geometry solve [{backend}], 12 wheels, cold: {cold:.1f} µs  "
              f"(ratio to mj_step {cold / step:.1f})")
        print(f"geometry solve [{backend}], 12 wheels, warm: {warm:.1f} µs  "
              f"(ratio to mj_step {warm / step:.1f})")
    prev = geo.solve_contact_packed(S, x0, RG0)
    bufs = geo.new_packed(S.n)
    packed = median_us(lambda: geo.solve_contact_packed(S, x1, RG1, prev[1], out=bufs))
    print(f"geometry solve [numba, packed per-step entry point], warm: {packed:.1f} µs  "
          f"(ratio to mj_step {packed / step:.1f})")
    print("numpy reference path, where its time goes:")
    # where the time goes (the parts of one warm solve)
    kw = np.arange(S.n)
    prev = solve_contact(S, x0, RG0, backend="numpy")
    scan = median_us(lambda: geo._scan(S, x1, RG1), REPEATS // 2)
    newton = median_us(lambda: geo._slope(S, x1, RG1, prev.w, kw, True), REPEATS // 2)
    final = median_us(lambda: geo.contact_at(S, x1, RG1, prev.w), REPEATS // 2)
    ufunc = median_us(lambda: np.multiply(prev.w, prev.w), REPEATS)
    print(f"  of which: bracket scan ({S.scan_window} grid points per wheel) {scan:.0f} µs, one "
          f"Newton evaluation of f, f' {newton:.0f} µs, final contact quantities {final:.0f} µs;"
          f" one numpy ufunc call on 12 numbers costs {ufunc:.2f} µs, so the ~250 array "
          "operations of a solve, not the arithmetic, set its cost")


if __name__ == "__main__":
    main()
