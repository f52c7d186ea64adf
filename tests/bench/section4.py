"""The seed paper's section 4, reproduced: arm-angle phases along elliptic wrist paths.

Prints the markdown tables of docs/validation.md ("The paper's section 4: periodic motions")
and saves plots of theta, beta, eta and alpha over one cycle to docs/images/section4_*.png.
Both ways of solving the path are those of tests/core/test_section4.py (whose helpers this
imports): (A) the paper's Eq. 2 estimate, (B) the full engine (position-only targets at the
wrist of the 50M arm), angles from the solved elbow and wrist.

    MPLBACKEND=Agg python tests/bench/section4.py [--images DIR] [--no-plots]
"""

from __future__ import annotations

import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
if __name__ == "__main__":
    sys.path.insert(0, HERE)
    import machine

    machine.limit_threads()
sys.path.insert(0, os.path.join(ROOT, "tests", "core"))

import numpy as np  # noqa: E402
from test_section4 import (  # noqa: E402
    A_M,
    ALPHA,
    ANGLE_NAMES,
    B_M,
    BETA,
    CENTRE_M,
    ETA,
    FLAT_A_M,
    FLAT_B_M,
    NU_DEG,
    THETA,
    arm_angles,
    c11_over_c10,
    cycle,
    ellipse,
    engine_arm,
    eq14_alpha_theta_deg,
    phases,
    wrap180,
)

from workbench.core.posture import (  # noqa: E402
    Target,
    sensorimotor_estimate,
    solve_many,
    spherical_coordinates,
)

MUS_DEG = (10.0, 20.0, 30.0, 40.0)
SIGMAS_DEG = (0.0, 45.0, 90.0, 135.0)
#: the cases plotted: (sigma, mu)
PLOTS = ((0.0, 10.0), (90.0, 10.0), (135.0, 30.0))
#: the set-ups of the sensitivity table: name, centre (m), a, b (m)
SETUPS = (
    ("round (the table above)", CENTRE_M, A_M, B_M),
    ("flat (b = a / 2)", CENTRE_M, FLAT_A_M, FLAT_B_M),
    ("tall (a = b / 2)", CENTRE_M, FLAT_B_M, FLAT_A_M),
    ("round, 10 cm towards the midline", (-0.10, 0.35, -0.05), A_M, B_M),
    ("round, lateral and lower", (0.05, 0.35, -0.10), A_M, B_M),
)


def solve_paths(paths):
    """(A) and (B) angles (deg, (n, 4) each) for a list of wrist paths, one engine batch."""
    points = np.concatenate(paths)
    batch = solve_many(engine_arm(), [Target(p) for p in points])
    if not batch.converged.all():
        raise SystemExit(f"engine: {np.count_nonzero(~batch.converged)} targets not reached")
    est = sensorimotor_estimate(points)[2]
    eng = arm_angles(batch.elbow, batch.wrist)
    n = len(paths[0])
    return ([est[i * n:(i + 1) * n] for i in range(len(paths))],
            [eng[i * n:(i + 1) * n] for i in range(len(paths))], batch, points)


def mm(v) -> str:
    return "(" + ", ".join(f"{1000 * x:.0f}" for x in v) + ")"


