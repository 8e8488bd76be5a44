r"""Independent closed-form reference dynamics of the paper's two examples, for the tests.

This module is the tests' independent reference: plain numpy, hand-written from the paper
(Mobayen, Alattas, Assawinchaichote, IEEE TCAS-I 68(10), 2021), with no pinocchio and no
``tsmc`` import, so that a test comparing ``tsmc`` (or Pinocchio on the shipped URDFs) against
it compares two implementations that share nothing but the paper.

* Example 1, eq. 41 and Appendix 1: the three-link arm with motors. Two versions are kept side
  by side, entry by entry in the paper's layout, so a reader can compare them line by line:

  - :func:`appendix1_corrected`: the entries :math:`b_{ij}, h_{ij}, g_i` as the Lagrangian
    gives them (``tests/test_reference_dynamics.py`` derives them with sympy and checks this
    function against that derivation). :math:`H_0` is the Christoffel-symbol matrix, so
    :math:`H_0 \dot q` is the Coriolis/centrifugal vector.
  - :func:`appendix1_printed`: the entries exactly as printed, typos included
    (``docs/errata.md`` lists the typos).

* Example 2, eq. 42: the rotary inverted pendulum, split into its rigid-body part
  (:func:`eq42`) and its non-rigid-body terms (:func:`eq42_passive`).

Notation follows Appendix 1: :math:`c_1 = \cos q_1`, :math:`s_{23} = \sin(q_2 + q_3)`, etc.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

PAPER_3DOF: dict[str, float] = dict(
    l1=0.5,
    l2=0.5,
    l3=0.5,
    a1=1.0,
    a2=1.0,
    m_l1=10.0,
    m_l2=10.0,
    m_l3=10.0,
    m_m1=1.0,
    m_m2=1.0,
    m_m3=1.0,
    I_l1=1.0,
    I_l2=1.0,
    I_l3=1.0,
    I_m1=0.01,
    I_m2=0.01,
    I_m3=0.01,
    k_r1=1.0,
    k_r2=1.0,
    k_r3=1.0,
    g=9.81,
)
"""Example 1's parameters as printed in the paper (Sect. IV, Example 1), SI units.

``l_i``: distance of link i's centre of mass from joint i; ``a_i``: length of link i;
``m_l_i``, ``I_l_i``: mass of link i and its inertia about its centre of mass; ``m_m_i``,
``I_m_i``: mass and spin inertia of rotor i; ``k_r_i``: gear ratio of motor i; ``g``: gravity.
"""

PAPER_PENDULUM: dict[str, float] = dict(
    A=3.291, B=0.125, C=0.237, D=6.052, E=0.0132, F=14.283, G=14.283, H=1.72, I=6.38
)
"""Example 2's constants :math:`A_p, \\dots, I_p` of eq. 42 as printed (subscript p dropped)."""

Array = np.ndarray


def _trig(q: Array) -> dict[str, float]:
    """Appendix 1's shorthand: ``c1 = cos q1``, ``s23 = sin(q2 + q3)``, ``c123``, ..."""
    q1, q2, q3 = (float(v) for v in q)
    return dict(
        c1=np.cos(q1),
        s1=np.sin(q1),
        c2=np.cos(q2),
        s2=np.sin(q2),
        c3=np.cos(q3),
        s3=np.sin(q3),
        c23=np.cos(q2 + q3),
        s23=np.sin(q2 + q3),
        c12=np.cos(q1 + q2),
        c123=np.cos(q1 + q2 + q3),
    )


