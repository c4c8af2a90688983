"""Exact solutions used to check the solver (docs/physics.md, Exact solutions used as checks).

Constant-coefficient model (Gray & Thornton 2005; Gray & Chugunov 2006), f the large fraction,

    df/dt + d/dy [q f (1 - f)] = D d^2 f / dy^2,   zero flux at y = 0, H,

with z = y / H and Pe = q H / D:

* :func:`steady_logistic`: f_s(z) = 1 / (1 + (a / b) e^{-Pe z}), b = (e^{Pe f} - 1) / (e^{Pe} - 1),
  a = 1 - b;
* :func:`cole_hopf`: the transient series from an lnb, snb or mixed start, via f = Psi_z / (Pe Psi)
  with Psi_t = (D / H^2)(Psi_zz - Pe Psi_z), Psi fixed at both ends (accurate up to Pe ~ 100);
  :func:`cole_hopf_cell_averages`: its exact cell averages, ln(Psi) differences over Pe dz;
* :func:`shock_centre_of_mass`: the zero-diffusion centres of mass from a mixed start.

Constant drift velocities of N species (:mod:`.species_closures`), flux f_i (w_i - sum_j f_j w_j)
- D df_i/dy: :func:`species_steady_state`, the zero-flux profiles f_i = A_i e^{w_i y / D} /
sum_j A_j e^{w_j y / D}, the A_i fixed by each species' inventory.

Momentum balance with the Jop et al. mu(I) (:mod:`.momentum`): :func:`bagnold_velocity`, the
steady no-slip profile of a monodisperse layer, and :func:`relaxation_rate`, the slowest decay
rate of small perturbations of it (derivation in the :mod:`.momentum` docstring).

Particle-force model with the quasi-steady flow (docs/physics.md): :func:`particle_force_steady` integrates
the zero-flux condition f v_seg = D df/dy, in which the shear rate cancels:

    df/deta = Lambda f (1 - f)(1 + k f) / [(1 + (r - 1) f)^2 (1 - eta)],
    Lambda = alpha0 r^2 / (6 c phi b tan(theta)),

in closed form by partial fractions, G(f) = -Lambda ln(1 - eta) + C, with C fixed by the mean.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.optimize import brentq
from scipy.special import expit, roots_legendre

from pysegregate.continuum.closures import particle_force_alpha0
from pysegregate.continuum.momentum import dmu_dI, steady_inertial_number

__all__ = [
    "steady_logistic",
    "cole_hopf",
    "cole_hopf_cell_averages",
    "shock_centre_of_mass",
    "particle_force_steady",
    "bagnold_velocity",
    "relaxation_rate",
    "lambda_group",
    "species_steady_state",
]


def _underflow_to_zero(func):
    """Evaluate ``func`` with floating-point underflow (e^{-large} -> 0) silenced."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with np.errstate(under="ignore"):
            return func(*args, **kwargs)

    return wrapper


def _steady_coefficients(pe: float, f_mean: float):
    b = np.expm1(pe * f_mean) / np.expm1(pe)
    return 1.0 - b, b


def _log_expm1(x: float) -> float:
    """ln(e^x - 1) for x > 0, without overflow."""
    return x + np.log(-np.expm1(-x))


@_underflow_to_zero
def steady_logistic(z, pe: float, f_mean: float) -> np.ndarray:
    """Steady large fraction of the constant model at heights ``z = y / H`` (any Pe > 0)."""
    log_b = _log_expm1(pe * f_mean) - _log_expm1(pe)
    log_a_over_b = np.log(-np.expm1(log_b)) - log_b
    return expit(pe * np.asarray(z, dtype=float) - log_a_over_b)


def _sine_integral(kappa: float, n: np.ndarray, z1: float, z2: float) -> np.ndarray:
    """2 * integral_{z1}^{z2} e^{kappa z} sin(n pi z) dz for each n."""
    k = n * np.pi

    def antiderivative(z):
        return np.exp(kappa * z) * (kappa * np.sin(k * z) - k * np.cos(k * z))

    return 2.0 * (antiderivative(z2) - antiderivative(z1)) / (kappa**2 + k**2)


