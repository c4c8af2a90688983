"""Linear spring-dashpot contacts: contact time, restitution, and the LAMMPS pair commands.

For a Hookean normal spring kn with viscous damping on a pair of effective mass m_eff, the
restitution e and the damping are linked by (LAMMPS granular ``damping coeff_restitution``)

    eta_n = sqrt(4 m_eff kn / (1 + (pi / ln e)^2)),   gamma_n = eta_n / m_eff,

and a collision lasts t_c = pi / sqrt(kn / m_eff - gamma_n^2 / 4). ``pair_style granular`` with
``damping coeff_restitution`` applies the first relation per contact, so e is the same for every
pair; the legacy ``gran/hooke/history`` style takes one gamma_n for all pairs, chosen here for the
small-small pair, so its restitution drifts with the pair masses (:func:`hooke_restitution`).
"""

from __future__ import annotations

import math

__all__ = [
    "damping_rate",
    "contact_time",
    "hooke_restitution",
    "pair_masses",
    "pair_commands",
]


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


def pair_masses(size_ratio: float) -> dict[str, float]:
    """Effective masses of the small-small, small-large and large-large pairs (m_small = 1)."""
    m_large = size_ratio**3
    return {
        "small-small": 0.5,
        "small-large": m_large / (1 + m_large),
        "large-large": m_large / 2,
    }


def pair_commands(contact: dict) -> tuple[str, str]:
    """The ``pair_style`` and ``pair_coeff`` commands of a scene's ``dem.contact`` section.

    Parameters
    ----------
    contact : dict
        ``model`` (``granular`` or ``hooke_history``), ``kn``, ``kt_ratio``, ``restitution``,
        ``friction``, ``tangential_damping``.

    Returns
    -------
    (str, str)
    """
    kn, e, mu = contact["kn"], contact["restitution"], contact["friction"]
    kt = contact["kt_ratio"] * kn
    x_gamma_t = contact["tangential_damping"]
    if contact["model"] == "granular":
        return (
            "pair_style      granular",
            f"pair_coeff      * * hooke {kn:.10g} {e:.10g} tangential linear_history {kt:.10g} "
            f"{x_gamma_t:.10g} {mu:.10g} damping coeff_restitution",
        )
    gamma_n = damping_rate(kn, pair_masses(1.0)["small-small"], e)
    dampflag = int(x_gamma_t > 0)
    gamma_t = x_gamma_t * gamma_n if dampflag else 0.0
    return (
        f"pair_style      gran/hooke/history {kn:.10g} {kt:.10g} {gamma_n:.10g} {gamma_t:.10g} {mu:.10g} {dampflag}",
        "pair_coeff      * *",
    )
