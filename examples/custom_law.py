"""A law of your own: a smooth tanh reaching term, simulated beside the boundary-layer baseline.

Run: ``python examples/custom_law.py``. Subclasses :class:`tsmc.ReachingTerm` with
ρ(s) = K tanh(s/φ) (the same K and φ as the ``boundary_layer`` baseline, K sat(s/φ)), composes
it with the sliding surface s = ė + λe into a :class:`tsmc.SlidingModeLaw`, and runs both on the
paper's Example 1 (disturbance, friction, gravity unknown to the controller), explicit and
implicit. The term is a frozen dataclass of its gains with two static kernels in the subset of
Python that numba compiles — its value ``rho(s, g)`` and its implicit root ``root(st, T, g)`` —
so it runs compiled (``backend="numba"``) like tsmc's own pieces; no library file is touched.
(A term written as a method ``value(self, s, i)`` runs too, uncompiled.)
"""

import math
from dataclasses import dataclass

import tsmc


@dataclass(frozen=True)
class TanhReaching(tsmc.ReachingTerm):
    """ρ(s) = K tanh(s/φ): like K sat(s/φ), but smooth everywhere.

    Attributes:
        K: the gain far from the surface, > 0 [rad/s²] (kernels: ``g[0]``).
        phi: the width of the smooth region, > 0 [rad/s] (``g[1]``).
    """

    K: float = 30.0
    phi: float = 0.05

    @staticmethod
    def rho(s: float, g) -> float:
        """ρ(s) = K tanh(s/φ) of one coordinate, g its gains (K, φ)."""
        return g[0] * math.tanh(s / g[1])

    @staticmethod
    def root(st: float, T: float, g) -> float:
        """The implicit step: x with x + T K tanh(x/φ) = s̃ (increasing in x), by bisection."""
        lo, hi = -abs(st), abs(st)
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            if mid + T * g[0] * math.tanh(mid / g[1]) < st:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)


def main() -> None:
    """Simulate both laws, explicit and implicit, and print their tracking and smoothness."""
    scenario = tsmc.scenario("paper-3dof")
    gains = scenario.gains_for("boundary_layer")  # the baseline's λ, K, φ in this scenario
    K, phi, lam = gains.get("K", 30.0), gains.get("phi", 0.05), gains.get("lam", 8.0)
    mine = tsmc.SlidingModeLaw(lam=lam, reaching=TanhReaching(K, phi), name="tanh")
    controller = tsmc.TSMCController(scenario.robot, mine, known=scenario.known)
    print(f"law {controller.law_name!r} on backend {controller.backend!r}")
    for discretization in ("explicit", "implicit"):
        for law in (mine, "boundary_layer"):
            result = tsmc.simulate(scenario, law, duration=4.0, discretization=discretization)
            print(
                f"{result.law:15s} {discretization:9s} {result.status}: "
                f"max|e| = {result.max_error().max():.4f} rad, "
                f"HF fraction = {result.hf_fraction().max():.3f}, "
                f"max|u| = {result.max_abs_u().max():.0f} N m"
            )


if __name__ == "__main__":
    main()