def _cole_hopf_coefficients(pe: float, f_mean: float, initial: str, n: np.ndarray) -> np.ndarray:
    a, b = _steady_coefficients(pe, f_mean)
    half = 0.5 * pe
    steady = a * _sine_integral(-half, n, 0.0, 1.0) + b * _sine_integral(half, n, 0.0, 1.0)
    if initial == "mixed":
        start = _sine_integral(pe * (f_mean - 0.5), n, 0.0, 1.0)
    elif initial == "lnb":
        start = _sine_integral(half, n, 0.0, f_mean) + np.exp(pe * f_mean) * _sine_integral(
            -half, n, f_mean, 1.0
        )
    elif initial == "snb":
        start = _sine_integral(-half, n, 0.0, 1.0 - f_mean) + np.exp(-pe * (1.0 - f_mean)) * (
            _sine_integral(half, n, 1.0 - f_mean, 1.0)
        )
    else:
        raise ValueError(f"initial must be 'lnb', 'snb' or 'mixed', got {initial!r}")
    return start - steady


def _cole_hopf_psi(z, t, pe, diffusivity, f_mean, initial, modes):
    """Psi and dPsi/dz of the Cole-Hopf series (f = Psi_z / (Pe Psi)) at heights ``z``."""
    z = np.asarray(z, dtype=float)[..., None]
    n = np.arange(1, modes + 1)
    a, b = _steady_coefficients(pe, f_mean)
    c = _cole_hopf_coefficients(pe, f_mean, initial, n) * np.exp(
        -diffusivity * (n**2 * np.pi**2 + 0.25 * pe**2) * t
    )
    k = n * np.pi
    envelope = np.exp(0.5 * pe * z[..., 0])
    psi = a + b * np.exp(pe * z[..., 0]) + envelope * (c * np.sin(k * z)).sum(-1)
    dpsi = b * pe * np.exp(pe * z[..., 0]) + envelope * (
        c * (k * np.cos(k * z) + 0.5 * pe * np.sin(k * z))
    ).sum(-1)
    return psi, dpsi


@_underflow_to_zero
def cole_hopf(z, t: float, pe: float, diffusivity: float, f_mean: float, initial: str,
              modes: int = 400) -> np.ndarray:
    """Transient large fraction of the constant model at heights ``z = y / H`` and time ``t``.

    Parameters
    ----------
    z : array_like
        Heights over the layer height, in [0, 1].
    t : float
        Time (> 0 for step data; the series converges slowly at t = 0).
    pe : float
        Peclet number q H / D (<= about 100 in double precision; from an lnb start the series
        already leaves [0, 1] near the base at Pe = 100, t = 0.05 H / q).
    diffusivity : float
        D / H^2 in 1 / time.
    f_mean : float
        Mean large fraction.
    initial : {"lnb", "snb", "mixed"}
    modes : int
        Number of Fourier modes.
    """
    psi, dpsi = _cole_hopf_psi(z, t, pe, diffusivity, f_mean, initial, modes)
    return dpsi / (pe * psi)


@_underflow_to_zero
def cole_hopf_cell_averages(edges, t: float, pe: float, diffusivity: float, f_mean: float,
                            initial: str, modes: int = 400) -> np.ndarray:
    """Exact cell averages of :func:`cole_hopf` between consecutive ``edges`` (over H).

    f = Psi_z / (Pe Psi) integrates in closed form: the average over [z_1, z_2] is
    ln(Psi(z_2) / Psi(z_1)) / (Pe (z_2 - z_1)). Same parameters as :func:`cole_hopf`.
    """
    edges = np.asarray(edges, dtype=float)
    log_psi = np.log(_cole_hopf_psi(edges, t, pe, diffusivity, f_mean, initial, modes)[0])
    return np.diff(log_psi) / (pe * np.diff(edges))


def shock_centre_of_mass(tau, f_mean: float):
    """Zero-diffusion centres of mass over H from a mixed start, at tau = q t / H.

    Returns
    -------
    (ndarray, ndarray)
        y_com_L / H and y_com_S / H (complete segregation for tau >= 1).
    """
    s = np.minimum(np.asarray(tau, dtype=float), 1.0)
    g = s - 0.5 * s**2
    return 0.5 + (1.0 - f_mean) * g, 0.5 - f_mean * g


