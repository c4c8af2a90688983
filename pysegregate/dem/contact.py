"""Linear spring-dashpot contacts: contact time, restitution, and the LAMMPS pair commands.

For a Hookean normal spring kn with viscous damping on a pair of effective mass m_eff, the
restitution e and the damping are linked by (LAMMPS granular ``damping coeff_restitution``;
the damped oscillator, e.g. Schwager & Poeschel, Phys. Rev. E 57, 650, 1998)

    zeta = -ln e / sqrt(pi^2 + ln^2 e),   gamma_n = 2 zeta sqrt(kn / m_eff),

and a collision lasts t_c = pi / sqrt(kn / m_eff - gamma_n^2 / 4). m_eff is the reduced mass
m_i m_j / (m_i + m_j) of two moving grains, and the moving grain's own mass against a frozen base
grain (LAMMPS granular pair styles treat a grain of a ``fix freeze`` group as infinitely heavy).

Three models render these contacts (``dem.contact.model``):

* ``granular``: ``pair_style granular`` with ``damping coeff_restitution`` applies the relation
  per contact, so e is the same for every pair.
* ``hooke_pairwise``: ``pair_style hybrid`` of one ``gran/hooke/history`` per type pair, each with
  the gamma_n of its own m_eff: the same e for every pair. N species have N (N + 1) / 2 pairs
  among themselves and N with the base.
* ``hooke_history`` (legacy): one ``gran/hooke/history`` with the gamma_n of the lightest pair for
  all pairs, so its restitution drifts with the pair masses (:func:`hooke_restitution`).

The pairs are named after the species (``small-large``, ``small-base``); grain masses are
m_i = rho_i d_i^3 in units of a grain of the first species' density with diameter 1.
"""

from __future__ import annotations

import math

from pysegregate.dem.bed import base_type

__all__ = [
    "type_pairs",
    "damping_rate",
    "contact_time",
    "hooke_restitution",
    "pair_masses",
    "pair_damping",
    "pair_commands",
    "pair_style_after_restart",
]

def type_pairs(mixture) -> dict[str, tuple[int, int]]:
    """LAMMPS atom types of every contact pair, by name: the species pairs (i <= j, in the species
    order), then each species with the base (base-base contacts are never computed: the base is
    frozen)."""
    names, base = mixture.names, base_type(len(mixture.names))
    pairs = {f"{names[i]}-{names[j]}": (i + 1, j + 1) for i in range(len(names)) for j in range(i, len(names))}
    pairs.update({f"{name}-base": (i + 1, base) for i, name in enumerate(names)})
    return pairs


def damping_rate(kn: float, m_eff: float, restitution: float) -> float:
    """Damping rate gamma_n (per unit effective mass) that gives ``restitution`` for ``m_eff``."""
    log_e = math.log(restitution)
    return -2 * log_e * math.sqrt(kn / m_eff) / math.sqrt(math.pi**2 + log_e**2)


def contact_time(kn: float, m_eff: float, restitution: float) -> float:
    """Duration of a binary collision in sqrt(d/g) for restitution held at ``restitution``."""
    gamma = damping_rate(kn, m_eff, restitution)
    return math.pi / math.sqrt(kn / m_eff - gamma**2 / 4)


def hooke_restitution(kn: float, gamma_n: float, m_eff: float) -> float:
    """Restitution of a pair of effective mass ``m_eff`` under one global damping rate ``gamma_n``."""
    omega = math.sqrt(kn / m_eff - gamma_n**2 / 4)
    return math.exp(-gamma_n * math.pi / (2 * omega))


def pair_masses(mixture) -> dict[str, float]:
    """Effective masses of the pairs of :func:`type_pairs` (the base frozen: the grain's own mass)."""
    mass = [s.density * s.diameter**3 for s in mixture.species]
    out = {}
    for pair, (i, j) in type_pairs(mixture).items():
        a = mass[i - 1]
        if j > len(mass):
            out[pair] = a
        else:
            b = mass[j - 1]
            out[pair] = a / 2 if i == j else a * b / (a + b)
    return out


