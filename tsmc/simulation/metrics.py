r"""Measures of a closed-loop run, as the sliding-mode literature uses them.

Pure functions of sampled signals: ``t`` (N,) in seconds and a signal (N, k), one column per
joint or input. Window-based measures use the samples with ``t >= window_start`` (default in
:class:`tsmc.SimulationResult`: 2 s, after the transient), so that the reaching phase does not
dominate a comparison of steady-state behaviour.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "CHATTERING_HF",
    "HF_CUTOFF",
    "control_effort",
    "final_time_below",
    "finite_mean",
    "hf_fraction",
    "max_abs",
    "rms",
    "spectrum",
    "total_variation_per_second",
    "worst",
]


HF_CUTOFF = 50.0
"""The frequency above which the energy of u counts as chattering in :func:`hf_fraction` [Hz]."""

CHATTERING_HF = 0.1
"""The HF fraction above which a run's command is called chattering (its verdict says so).

A run's HF fraction is its worst input's (:func:`worst` of :func:`hf_fraction`), the same
number in ``tsmc run``'s table, metrics.json's ``hf_fraction_worst``, a study's
``hf_fraction`` column and the docs. A smooth command (a boundary layer, an implicit law)
has an HF fraction of 1e-6 to 1e-3; the sampled power-rate laws 0.05 to 0.5 at 1 kHz, the
sign laws 0.9 and more. Above 0.1, a tenth of the command's energy is in a band no
actuator's current loop and no gearbox should be asked to follow: the threshold tsmc's docs
also use for "smooth" (docs/robustness.md).
"""


def _window(t: np.ndarray, x: np.ndarray, window_start: float) -> tuple[np.ndarray, np.ndarray]:
    mask = t >= window_start
    return t[mask], x[mask]


def rms(t: np.ndarray, x: np.ndarray, window_start: float = 0.0) -> np.ndarray:
    r"""Root mean square per column over the window: :math:`\sqrt{\overline{x^2}}`.

    Samples are equally spaced, so the mean over samples is the time average.
    """
    _, xw = _window(t, x, window_start)
    if len(xw) == 0:
        return np.full(x.shape[1:], np.nan)
    return np.sqrt(np.mean(xw**2, axis=0))


def max_abs(t: np.ndarray, x: np.ndarray, window_start: float = 0.0) -> np.ndarray:
    """Largest :math:`|x|` per column over the window."""
    _, xw = _window(t, x, window_start)
    if len(xw) == 0:
        return np.full(x.shape[1:], np.nan)
    return np.max(np.abs(xw), axis=0)


def final_time_below(t: np.ndarray, x: np.ndarray, tol: float, *, all_columns: bool = True):
    r"""The time after which :math:`|x| < \mathrm{tol}` holds until the end of the run.

    It is the first sample time :math:`t_k` such that every later sample (and :math:`t_k`
    itself) is below ``tol``: a settling time when ``x`` is the tracking error, a reaching
    time when ``x`` is the sliding variable.

    Args:
        t: sample times (N,) [s].
        x: signal (N, k).
        tol: the threshold, > 0.
        all_columns: True: one time for all columns together (all below tol); False: one
            time per column.

    Returns:
        A float (or an array of k floats); NaN where the last sample is not below tol
        (it never settles within the run). As a JSON value, NaN is written as null.
    """
    below = np.abs(x) < tol
    if all_columns:
        below = below.all(axis=1, keepdims=True)
    times = np.full(below.shape[1], np.nan)
    for j in range(below.shape[1]):
        column = below[:, j]
        if len(column) == 0 or not column[-1]:
            continue
        violations = np.flatnonzero(~column)
        times[j] = t[violations[-1] + 1] if violations.size else t[0]
    return float(times[0]) if all_columns else times


def total_variation_per_second(
    t: np.ndarray, u: np.ndarray, window_start: float = 0.0
) -> np.ndarray:
    r"""Chattering as total variation: :math:`\frac{1}{T}\sum_k |u_{k+1} - u_k|`, per column.

    In units of u per second over the window of duration T. A smooth control of amplitude A
    and frequency f has about :math:`4Af`; a sign-switching control at the sampling rate has
    about :math:`2K f_s`.
    """
    tw, uw = _window(t, u, window_start)
    if len(tw) < 2:
        return np.full(u.shape[1:], np.nan)
    return np.sum(np.abs(np.diff(uw, axis=0)), axis=0) / (tw[-1] - tw[0])


def spectrum(
    t: np.ndarray, u: np.ndarray, window_start: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    r"""The one-sided spectrum of ``u`` over the window, per column, as the HF fraction sees it.

    The window's mean is removed and a Hann taper applied (so a pure tone does not leak far
    from its frequency). The amplitude is scaled so that a sine of amplitude A peaks at about
    A: :math:`2 |U(f)| / \sum_k w_k`.

    Args:
        t: equally spaced sample times (N,) [s].
        u: the signal (N, k) or (N,).
        window_start: start of the window [s].

    Returns:
        The frequencies (F,) [Hz], 0 Hz included, and the amplitudes (F, k) (or (F,)) in u's
        units; both empty if the window has fewer than 4 samples.
    """
    return _spectrum_of(*_window(t, u, window_start))


def _spectrum_of(tw: np.ndarray, uw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`spectrum` of the window's samples (``tw``, ``uw``)."""
    if len(tw) < 4:
        return np.empty(0), np.empty((0, *uw.shape[1:]))
    dt = (tw[-1] - tw[0]) / (len(tw) - 1)
    taper = np.hanning(len(tw))
    shaped = taper if uw.ndim == 1 else taper[:, None]
    amplitude = 2.0 * np.abs(np.fft.rfft((uw - uw.mean(axis=0)) * shaped, axis=0)) / taper.sum()
    return np.fft.rfftfreq(len(tw), dt), amplitude