def appendix1_corrected(
    q: Array, dq: Array, p: Mapping[str, float] = PAPER_3DOF
) -> tuple[Array, Array, Array]:
    r"""Appendix 1's :math:`B_0(q)`, :math:`H_0(q, \dot q)`, :math:`G_0(q)`, corrected.

    The entries are the paper's, entry by entry, with its typos fixed (``docs/errata.md``);
    every one of them is what the Lagrangian of the planar three-link arm with motors gives.
    General per-joint gear ratios :math:`k_{r_i}` are kept: the :math:`k_{r_i} I_{m_i}` cross
    terms in :math:`b_{12}, b_{13}, b_{23}` are correct, not typos.

    Args:
        q: joint positions ``[q1, q2, q3]`` [rad].
        dq: joint velocities [rad/s].
        p: parameters, with the keys of :data:`PAPER_3DOF`.

    Returns:
        ``(B, C, G)``: the 3x3 inertia matrix, the 3x3 Christoffel-symbol Coriolis matrix
        (``C @ dq`` is the Coriolis/centrifugal torque) and the gravity torque (3,).
    """
    t = _trig(q)
    c1, c2, c3, c23, c12, c123 = t["c1"], t["c2"], t["c3"], t["c23"], t["c12"], t["c123"]
    s2, s3, s23 = t["s2"], t["s3"], t["s23"]
    dq1, dq2, dq3 = (float(v) for v in dq)
    l1, l2, l3, a1, a2, g = p["l1"], p["l2"], p["l3"], p["a1"], p["a2"], p["g"]
    m_l1, m_l2, m_l3 = p["m_l1"], p["m_l2"], p["m_l3"]
    m_m2, m_m3 = p["m_m2"], p["m_m3"]  # rotor 1 sits on the fixed base: m_m1 never moves
    I_l1, I_l2, I_l3 = p["I_l1"], p["I_l2"], p["I_l3"]
    I_m1, I_m2, I_m3 = p["I_m1"], p["I_m2"], p["I_m3"]
    k_r1, k_r2, k_r3 = p["k_r1"], p["k_r2"], p["k_r3"]

    b11 = (
        I_l1 + m_l1 * l1**2 + k_r1**2 * I_m1 + I_l2 + m_m2 * a1**2 + I_m2
        + m_l2 * (a1**2 + l2**2 + 2 * a1 * l2 * c2) + I_l3
        + I_m3 + m_m3 * (a1**2 + a2**2 + 2 * a1 * a2 * c2)  # printed: c1
        + m_l3 * (a1**2 + a2**2 + l3**2 + 2 * a1 * a2 * c2 + 2 * a1 * l3 * c23
                  + 2 * a2 * l3 * c3)
    )  # fmt: skip
    b22 = (
        I_l2 + I_l3 + k_r2**2 * I_m2 + I_m3 + m_m3 * a2**2 + m_l2 * l2**2
        + m_l3 * (a2**2 + l3**2 + 2 * a2 * l3 * c3)
    )  # fmt: skip
    b33 = I_l3 + k_r3**2 * I_m3 + m_l3 * l3**2
    b12 = (
        I_l2 + I_l3 + k_r2 * I_m2 + I_m3 + m_m3 * (a2**2 + a1 * a2 * c2)
        + m_l2 * (l2**2 + a1 * l2 * c2)
        + m_l3 * (a2**2 + l3**2 + a1 * a2 * c2 + a1 * l3 * c23 + 2 * a2 * l3 * c3)
    )  # fmt: skip
    b13 = I_l3 + k_r3 * I_m3 + m_l3 * (l3**2 + a1 * l3 * c23 + a2 * l3 * c3)
    b23 = I_l3 + k_r3 * I_m3 + m_l3 * (l3**2 + a2 * l3 * c3)

    h11 = (
        - (m_m3 * a1 * a2 * s2) * dq2  # printed: - m_m3 a1 a2 s1 qdot1
        - (m_l2 * a1 * l2 * s2 + m_l3 * a1 * a2 * s2 + m_l3 * a1 * l3 * s23) * dq2  # printed m_l2 +
        - (m_l3 * a1 * l3 * s23 + m_l3 * a2 * l3 * s3) * dq3
    )  # fmt: skip
    h22 = -(m_l3 * a2 * l3 * s3) * dq3
    h33 = 0.0  # printed: -(m_l3 a1 a2 s2) qdot2 - (m_l3 a2 l3 s3) qdot3
    h12 = (
        - (m_l2 * a1 * l2 * s2 + m_l3 * a1 * a2 * s2 + m_l3 * a1 * l3 * s23
           + m_m3 * a1 * a2 * s2) * dq1  # printed without the m_m3 term
        - (m_l3 * a1 * l3 * s23 + m_l3 * a2 * l3 * s3) * dq3
        - (m_l3 * a1 * a2 * s2 + m_l3 * a1 * l3 * s23 + m_m3 * a1 * a2 * s2
           + m_l2 * a1 * l2 * s2) * dq2
    )  # fmt: skip
    h13 = (
        - (m_l3 * a1 * l3 * s23 + m_l3 * a2 * l3 * s3) * dq1
        - (m_l3 * a1 * l3 * s23 + m_l3 * a2 * l3 * s3) * dq2
        - (m_l3 * a2 * l3 * s3 + m_l3 * a1 * l3 * s23) * dq3  # printed: a2 l3 s2
    )  # fmt: skip
    h21 = (
        (m_l2 * a1 * l2 * s2 + m_l3 * a1 * a2 * s2 + m_l3 * a1 * l3 * s23
         + m_m3 * a1 * a2 * s2) * dq1  # printed without the m_m3 term
        - (m_l3 * a2 * l3 * s3) * dq3
    )  # fmt: skip
    h23 = -(m_l3 * a2 * l3 * s3) * dq1 - (m_l3 * a2 * l3 * s3) * dq2 - (m_l3 * a2 * l3 * s3) * dq3
    h31 = (m_l3 * a1 * l3 * s23 + m_l3 * a2 * l3 * s3) * dq1 + (m_l3 * a2 * l3 * s3) * dq2
    h32 = (m_l3 * a2 * l3 * s3) * dq1 + (m_l3 * a2 * l3 * s3) * dq2  # printed: - (..) qdot3

    g1 = (
        (m_l1 * l1 + m_l2 * a1 + m_m2 * a1 + m_l3 * a1 + m_m3 * a1) * g * c1  # printed: I_1
        + (m_l2 * l2 + m_l3 * a2 + m_m3 * a2) * g * c12  # printed: I_2
        + m_l3 * l3 * g * c123
    )  # fmt: skip
    g2 = (m_l2 * l2 + m_l3 * a2 + m_m3 * a2) * g * c12 + m_l3 * l3 * g * c123
    g3 = m_l3 * l3 * g * c123

    B = np.array([[b11, b12, b13], [b12, b22, b23], [b13, b23, b33]])
    C = np.array([[h11, h12, h13], [h21, h22, h23], [h31, h32, h33]])
    return B, C, np.array([g1, g2, g3])


