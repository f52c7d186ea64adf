"""The seed paper's section 4: periodic arm motions with elliptic wrist paths (issue 13).

Kondo derives from the sensorimotor model (his Eq. 2, Soechting and Flanders) that a wrist
moving round an ellipse in front of the shoulder (Eqs. 6-7, in the shoulder frame Eq. 9)
modulates the arm angles as the experiments (his ref. [12]) found:

1. the modulation in theta, beta, eta and alpha is close to sinusoidal;
2. the phase between theta and beta is about 180 deg (at least for 0 < mu < 45 deg);
3. the phase between alpha and theta is about 180 - sigma.

The wrist path is solved two ways: (A) the paper's own Eq. 2 estimate along the path
(``sensorimotor_estimate``, what the paper's analysis is about) and (B) the full engine
(``solve_many``, position-only targets on the 50M arm with its grasp point at the wrist),
the four angles read from the solved elbow and wrist. Each angle's modulation over one cycle
is fitted by least squares as ``c + A cos s + B sin s = c + M cos(s - phase)``, so in the
paper's Eq. 15 the phases are theta ``sigma - 90``, beta ``sigma + 90``, alpha ``90``.

Expected values are the paper's (180, 180 - sigma) and its Eq. 14, computed here from the
paper's coefficients; the tolerances come from the terms the paper's derivation drops
(comments at each test). ``docs/validation.md`` ("The paper's section 4") gives the table
and plots (``tests/bench/section4.py``).
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.core.arm import Arm
from workbench.core.posture import POSITION_TOL_M, Target, sensorimotor_estimate, solve_many

# ---------------------------------------------------------------------------------------
# The set-up: a small ellipse in front of the shoulder (shoulder frame, metres, degrees)
# ---------------------------------------------------------------------------------------
#: Centre of the ellipse (x0, y0, z0): straight ahead of the shoulder, 35 cm forward and
#: 5 cm below it, so x0 and z0 are small relative to y0 (the paper's Eq. 12 assumption) and
#: the wrist stays inside Eq. 2's fitted range (R about 29-41 cm, chi, psi within 20 deg).
CENTRE_M = (0.0, 0.35, -0.05)
#: Semi-axes a (horizontal u) and b (v): 6 cm each, a circle at sigma = 90 deg.
A_M = 0.06
B_M = 0.06
#: The flatter ellipse of the "c11 small" check (b = a / 2).
FLAT_A_M = 0.08
FLAT_B_M = 0.04
NU_DEG = 5.0  # the plane's turn about the vertical (small, as Eq. 11 assumes)
MUS_DEG = (10.0, 30.0)  # the plane's tilt, inside the paper's 0 < mu < 45 deg
SIGMAS_DEG = (0.0, 45.0, 90.0, 135.0)
N_SAMPLES = 72  # one cycle, every 5 deg of s

#: Eq. 2's forearm-yaw coefficients (alpha = -10.0 + 1.08 chi - 0.35 psi): the paper's.
ALPHA_CHI = 1.08
ALPHA_PSI = -0.35

ANGLE_NAMES = ("theta", "beta", "eta", "alpha")
THETA, BETA, ETA, ALPHA = range(4)


# ---------------------------------------------------------------------------------------
# Helpers (also used by tests/bench/section4.py)
# ---------------------------------------------------------------------------------------
def cycle(n: int = N_SAMPLES) -> np.ndarray:
    """One cycle of the path parameter s (radians), evenly spaced."""
    return np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)


def plane_axes(mu_deg: float, nu_deg: float):
    """The u and v unit vectors of the ellipse's plane in the shoulder frame (Eq. 6)."""
    mu, nu = np.radians(mu_deg), np.radians(nu_deg)
    u = np.array([np.cos(nu), np.sin(nu), 0.0])
    v = np.array([np.sin(mu) * np.sin(nu), -np.sin(mu) * np.cos(nu), -np.cos(mu)])
    return u, v


def ellipse(centre_m, a_m: float, b_m: float, sigma_deg: float, mu_deg: float,
            nu_deg: float, s: np.ndarray) -> np.ndarray:
    """Wrist positions (n, 3) on the paper's ellipse: Eq. 7 on the plane of Eq. 6 (= Eq. 9)."""
    u_axis, v_axis = plane_axes(mu_deg, nu_deg)
    u = a_m * np.sin(s)
    v = b_m * np.sin(s - np.radians(sigma_deg))
    return np.asarray(centre_m, float) + u[:, None] * u_axis + v[:, None] * v_axis


