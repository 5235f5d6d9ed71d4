"""Contact friction of the trial world, one rule that every backend realises with its own mechanism.

Engines combine two surfaces' friction coefficients differently (MuJoCo: the larger, PyBullet: the product, PhysX:
the mean); left alone, the same gripper and object would grip 25 % harder in one engine than in another.
"""

from __future__ import annotations

TABLE_FRICTION = 0.8
RULE = "μ_pair = μ_a·μ_b (table 0.8)"


def pair_friction(mu_a: float, mu_b: float) -> float:
    """Coulomb friction of a contact between surfaces with coefficients ``mu_a`` and ``mu_b``."""
    return mu_a * mu_b


# Torsional friction between the hand and the object: a contact resists turning about its normal with up to this
# many newton-metres per newton of normal force (m). MuJoCo's condim-4 contacts (torsional coefficient), PyBullet's
# spinning friction and PhysX's minimum torsional patch radius realise it; the dataset's soft-finger ε assumes it
# (``LabelSettings.torsion``). Before issue 11 only MuJoCo had it.
TORSIONAL_FRICTION_M = 0.005


# Gravity in every backend's world (m/s², along -z).
GRAVITY_M_S2 = 9.81


def object_friction_for(pair_mu: float, gripper_mu: float) -> float:
    """The object's coefficient that gives a hand-object contact ``pair_mu`` under ``pair_friction``."""
    return pair_mu / gripper_mu