def pair_damping(contact, mixture) -> dict[str, dict[str, float]]:
    """Effective mass, damping rate gamma_n and restitution of every pair under ``contact``.

    ``granular`` and ``hooke_pairwise`` give every pair the damping of its own m_eff;
    ``hooke_history`` gives every pair the damping rate of the lightest pair.
    """
    kn, e = contact.kn, contact.restitution
    masses = pair_masses(mixture)
    shared = damping_rate(kn, min(masses.values()), e) if contact.model == "hooke_history" else None
    out = {}
    for pair, m_eff in masses.items():
        gamma_n = damping_rate(kn, m_eff, e) if shared is None else shared
        out[pair] = {"m_eff": m_eff, "gamma_n": gamma_n, "restitution": hooke_restitution(kn, gamma_n, m_eff)}
    return out


def _hooke_args(contact, gamma_n: float) -> str:
    """Arguments of one ``gran/hooke/history`` style: kn kt gamma_n gamma_t friction dampflag."""
    kn, x_gamma_t = contact.kn, contact.tangential_damping
    dampflag = int(x_gamma_t > 0)
    gamma_t = x_gamma_t * gamma_n if dampflag else 0.0
    kt = contact.kt_ratio * kn
    return f"{kn:.10g} {kt:.10g} {gamma_n:.10g} {gamma_t:.10g} {contact.friction:.10g} {dampflag}"


def pair_commands(contact, mixture) -> tuple[str, str]:
    """The ``pair_style`` and ``pair_coeff`` commands of a scene's ``dem.contact`` section.

    Parameters
    ----------
    contact : Contact
        The ``dem.contact`` section: ``model`` (``granular``, ``hooke_pairwise`` or
        ``hooke_history``), ``kn``, ``kt_ratio``, ``restitution``, ``friction``, ``tangential_damping``.
    mixture : Mixture
        The species (their masses set the pair damping).

    Returns
    -------
    (str, str)
        The ``pair_style`` command and the ``pair_coeff`` command(s), one per line.
    """
    kn, e, mu = contact.kn, contact.restitution, contact.friction
    if contact.model == "granular":
        kt = contact.kt_ratio * kn
        return (
            "pair_style      granular",
            f"pair_coeff      * * hooke {kn:.10g} {e:.10g} tangential linear_history {kt:.10g} "
            f"{contact.tangential_damping:.10g} {mu:.10g} damping coeff_restitution",
        )
    damping = pair_damping(contact, mixture)
    if contact.model == "hooke_history":
        gamma_n = next(iter(damping.values()))["gamma_n"]
        return f"pair_style      gran/hooke/history {_hooke_args(contact, gamma_n)}", "pair_coeff      * *"
    styles = [f"gran/hooke/history {_hooke_args(contact, d['gamma_n'])}" for d in damping.values()]
    coeffs = [
        f"pair_coeff      {i} {j} gran/hooke/history {k}  # {pair}"
        for k, (pair, (i, j)) in enumerate(type_pairs(mixture).items(), start=1)
    ]
    base = base_type(len(mixture.names))
    return (
        "pair_style      hybrid &\n" + " &\n".join(f"                {s}" for s in styles),
        "\n".join([*coeffs, f"pair_coeff      {base} {base} none  # base-base: both frozen"]),
    )


def pair_style_after_restart(contact, mixture) -> str:
    """The ``pair_style`` line of an input that continues from a restart file.

    A restart file keeps the pair style, and the granular styles keep their contact history in
    fixes named after the pair style instance. Re-issuing ``pair_style granular`` or
    ``gran/hooke/history`` only updates the settings of the instance read from the file, but
    re-issuing ``pair_style hybrid`` replaces its sub-styles by new instances, whose empty history
    would change the trajectory. So ``hooke_pairwise`` keeps the hybrid of the restart file (only
    its ``pair_coeff`` commands must be given again), the other models re-issue their style.
    """
    if contact.model == "hooke_pairwise":
        return "# pair_style hybrid kept from the restart file: re-issuing it would discard the contact history"
    return pair_commands(contact, mixture)[0]