def fit_sinusoid(s: np.ndarray, y: np.ndarray):
    """Least-squares ``y ~ c + A cos s + B sin s``: ``(phase_deg, amplitude, rms_residual)``,
    with ``y - c = amplitude cos(s - phase)``."""
    design = np.stack([np.ones_like(s), np.cos(s), np.sin(s)], -1)
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    residual = y - design @ coef
    return (float(np.degrees(np.arctan2(coef[2], coef[1]))), float(np.hypot(coef[1], coef[2])),
            float(np.sqrt(np.mean(residual**2))))


def phase_difference(phase_deg: float, reference_deg: float) -> float:
    """``phase - reference`` in [0, 360) deg (the paper's "phase between" two modulations)."""
    return float((phase_deg - reference_deg) % 360.0)


def wrap180(angle_deg):
    """An angle difference brought into [-180, 180) deg."""
    return (np.asarray(angle_deg) + 180.0) % 360.0 - 180.0


def arm_angles(elbow_m: np.ndarray, wrist_m: np.ndarray) -> np.ndarray:
    """theta, beta, eta, alpha (deg, (n, 4)) of postures from their elbow and wrist (shoulder
    at the origin), the paper's Fig. 3 as docs/kinematics.md reads it: theta the upper arm's
    angle from the downward vertical, beta the forearm's from the upward vertical, eta and
    alpha their yaws in the horizontal plane from +y (forward) towards +x (lateral)."""
    upper = elbow_m / np.linalg.norm(elbow_m, axis=-1, keepdims=True)
    fore = wrist_m - elbow_m
    fore = fore / np.linalg.norm(fore, axis=-1, keepdims=True)
    return np.degrees(np.stack([
        np.arccos(np.clip(-upper[:, 2], -1.0, 1.0)),
        np.arccos(np.clip(fore[:, 2], -1.0, 1.0)),
        np.arctan2(upper[:, 0], upper[:, 1]),
        np.arctan2(fore[:, 0], fore[:, 1]),
    ], -1))


def c11_over_c10(centre_m, a_m: float, b_m: float, mu_deg: float, nu_deg: float) -> float:
    """The ratio of the two terms of the paper's Eq. 14 for alpha, from Eqs. 11-13:
    chi = c1 + c2 sin s with c2 = a cos(nu) / y0, psi = c3 - c4 sin(s - sigma) with
    c4 = b cos(mu) / sqrt(x0^2 + y0^2), c10 = 1.08 c2, c11 = 0.35 c4."""
    x0, y0, _ = centre_m
    c2 = a_m * np.cos(np.radians(nu_deg)) / y0
    c4 = b_m * np.cos(np.radians(mu_deg)) / np.hypot(x0, y0)
    return float(-ALPHA_PSI * c4 / (ALPHA_CHI * c2))


def eq14_alpha_theta_deg(sigma_deg: float, ratio: float) -> float:
    """The alpha - theta phase of the paper's Eq. 14 before its last step drops c11:
    alpha = c9 + c10 sin s + c11 sin(s - sigma) has the phase 90 + atan2(c11 sin sigma,
    c10 + c11 cos sigma), theta = c5 - c6 sin(s - sigma) the phase sigma - 90."""
    sg = np.radians(sigma_deg)
    lag = np.degrees(np.arctan2(ratio * np.sin(sg), 1.0 + ratio * np.cos(sg)))
    return float((180.0 - sigma_deg + lag) % 360.0)


def phases(s: np.ndarray, angles_deg: np.ndarray):
    """Per angle ``(phase, amplitude, rms)``, and the paper's two phase differences."""
    fits = [fit_sinusoid(s, angles_deg[:, k]) for k in range(4)]
    beta_theta = phase_difference(fits[BETA][0], fits[THETA][0])
    alpha_theta = phase_difference(fits[ALPHA][0], fits[THETA][0])
    return fits, beta_theta, alpha_theta


def engine_arm() -> Arm:
    """The 50M arm with its grasp point at the wrist, so a position-only target is the wrist."""
    return Arm.preset("50M").with_grasp(np.eye(4))


# ---------------------------------------------------------------------------------------
# Fixtures: every case solved once, both ways
# ---------------------------------------------------------------------------------------
CASES = [(mu, sigma) for mu in MUS_DEG for sigma in SIGMAS_DEG]


@pytest.fixture(scope="module")
def paths():
    s = cycle()
    return s, {case: ellipse(CENTRE_M, A_M, B_M, case[1], case[0], NU_DEG, s)
               for case in CASES}


@pytest.fixture(scope="module")
def estimate(paths):
    """(A) the paper's Eq. 2 along each path."""
    s, by_case = paths
    return {case: phases(s, sensorimotor_estimate(p)[2]) for case, p in by_case.items()}


