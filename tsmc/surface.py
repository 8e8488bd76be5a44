r"""The sliding surface of eq. (4).

.. math:: s = \dot e + \lambda e, \qquad e = q \ominus q_d, \quad \dot e = \dot q - \dot q_d

On the surface (:math:`s = 0`) the error decays as :math:`e(t) = e(t_r)\,e^{-\lambda (t - t_r)}`,
so λ sets the bandwidth of the sliding motion. ``e`` is Pinocchio's ``difference`` (it stays
right for continuous joints, where ``q - q_d`` would not even have the right size).
"""

from __future__ import annotations

import numpy as np

__all__ = ["LinearSurface"]


class LinearSurface:
    r"""The proportional-derivative surface :math:`s = \dot e + \lambda e` (eq. 4).

    Args:
        lam: λ of eq. (4), per output coordinate, > 0 [1/s].
    """

    def __init__(self, lam: np.ndarray) -> None:
        self.lam = lam

    def __call__(self, e: np.ndarray, de: np.ndarray, out: np.ndarray) -> np.ndarray:
        r"""Write :math:`s = \dot e + \lambda e` into ``out`` and return it."""
        np.multiply(self.lam, e, out=out)
        out += de
        return out

    def damping_term(self, de: np.ndarray, dq: np.ndarray, printed: bool, out: np.ndarray):
        r"""The :math:`\lambda \dot e` term that cancels :math:`\lambda \dot e` in :math:`\dot s`.

        With ``printed=True`` it is :math:`\lambda \dot q` as printed in eqs. (7), (17), (24)
        and (34) — a typo (see docs/errata.md): then :math:`\dot s` keeps
        :math:`-\lambda \dot q_d`, a disturbance the proofs do not account for.
        """
        np.multiply(self.lam, dq if printed else de, out=out)
        return out