def lambda_group(scene) -> float:
    """Lambda = alpha0 r^2 / (6 c phi b tan(theta)) of a particle_force / shear_rate scene."""
    r, flow = scene.mixture.size_ratio, scene.flow
    alpha0 = particle_force_alpha0(scene.segregation, scene.mixture)
    return alpha0 * r**2 / (6.0 * scene.segregation.c * flow.phi * scene.diffusion.b * np.tan(flow.angle))


def _g_of_logit(s, r: float, k: float):
    """G(f) of the partial-fraction integral, written in the logit s = ln(f / (1 - f))."""
    log_f = -np.logaddexp(0.0, -s)
    log_1mf = -np.logaddexp(0.0, s)
    f = np.exp(log_f)
    if k == 0.0:
        last = -((r - 1.0) ** 2) * f
    else:
        last = -((k - r + 1.0) ** 2) / (k * (k + 1.0)) * np.log1p(k * f)
    return log_f - r**2 / (1.0 + k) * log_1mf + last


def _invert(target, r, k):
    """f with G(f) = target, by Newton's method in the logit s.

    dG/ds = d_mix^2 / (1 + k f) lies between 1 / (1 + k) and r^2, and G is asymptotically linear
    in s at both ends, so the iteration from s = target converges quickly and safely.
    """
    s = np.array(target, dtype=float)
    for _ in range(100):
        f = 1.0 / (1.0 + np.exp(-s))
        slope = (1.0 + (r - 1.0) * f) ** 2 / (1.0 + k * f)
        step = (_g_of_logit(s, r, k) - target) / slope
        s = s - np.clip(step, -20.0, 20.0)
        if np.max(np.abs(step)) < 1e-13 * max(1.0, np.max(np.abs(s))):
            break
    return 1.0 / (1.0 + np.exp(-s))


@functools.cache
def _gauss_legendre(nodes: int):
    return roots_legendre(nodes)


@_underflow_to_zero
def particle_force_steady(eta, lam: float, r: float, f_mean: float, k: float | None = None,
                          nodes: int = 400):
    """Steady large fraction of the particle-force model at heights ``eta = y / H`` in [0, 1).

    Parameters
    ----------
    eta : array_like
        Heights over H (below 1).
    lam : float
        Lambda (see :func:`lambda_group`), > 0.
    r : float
        Size ratio.
    f_mean : float
        Mean large fraction.
    k : float, optional
        Concentration coefficient (default r).
    nodes : int
        Gauss-Legendre nodes for the mean (the profile is smooth on [0, 1)).

    Returns
    -------
    f : ndarray
        Large fraction at ``eta``.
    y_com : (float, float)
        Centres of mass of large and small over H.
    """
    k = r if k is None else k
    x, w = _gauss_legendre(nodes)
    # substitution eta = 1 - (1 - u)^2 concentrates nodes at the surface boundary layer
    u = 0.5 * (x + 1.0)
    q_eta = 1.0 - (1.0 - u) ** 2
    q_w = 0.5 * w * 2.0 * (1.0 - u)
    depth_term = -lam * np.log1p(-q_eta)

    def mean_minus(c):
        return float(q_w @ _invert(depth_term + c, r, k)) - f_mean

    c = brentq(mean_minus, -200.0, 200.0, xtol=1e-13)
    fq = _invert(depth_term + c, r, k)
    com = (float(q_w @ (q_eta * fq)) / f_mean, float(q_w @ (q_eta * (1.0 - fq))) / (1.0 - f_mean))
    eta = np.asarray(eta, dtype=float)
    return _invert(-lam * np.log1p(-eta) + c, r, k), com


@functools.cache
def _first_zero_j_minus_third() -> float:
    from scipy.special import jv

    return brentq(lambda x: jv(-1.0 / 3.0, x), 1.0, 2.5, xtol=1e-14)


def relaxation_rate(angle: float, height: float, phi: float, rheology, d_mix: float = 1.0) -> float:
    """Slowest decay rate lambda_1 of linear perturbations of the steady no-slip flow, sqrt(g/d).

    lambda_1 = A (3 j / 4)^2 H^(-3/2) with A = mu'(I) d_mix sqrt(phi cos(theta)) / phi and j the
    first zero of J_{-1/3} (derivation in the :mod:`.momentum` docstring). The velocity
    relaxation time is 1 / lambda_1.
    """
    inertial = steady_inertial_number(rheology, angle)
    a = dmu_dI(rheology, inertial) * d_mix * np.sqrt(phi * np.cos(angle)) / phi
    return a * (0.75 * _first_zero_j_minus_third()) ** 2 / height**1.5