@pytest.fixture(scope="module")
def engine(paths):
    """(B) the full engine: one batch of position-only targets for all paths."""
    s, by_case = paths
    points = np.concatenate([by_case[case] for case in CASES])
    batch = solve_many(engine_arm(), [Target(p) for p in points])
    angles = arm_angles(batch.elbow, batch.wrist)
    n = len(s)
    return batch, points, {case: phases(s, angles[i * n:(i + 1) * n])
                           for i, case in enumerate(CASES)}


# ---------------------------------------------------------------------------------------
# The set-up is the paper's
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("mu, nu", [(10.0, 5.0), (30.0, -20.0), (44.0, 0.0)])
def test_the_plane_has_the_papers_mu_and_nu(mu, nu):
    """Eq. 6's plane: u horizontal, u and v orthonormal, and its normal w = u x v gives back
    mu and nu by Eq. 5, whose second line must read tan(mu) = -w_z / sqrt(w_x^2 + w_y^2)
    (the text has w_x, which Eq. 6 contradicts: pitfalls.md 11)."""
    u, v = plane_axes(mu, nu)
    assert u[2] == 0.0
    assert np.allclose([u @ u, v @ v, u @ v], [1.0, 1.0, 0.0])
    w = np.cross(u, v)
    assert np.degrees(np.arctan(-w[0] / w[1])) == pytest.approx(nu)
    assert np.degrees(np.arctan(-w[2] / np.hypot(w[0], w[1]))) == pytest.approx(mu)


def test_the_paths_are_the_papers_ellipses():
    """Eq. 9 written out equals Eq. 7 on Eq. 6's plane; sigma = 90 deg with a = b is a
    circle and sigma = 0 a segment (the paper's remarks after Eq. 7)."""
    s = cycle()
    x0, y0, z0 = CENTRE_M
    mu, nu, sigma = np.radians([30.0, NU_DEG, 45.0])
    eq9 = np.stack([
        x0 + A_M * np.cos(nu) * np.sin(s) + B_M * np.sin(mu) * np.sin(nu) * np.sin(s - sigma),
        y0 + A_M * np.sin(nu) * np.sin(s) - B_M * np.sin(mu) * np.cos(nu) * np.sin(s - sigma),
        z0 - B_M * np.cos(mu) * np.sin(s - sigma),
    ], -1)
    assert np.allclose(ellipse(CENTRE_M, A_M, B_M, 45.0, 30.0, NU_DEG, s), eq9, atol=1e-15)
    circle = ellipse(CENTRE_M, A_M, A_M, 90.0, 30.0, NU_DEG, s)
    assert np.allclose(np.linalg.norm(circle - CENTRE_M, axis=1), A_M)
    segment = ellipse(CENTRE_M, A_M, B_M, 0.0, 30.0, NU_DEG, s) - CENTRE_M
    assert np.linalg.matrix_rank(segment, tol=1e-12) == 1