def appendix1_printed(
    q: Array, dq: Array, p: Mapping[str, float] = PAPER_3DOF
) -> tuple[Array, Array, Array]:
    r"""Appendix 1's :math:`B_0, H_0, G_0` exactly as printed, typos included.

    Read literally: ``c_1`` in :math:`b_{11}`'s :math:`m_{m_3}` term, the sum
    ``m_l2 + a1 l2 s2`` in :math:`h_{11}`, and :math:`g_1`'s "I_1", "I_2" taken as the link
    inertias :math:`I_{l_1}, I_{l_2}`. :math:`b_{21}, b_{31}, b_{32}` are printed as equal to
    :math:`b_{12}, b_{13}, b_{23}`. Kept so that the tests can show which entries differ.

    Args:
        q: joint positions ``[q1, q2, q3]`` [rad].
        dq: joint velocities [rad/s].
        p: parameters, with the keys of :data:`PAPER_3DOF`.

    Returns:
        ``(B, C, G)`` as printed: inertia matrix, :math:`H_0` matrix, gravity torque.
    """
    t = _trig(q)
    c1, c2, c3, c23, c12, c123 = t["c1"], t["c2"], t["c3"], t["c23"], t["c12"], t["c123"]
    s1, s2, s3, s23 = t["s1"], t["s2"], t["s3"], t["s23"]
    dq1, dq2, dq3 = (float(v) for v in dq)
    l1, l2, l3, a1, a2, g = p["l1"], p["l2"], p["l3"], p["a1"], p["a2"], p["g"]
    m_l1, m_l2, m_l3 = p["m_l1"], p["m_l2"], p["m_l3"]
    m_m2, m_m3 = p["m_m2"], p["m_m3"]
    I_l1, I_l2, I_l3 = p["I_l1"], p["I_l2"], p["I_l3"]
    I_m1, I_m2, I_m3 = p["I_m1"], p["I_m2"], p["I_m3"]
    k_r1, k_r2, k_r3 = p["k_r1"], p["k_r2"], p["k_r3"]
    I_1, I_2 = I_l1, I_l2  # g1's "I_1", "I_2", read literally

    b11 = (
        I_l1 + m_l1 * l1**2 + k_r1**2 * I_m1 + I_l2 + m_m2 * a1**2 + I_m2
        + m_l2 * (a1**2 + l2**2 + 2 * a1 * l2 * c2) + I_l3
        + I_m3 + m_m3 * (a1**2 + a2**2 + 2 * a1 * a2 * c1)
        + m_l3 * (a1**2 + a2**2 + l3**2 + 2 * a1 * a2 * c2 + 2 * a1 * l3 * c23
                  + 2 * a2 * l3 * c3)
    )  # fmt: skip
    b22 = (
        I_l2 + I_l3 + k_r2**2 * I_m2 + I_m3 + m_m3 * a2**2 + m_l2 * l2**2
        + m_l3 * (a2**2 + l3**2 + 2 * a2 * l3 * c3)
    )  # fmt: skip
    b33 = I_l3 + k_r3**2 * I_m3 + m_l3 * l3**2
    b12 = (
        I_l2 + I_l3 + k_r2 * I_m2 + I_m3 + m_m3 * (a2**2 + a1 * a2 * c2)
        + m_l2 * (l2**2 + a1 * l2 * c2)
        + m_l3 * (a2**2 + l3**2 + a1 * a2 * c2 + a1 * l3 * c23 + 2 * a2 * l3 * c3)
    )  # fmt: skip
    b13 = I_l3 + k_r3 * I_m3 + m_l3 * (l3**2 + a1 * l3 * c23 + a2 * l3 * c3)
    b23 = I_l3 + k_r3 * I_m3 + m_l3 * (l3**2 + a2 * l3 * c3)

    h11 = (
        - m_m3 * a1 * a2 * s1 * dq1
        - (m_l2 + a1 * l2 * s2 + m_l3 * a1 * a2 * s2 + m_l3 * a1 * l3 * s23) * dq2
        - (m_l3 * a1 * l3 * s23 + m_l3 * a2 * l3 * s3) * dq3
    )  # fmt: skip
    h22 = -(m_l3 * a2 * l3 * s3) * dq3
    h33 = -(m_l3 * a1 * a2 * s2) * dq2 - (m_l3 * a2 * l3 * s3) * dq3
    h12 = (
        - (m_l2 * a1 * l2 * s2 + m_l3 * a1 * a2 * s2 + m_l3 * a1 * l3 * s23) * dq1
        - (m_l3 * a1 * l3 * s23 + m_l3 * a2 * l3 * s3) * dq3
        - (m_l3 * a1 * a2 * s2 + m_l3 * a1 * l3 * s23 + m_m3 * a1 * a2 * s2
           + m_l2 * a1 * l2 * s2) * dq2
    )  # fmt: skip
    h13 = (
        - (m_l3 * a1 * l3 * s23 + m_l3 * a2 * l3 * s3) * dq1
        - (m_l3 * a1 * l3 * s23 + m_l3 * a2 * l3 * s3) * dq2
        - (m_l3 * a2 * l3 * s2 + m_l3 * a1 * l3 * s23) * dq3
    )  # fmt: skip
    h21 = (
        (m_l2 * a1 * l2 * s2 + m_l3 * a1 * a2 * s2 + m_l3 * a1 * l3 * s23) * dq1
        - (m_l3 * a2 * l3 * s3) * dq3
    )  # fmt: skip
    h23 = -(m_l3 * a2 * l3 * s3) * dq1 - (m_l3 * a2 * l3 * s3) * dq2 - (m_l3 * a2 * l3 * s3) * dq3
    h31 = (m_l3 * a1 * l3 * s23 + m_l3 * a2 * l3 * s3) * dq1 + (m_l3 * a2 * l3 * s3) * dq2
    h32 = (m_l3 * a2 * l3 * s3) * dq1 + (m_l3 * a2 * l3 * s3) * dq2 - (m_l3 * a2 * l3 * s3) * dq3

    g1 = (
        (m_l1 * I_1 + m_l2 * a1 + m_m2 * a1 + m_l3 * a1 + m_m3 * a1) * g * c1
        + (m_l2 * I_2 + m_l3 * a2 + m_m3 * a2) * g * c12
        + m_l3 * l3 * g * c123
    )  # fmt: skip
    g2 = (m_l2 * l2 + m_l3 * a2 + m_m3 * a2) * g * c12 + m_l3 * l3 * g * c123
    g3 = m_l3 * l3 * g * c123

    B = np.array([[b11, b12, b13], [b12, b22, b23], [b13, b23, b33]])
    C = np.array([[h11, h12, h13], [h21, h22, h23], [h31, h32, h33]])
    return B, C, np.array([g1, g2, g3])