def phase_table(s):
    cases = [(sigma, mu) for sigma in SIGMAS_DEG for mu in MUS_DEG]
    paths = [ellipse(CENTRE_M, A_M, B_M, sigma, mu, NU_DEG, s) for sigma, mu in cases]
    est, eng, batch, points = solve_paths(paths)
    miss = 100 * np.linalg.norm(batch.stage_wrist[0] - points, axis=1)
    print(f"Centre {mm(CENTRE_M)} mm, a = {1000 * A_M:.0f} mm, b = {1000 * B_M:.0f} mm, "
          f"nu = {NU_DEG:.0f} deg, {len(s)} samples per cycle; engine: 50M arm, grasp point at "
          f"the wrist, {len(points)} position-only targets, all converged, max wrist error "
          f"{1000 * np.abs(batch.wrist - points).max():.1e} mm, joints at a limit: "
          f"{int(batch.at_limit.any(1).sum())}, swivel moved from the estimate's by at most "
          f"{np.abs(batch.stage_swivel_deg[0] - batch.swivel_deg).max():.1e} deg; the Eq. 2 "
          f"wrist misses the path by {miss.min():.1f}-{miss.max():.1f} cm.\n")
    print("| sigma | mu | beta-theta: paper | (A) Eq. 2 | (B) engine "
          "| alpha-theta: paper (180 - sigma) | Eq. 14, c11 kept | (A) Eq. 2 | (B) engine "
          "| worst sinusoid residual (A / B) |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for (sigma, mu), a_ang, b_ang in zip(cases, est, eng, strict=True):
        fa, bt_a, at_a = phases(s, a_ang)
        fb, bt_b, at_b = phases(s, b_ang)
        eq14 = eq14_alpha_theta_deg(sigma, c11_over_c10(CENTRE_M, A_M, B_M, mu, NU_DEG))
        res_a = max(rms / amp for _, amp, rms in fa)
        res_b = max(rms / amp for _, amp, rms in fb)
        print(f"| {sigma:.0f} | {mu:.0f} | 180 | {bt_a:.1f} | {bt_b:.1f} | {180 - sigma:.0f} "
              f"| {eq14:.1f} | {at_a:.1f} | {at_b:.1f} | {100 * res_a:.0f}% / {100 * res_b:.0f}% |")
    print()
    # Why (B) differs: the engine's angles as a linear map of R, chi, psi along these paths.
    r, chi, psi = spherical_coordinates(points)
    design = np.stack([np.ones_like(r), r, chi, psi], -1)
    eng_all = np.concatenate(eng)
    eq2 = {"theta": (-4.0, 1.10, 0.0, 0.90), "beta": (39.4, 0.54, 0.0, -1.06),
           "eta": (13.2, 0.0, 0.86, 0.11), "alpha": (-10.0, 0.0, 1.08, -0.35)}
    print("The engine's angles along these paths, least-squares fitted as Eq. 2 is written "
          "(R in cm, chi and psi in deg), next to Eq. 2:\n")
    print("| angle | Eq. 2: const, R, chi, psi | engine (B): const, R, chi, psi "
          "| rms of fit (deg) |")
    print("|---|---|---|---:|")
    for k, name in enumerate(ANGLE_NAMES):
        coef, *_ = np.linalg.lstsq(design, eng_all[:, k], rcond=None)
        rms = np.sqrt(np.mean((eng_all[:, k] - design @ coef) ** 2))
        print(f"| {name} | " + ", ".join(f"{c:.2f}" for c in eq2[name]) + " | "
              + ", ".join(f"{c:.2f}" for c in coef) + f" | {rms:.2f} |")
    print()
    return dict(zip(cases, zip(est, eng, strict=True), strict=True))


def sensitivity_table(s):
    sigmas = np.arange(0.0, 180.0, 15.0)
    print("Sensitivity (sigma 0 to 165 deg in 15 deg steps, nu = 5 deg): the largest departure "
          "from the paper's 180 and 180 - sigma, deg, (A) / (B):\n")
    print("| set-up | mu | c11 / c10 (asin, deg) | beta-theta - 180 "
          "| alpha-theta - (180 - sigma) |")
    print("|---|---:|---:|---:|---:|")
    for name, centre, a, b in SETUPS:
        for mu in (10.0, 30.0):
            paths = [ellipse(centre, a, b, sigma, mu, NU_DEG, s) for sigma in sigmas]
            est, eng, _, _ = solve_paths(paths)
            dev = np.array([[wrap180(phases(s, ang)[1] - 180.0),
                             wrap180(phases(s, ang)[2] - (180.0 - sigma))]
                            for angs in (est, eng) for sigma, ang in zip(sigmas, angs,
                                                                       strict=True)])
            dev = dev.reshape(2, len(sigmas), 2)
            worst = [dev[m, np.argmax(np.abs(dev[m, :, j])), j] for j in (0, 1) for m in (0, 1)]
            ratio = c11_over_c10(centre, a, b, mu, NU_DEG)
            print(f"| {name}: centre {mm(centre)}, a = {1000 * a:.0f}, b = {1000 * b:.0f} mm "
                  f"| {mu:.0f} "
                  f"| {ratio:.2f} ({np.degrees(np.arcsin(min(ratio, 1.0))):.0f}) "
                  f"| {worst[0]:+.1f} / {worst[1]:+.1f} | {worst[2]:+.1f} / {worst[3]:+.1f} |")
    print()


def plot(s, results, images_dir):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(images_dir, exist_ok=True)
    labels = {THETA: r"$\theta$, upper-arm elevation", BETA: r"$\beta$, forearm elevation",
              ETA: r"$\eta$, upper-arm yaw", ALPHA: r"$\alpha$, forearm yaw"}
    symbols = {THETA: r"$\theta$", BETA: r"$\beta$", ETA: r"$\eta$", ALPHA: r"$\alpha$"}
    s_deg = np.degrees(np.append(s, 2.0 * np.pi))  # the cycle closed for the plot
    for sigma, mu in PLOTS:
        est, eng = results[(sigma, mu)]
        fig, axes = plt.subplots(2, 2, figsize=(9, 6.4), sharex=True)
        for k, ax in zip((THETA, BETA, ETA, ALPHA), axes.flat, strict=True):
            for ang, style, who in ((est, "-", "(A) Eq. 2 estimate"),
                                    (eng, "--", "(B) engine, 50M")):
                fits = phases(s, ang)[0]
                ax.plot(s_deg, np.append(ang[:, k], ang[0, k]), style, lw=2,
                        label=f"{who}: phase {fits[k][0]:.0f}°")
            ax.set_title(labels[k], fontsize=10)
            ax.set_ylabel(f"{symbols[k]} (deg)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, loc="best")
        for ax in axes[1]:
            ax.set_xlabel("s (deg), the ellipse's parameter (Eq. 7)")
            ax.set_xticks(np.arange(0, 361, 90))
        _, bt_a, at_a = phases(s, est)
        _, bt_b, at_b = phases(s, eng)
        fig.suptitle(
            rf"Elliptic wrist path: $\sigma$ = {sigma:.0f}°, $\mu$ = {mu:.0f}°, "
            rf"$\nu$ = {NU_DEG:.0f}°  (a = b = {1000 * A_M:.0f} mm, centre {mm(CENTRE_M)} mm)"
            "\n"
            rf"$\beta-\theta$ phase: paper 180°, A {bt_a:.0f}°, B {bt_b:.0f}°;   "
            rf"$\alpha-\theta$ phase: paper {180 - sigma:.0f}°, A {at_a:.0f}°, B {at_b:.0f}°",
            fontsize=10)
        fig.tight_layout()
        path = os.path.join(images_dir, f"section4_sigma{sigma:.0f}_mu{mu:.0f}.png")
        fig.savefig(path, dpi=100)
        plt.close(fig)
        print(f"saved {os.path.relpath(path, ROOT)}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", default=os.path.join(ROOT, "docs", "images"),
                        help="where to save section4_*.png (default: docs/images)")
    parser.add_argument("--no-plots", action="store_true", help="print the tables only")
    args = parser.parse_args(argv)
    s = cycle()
    results = phase_table(s)
    sensitivity_table(s)
    if not args.no_plots:
        plot(s, results, args.images)
    return 0


if __name__ == "__main__":
    sys.exit(main())