# ---------------------------------------------------------------------------------------
# (A) The paper's Eq. 2 estimate: the paper's claims
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("case", CASES, ids=lambda c: f"mu{c[0]:.0f}-sigma{c[1]:.0f}")
def test_estimate_modulation_is_close_to_sinusoidal(estimate, case):
    """Claim 1. Eq. 2 is linear in R, chi and psi, each a sinusoid of s to first order; the
    squares and arctangents Eqs. 11-12 linearise add second harmonics of relative size about
    a / (4 y0) = 4% each, so the residual of the sinusoid fit stays below 10% of the
    modulation's amplitude."""
    fits, _, _ = estimate[case]
    for name, (_, amplitude, rms) in zip(ANGLE_NAMES, fits, strict=True):
        assert amplitude > 1.0, name  # a real modulation (degrees), not noise
        assert rms <= 0.10 * amplitude, (name, rms, amplitude)


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"mu{c[0]:.0f}-sigma{c[1]:.0f}")
def test_estimate_theta_and_beta_are_in_antiphase(estimate, case):
    """Claim 2: beta - theta = 180 deg. Eq. 13 gives both only the psi term c4 sin(s - sigma),
    with opposite signs; Eqs. 11-12 drop the sin(nu) terms and the modulation of R, which
    for this set-up are at most about 0.17 of the kept term (b / y0, |z0| / y0 = 0.14,
    sin(nu) = 0.09), so the phase may differ by up to atan(0.17) = 10 deg."""
    _, beta_theta, _ = estimate[case]
    assert abs(wrap180(beta_theta - 180.0)) <= 10.0, beta_theta


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"mu{c[0]:.0f}-sigma{c[1]:.0f}")
def test_estimate_alpha_theta_is_180_minus_sigma(estimate, case):
    """Claim 3: alpha - theta = 180 - sigma. The paper's last step (Eq. 14 to 15) takes
    c11 sin(s - sigma) as a constant; with Eq. 2's 0.35 and 1.08 and a = b, c11 / c10 is
    about 0.32, and the term it drops shifts the phase by atan2(c11 sin sigma,
    c10 + c11 cos sigma), up to asin(0.32) = 19 deg, always towards more than 180 - sigma.
    So: within 20 deg of the paper's value, on the side Eq. 14 predicts, and within 5 deg
    of Eq. 14 with c11 kept (what remains is Eq. 12's linearisation: sin(nu), the sin(mu)
    terms of chi, R taken as constant)."""
    mu, sigma = case
    _, _, alpha_theta = estimate[case]
    paper = 180.0 - sigma
    eq14 = eq14_alpha_theta_deg(sigma, c11_over_c10(CENTRE_M, A_M, B_M, mu, NU_DEG))
    assert abs(wrap180(alpha_theta - paper)) <= 20.0, (alpha_theta, paper)
    assert abs(wrap180(alpha_theta - eq14)) <= 5.0, (alpha_theta, eq14)
    if 0.0 < sigma < 180.0:
        assert wrap180(alpha_theta - paper) > 0.0, (alpha_theta, paper)


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"mu{c[0]:.0f}-sigma{c[1]:.0f}")
def test_estimate_alpha_theta_where_c11_is_small(case):
    """Claim 3 where the paper's assumption "c11 small relative to c10" holds better: an
    ellipse twice as wide as it is tall (c11 / c10 about 0.16, a phase error of at most
    asin(0.16) = 9 deg from the dropped term) is within 10 deg of 180 - sigma."""
    mu, sigma = case
    s = cycle()
    path = ellipse(CENTRE_M, FLAT_A_M, FLAT_B_M, sigma, mu, NU_DEG, s)
    _, _, alpha_theta = phases(s, sensorimotor_estimate(path)[2])
    assert c11_over_c10(CENTRE_M, FLAT_A_M, FLAT_B_M, mu, NU_DEG) < 0.17
    assert abs(wrap180(alpha_theta - (180.0 - sigma))) <= 10.0, alpha_theta


# ---------------------------------------------------------------------------------------
# (B) The full engine: what it gives, and how it differs from the estimate
# ---------------------------------------------------------------------------------------
def test_engine_puts_the_wrist_on_the_ellipse_at_the_estimates_swivel(engine):
    """Every wrist of every path is reached within the paper's 0.1 mm, inside the joint
    limits, with no joint at a limit and the swivel where stage 1 put it: no stage 2 or 3
    repair acts, so (B) is the estimate's elbow swivel with the wrist moved onto the path
    (the estimate itself misses the wrist by several cm: docs/posture-engine.md)."""
    batch, points, _ = engine
    assert batch.converged.all()
    assert np.abs(batch.wrist - points).max() <= POSITION_TOL_M
    assert not batch.at_limit.any()
    assert np.abs(batch.stage_swivel_deg[0] - batch.swivel_deg).max() < 1e-6
    assert np.linalg.norm(batch.stage_wrist[0] - points, axis=1).min() > 0.02


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"mu{c[0]:.0f}-sigma{c[1]:.0f}")
def test_engine_theta_and_beta_are_in_antiphase(engine, case):
    """Claim 2 survives the engine within the paper's looser bound, 15 deg, for mu up to
    30 deg. The engine's beta is set by the geometry (the forearm must reach the wrist), which
    weighs R three times as much as Eq. 2 does, and R is modulated through sin(mu): the
    phase moves away from 180 as mu grows (docs/validation.md)."""
    _, beta_theta, _ = engine[2][case]
    assert abs(wrap180(beta_theta - 180.0)) <= 15.0, beta_theta


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"mu{c[0]:.0f}-sigma{c[1]:.0f}")
def test_engine_alpha_theta_lags_more_than_the_estimate(estimate, engine, case):
    """Claim 3 only qualitatively: the engine's forearm yaw depends on the wrist's elevation
    more strongly than Eq. 2's -0.35 psi (a larger effective c11), so its alpha - theta phase
    lies above 180 - sigma on the same side as Eq. 14 predicts, further than the estimate's,
    and less than 45 deg from the paper's value (half way to quadrature)."""
    _, sigma = case
    paper = 180.0 - sigma
    dev_a = wrap180(estimate[case][2] - paper)
    dev_b = wrap180(engine[2][case][2] - paper)
    if sigma == 0.0:  # a segment: every angle is a function of sin(s), phases exactly 180
        assert abs(dev_b) < 1e-6 and abs(dev_a) < 1e-6
    else:
        assert 0.0 < dev_a < dev_b < 45.0, (dev_a, dev_b)