def bagnold_velocity(y, angle: float, height: float, phi: float, rheology, d: float = 1.0):
    """Steady monodisperse no-slip profile (2/3)(I/d) sqrt(phi cos(theta)) [H^1.5 - (H - y)^1.5]."""
    inertial = steady_inertial_number(rheology, angle)
    y = np.asarray(y, dtype=float)
    return (2.0 / 3.0) * inertial / d * np.sqrt(phi * np.cos(angle)) * (height**1.5 - (height - y) ** 1.5)


def _species_profiles(y, log_a, w, diffusivity):
    """(f, ln sum_j A_j e^{w_j y / D}) at heights y: f_i(y) = softmax_i(ln A_i + w_i y / D), (len(y), N)."""
    exponent = log_a + np.outer(y, w) / diffusivity
    top = exponent.max(axis=1, keepdims=True)
    weights = np.exp(exponent - top)
    total = weights.sum(axis=1, keepdims=True)
    return weights / total, (top + np.log(total))[:, 0]


@_underflow_to_zero
def species_steady_state(edges, velocities, diffusivity: float, fractions, nodes: int = 16) -> np.ndarray:
    """Cell averages of the steady fractions of N species with constant drift velocities.

    Zero flux, f_i (w_i - sum_j f_j w_j) = D df_i/dy for every i, gives d ln(f_i / f_j)/dy =
    (w_i - w_j) / D, so f_i = A_i e^{w_i y / D} / sum_j A_j e^{w_j y / D}. The ln A_i (the last
    fixed at 0) solve int_0^H f_i dy = fraction_i H: they minimise the convex function
    mean_y ln sum_j A_j e^{w_j y / D} - sum_i fraction_i ln A_i, by Newton's method with backtracking
    (the Hessian int f_i (delta_ij - f_j) dy is the profiles' covariance).

    Parameters
    ----------
    edges : ndarray
        Cell edges from 0 to H.
    velocities, fractions : sequence of float
        w_i and the mean fraction of every species (summing to 1).
    diffusivity : float
    nodes : int
        Gauss-Legendre nodes per cell.

    Returns
    -------
    ndarray, shape (cells, N)
    """
    edges = np.asarray(edges, dtype=float)
    w, target = np.asarray(velocities, dtype=float), np.asarray(fractions, dtype=float)
    x, weights = _gauss_legendre(nodes)
    half = 0.5 * np.diff(edges)
    y = (0.5 * (edges[1:] + edges[:-1]))[:, None] + half[:, None] * x  # (cells, nodes)
    quad = (half[:, None] * weights).ravel() / (edges[-1] - edges[0])  # mean over the layer
    y_all = y.ravel()

    def dual(log_a):  # convex in ln A; its gradient is the mean of f minus the target
        f, log_total = _species_profiles(y_all, log_a, w, diffusivity)
        return quad @ log_total - log_a @ target, f

    log_a = np.log(target)
    value, f = dual(log_a)
    for _ in range(200):
        mean = quad @ f
        residual = (mean - target)[:-1]
        if np.max(np.abs(residual)) < 1e-14:  # (the quadrature's round-off is ~1e-16)
            break
        covariance = np.diag(mean) - (f * quad[:, None]).T @ f
        step = np.append(np.linalg.solve(covariance[:-1, :-1], residual), 0.0)
        scale = 1.0
        while True:  # far from the optimum, backtrack until the dual decreases (then Newton converges)
            trial, f_trial = dual(log_a - scale * step)
            if trial <= value or np.max(np.abs(residual)) < 1e-6 or scale < 1e-12:
                break
            scale *= 0.5
        log_a, value, f = log_a - scale * step, trial, f_trial
    else:
        raise RuntimeError("species_steady_state: the inventories did not converge")
    f = _species_profiles(y_all, log_a, w, diffusivity)[0].reshape(*y.shape, w.size)
    return np.einsum("cnk,n->ck", f, weights) / 2.0

