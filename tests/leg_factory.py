"""Legs for tests: random valid legs and coefficient twins built from the two-point moment
structure (independently of limbtwin's optimiser and family code)."""

from __future__ import annotations

import math

import numpy as np

from limbtwin.leg import Leg

SYS_H = Leg(m1a=4.0, l1a=0.2, m1b=3.5, l1b=0.2, l1=0.6, m2a=2.0, l2a=0.1, m2b=1.5, l2b=0.2, l2=0.5)


def random_leg(rng: np.random.Generator) -> Leg:
    l1 = rng.uniform(0.3, 0.7)
    l2 = rng.uniform(0.3, 0.7)
    l1a = rng.uniform(0.05, 0.6) * l1
    l1b = rng.uniform(0.05, 0.95) * (l1 - l1a)
    l2a = rng.uniform(0.05, 0.6) * l2
    l2b = rng.uniform(0.05, 0.95) * (l2 - l2a)
    m1a, m1b, m2a, m2b = rng.uniform(0.2, 6.0, size=4)
    return Leg(m1a=m1a, l1a=l1a, m1b=m1b, l1b=l1b, l1=l1, m2a=m2a, l2a=l2a, m2b=m2b, l2b=l2b, l2=l2)


def two_point(
    mass: float, first: float, second: float, inner: float
) -> tuple[float, float, float, float]:
    """Masses and positions (m_in, r_in, m_out, r_out) of two points with the given mass,
    first and second moment about the joint, the inner one placed at ``inner``.

    From m_in + m_out = mass, m_in r_in + m_out r_out = first, m_in r_in^2 + m_out r_out^2 = second.
    """
    lever = first - inner * mass
    if lever <= 0:
        raise ValueError("inner point must lie proximal to the centre of mass")
    outer = (second - inner * first) / lever
    m_out = lever / (outer - inner)
    return mass - m_out, inner, m_out, outer


def twin(
    leg: Leg,
    *,
    thigh_inner: float,
    shank_inner: float,
    shank_mass: float | None = None,
    thigh_mass: float | None = None,
) -> Leg:
    """A leg with the same link lengths and the same a, b, d, e, f, h as ``leg``.

    With ``shank_mass`` and ``thigh_mass`` left at None, k and s are kept too (full twin).
    """
    l1, l2 = leg.l1, leg.l2
    s = leg.shank_mass
    d = leg.m2a * leg.l2a + leg.m2b * (leg.l2a + leg.l2b)
    a = leg.m2a * leg.l2a**2 + leg.m2b * (leg.l2a + leg.l2b) ** 2
    thigh_first = leg.m1a * leg.l1a + leg.m1b * (leg.l1a + leg.l1b)
    thigh_second = leg.m1a * leg.l1a**2 + leg.m1b * (leg.l1a + leg.l1b) ** 2
    new_s = s if shank_mass is None else shank_mass
    # e and f fixed: the thigh absorbs the change of shank mass at the knee.
    new_thigh_first = thigh_first + (s - new_s) * l1
    new_thigh_second = thigh_second + (s - new_s) * l1**2
    new_thigh_mass = leg.thigh_mass if thigh_mass is None else thigh_mass
    m2a, l2a, m2b, r2b = two_point(new_s, d, a, shank_inner)
    m1a, l1a, m1b, r1b = two_point(new_thigh_mass, new_thigh_first, new_thigh_second, thigh_inner)
    values = dict(
        m1a=m1a,
        l1a=l1a,
        m1b=m1b,
        l1b=r1b - l1a,
        l1=l1,
        m2a=m2a,
        l2a=l2a,
        m2b=m2b,
        l2b=r2b - l2a,
        l2=l2,
    )
    for name, value in values.items():
        if not math.isfinite(value) or value < 0:
            raise ValueError(f"twin not realisable: {name} = {value}")
    return Leg(**values)