def eq42(
    q: Array, dq: Array, P: Mapping[str, float] = PAPER_PENDULUM
) -> tuple[Array, Array, Array]:
    r"""Rigid-body part of eq. 42, the rotary inverted pendulum.

    ``q = [theta_a, alpha_p]`` (arm, pendulum), with :math:`\alpha_p = 0` upright (eq. 42's
    own convention: its gravity term :math:`-D_p \sin\alpha_p` is destabilising at 0).

    Args:
        q: ``[theta_a, alpha_p]`` [rad].
        dq: ``[theta_a_dot, alpha_p_dot]`` [rad/s].
        P: constants with the keys of :data:`PAPER_PENDULUM` (only ``A``-``D`` are used).

    Returns:
        ``(M, c, g)``: the 2x2 inertia matrix, the Coriolis/centrifugal vector (2,) and the
        gravity vector (2,), so that eq. 42 reads
        :math:`M \ddot q + c + g + \text{eq42\_passive} = [I_p u, 0]`.
    """
    a = float(q[1])
    thd, ad = (float(v) for v in dq)
    A, B, C, D = P["A"], P["B"], P["C"], P["D"]
    M = np.array([[A + B * np.sin(a) ** 2, C * np.cos(a)], [C * np.cos(a), B]])
    c = np.array(
        [
            B * np.sin(2 * a) * ad * thd - C * np.sin(a) * ad**2,
            -0.5 * B * np.sin(2 * a) * thd**2,
        ]
    )
    g = np.array([0.0, -D * np.sin(a)])
    return M, c, g


def eq42_passive(q: Array, dq: Array, P: Mapping[str, float] = PAPER_PENDULUM) -> Array:
    r"""Non-rigid-body terms of eq. 42: arm friction and spring, pendulum damping.

    Args:
        q: ``[theta_a, alpha_p]`` [rad].
        dq: ``[theta_a_dot, alpha_p_dot]`` [rad/s].
        P: constants with the keys of :data:`PAPER_PENDULUM` (``E``-``H`` are used).

    Returns:
        :math:`[F_p \dot\theta_a + G_p \operatorname{sgn}(\dot\theta_a) + H_p \theta_a,\;
        E_p \dot\alpha_p]`, with :math:`\operatorname{sgn}(0) = 0`.
    """
    th = float(q[0])
    thd, ad = (float(v) for v in dq)
    return np.array([P["F"] * thd + P["G"] * float(np.sign(thd)) + P["H"] * th, P["E"] * ad])