def hf_fraction(
    t: np.ndarray, u: np.ndarray, cutoff: float = HF_CUTOFF, window_start: float = 0.0
) -> np.ndarray:
    r"""Chattering as spectrum: the fraction of the energy of u above ``cutoff`` Hz, per column.

    On :func:`spectrum` (the window's mean removed, a Hann taper), the one-sided
    :math:`\sum_{f > f_c} |U(f)|^2 / \sum_{f > 0} |U(f)|^2`. 0 for a smooth control, close
    to 1 for sampling-rate chattering; NaN for a constant signal (no energy at all, or a
    variation below 1e-10 of the control's largest value: rounding's), and for a
    signal sampled at twice the cutoff or less (no frequency above it: at 100 Hz and below, the
    50 Hz measure cannot tell chattering, and a verdict does not judge it).

    Args:
        t: equally spaced sample times (N,) [s].
        u: the control (N, k).
        cutoff: the frequency above which energy counts as chattering [Hz].
        window_start: start of the window [s].
    """
    tw, uw = _window(t, u, window_start)
    freqs, amplitude = _spectrum_of(tw, uw)
    if not freqs.size or freqs[-1] <= cutoff:  # (sampled at 2 cutoff or less: not measurable)
        return np.full(u.shape[1:], np.nan)
    power = amplitude**2
    total = power[freqs > 0].sum(axis=0)
    high = power[freqs > cutoff].sum(axis=0)
    # A constant has no energy; its float residue (a few ulps of a torque computed anew each
    # period: an unloaded wrist a task does not move, at 1e-13 N m) must not count. The scale
    # is the whole control's: an input that varies by less than 1e-10 of the largest is still.
    moving = np.ptp(uw, axis=0) > 1e-10 * (np.abs(uw).max() if uw.size else 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(moving & (total > 0), high / np.where(total > 0, total, 1.0), np.nan)


def control_effort(t: np.ndarray, u: np.ndarray, window_start: float = 0.0) -> np.ndarray:
    r"""Control effort :math:`\int u^2\,dt` per column over the window (trapezoidal rule)."""
    tw, uw = _window(t, u, window_start)
    if len(tw) < 2:
        return np.zeros(u.shape[1:])
    return np.trapezoid(uw**2, tw, axis=0)


def worst(values: np.ndarray | list[float] | tuple[float, ...]) -> float:
    """The largest value of ``values``, NaNs left out (NaN if none): a table's worst joint.

    NaN is a joint without a value (a window without samples, an input without a limit);
    inf is a value, the worst one: ``worst([1, inf, nan])`` is inf. A joint whose measure
    blew up is then the worst joint of a study's row (as its per-joint column says), not
    hidden behind the finite ones; ``tsmc run``'s table prints it as ``-``, and the
    comparison plot lists the law as not drawn.
    """
    array = np.asarray(values, dtype=float)
    array = array[~np.isnan(array)]
    return float(array.max()) if array.size else math.nan


def finite_mean(values: np.ndarray | list[float] | tuple[float, ...]) -> float:
    """The mean of the finite values of ``values`` (NaN if none): a table's joints' mean."""
    array = np.asarray(values, dtype=float)
    array = array[np.isfinite(array)]
    return float(array.mean()) if array.size else math.nan
