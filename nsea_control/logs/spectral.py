"""Frequency response from a broadband test (a chirp) by spectral estimation: the H1 estimator
``H = P_xy / P_xx`` (scipy's ``csd`` and ``welch``) with the coherence
``|P_xy|^2 / (P_xx P_yy)``, averaged into log-spaced bands (averaging over frequency, which is
what gives a single record's coherence its meaning)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BANDS_PER_DECADE", "SpectralEstimate", "band_average", "h1_estimate"]

BANDS_PER_DECADE = 15
"""Log-spaced bands per decade of the averaged estimate."""


@dataclass(frozen=True)
class SpectralEstimate:
    """A frequency response estimated from input and output records."""

    freqs_hz: np.ndarray
    """Frequencies [Hz], increasing, shape (n,)."""
    response: np.ndarray
    """H1 estimate of output over input, complex, shape (n,)."""
    coherence: np.ndarray
    """Magnitude-squared coherence [-] in [0, 1], shape (n,)."""
    pxx: np.ndarray
    """Input auto-spectrum [unit^2/Hz], shape (n,)."""
    pyy: np.ndarray
    """Output auto-spectrum, shape (n,)."""
    nperseg: int
    """Samples per Welch segment."""

    @property
    def gain(self) -> np.ndarray:
        """``abs(response)``, shape (n,)."""
        return np.abs(self.response)

    def select(self, keep: np.ndarray) -> SpectralEstimate:
        """The estimate at the frequencies where ``keep`` is true."""
        return SpectralEstimate(self.freqs_hz[keep], self.response[keep], self.coherence[keep],
                                self.pxx[keep], self.pyy[keep], self.nperseg)  # fmt: skip


def h1_estimate(
    x: np.ndarray, y: np.ndarray, fs: float, *, nperseg: int | None = None
) -> SpectralEstimate:
    """H1 frequency-response estimate ``P_xy / P_xx`` of ``y`` over ``x`` with coherence.

    Parameters
    ----------
    x, y : ndarray, shape (n,)
        Input and output, sampled at ``fs``.
    fs : float
        Sample rate [Hz].
    nperseg : int, optional
        Samples per Welch segment (Hann window, 50 % overlap, mean removed:
        ``scipy.signal.csd`` and ``welch``). Default: the whole record as one segment
        (rectangular window, mean removed; numpy's FFT, the same numbers as ``csd`` with
        ``nperseg = n, window = "boxcar"``), for a transient record that starts and ends at
        rest, such as a chirp between two holds; its coherence means something once averaged
        over frequency (:func:`band_average`).

    Returns
    -------
    SpectralEstimate
        At ``k fs / nperseg``, k >= 1.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> x = rng.normal(size=20000)
    >>> est = h1_estimate(x, 2.0 * x, 1000.0, nperseg=1000)
    >>> bool(np.allclose(est.response, 2.0) and np.allclose(est.coherence, 1.0))
    True
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if nperseg is None or nperseg >= x.size:
        n = x.size
        X = np.fft.rfft(x - x.mean())
        Y = np.fft.rfft(y - y.mean())
        scale = np.full(X.size, 2.0 / (fs * n))  # one-sided density, rectangular window
        scale[0] /= 2.0
        if n % 2 == 0:
            scale[-1] /= 2.0  # the Nyquist bin is not folded
        f = np.fft.rfftfreq(n, 1.0 / fs)
        pxy, pxx, pyy = scale * np.conj(X) * Y, scale * np.abs(X) ** 2, scale * np.abs(Y) ** 2
        nperseg = n
    else:
        from scipy.signal import csd, welch  # seconds to import: only for segment averages

        kw = {"fs": fs, "nperseg": int(nperseg), "window": "hann", "detrend": "constant"}
        f, pxy = csd(x, y, **kw)
        _, pxx = welch(x, **kw)
        _, pyy = welch(y, **kw)
    with np.errstate(invalid="ignore", divide="ignore"):
        h = pxy / pxx
        coh = np.abs(pxy) ** 2 / (pxx * pyy)
    sel = f > 0
    return SpectralEstimate(f[sel], h[sel], np.clip(np.nan_to_num(coh[sel]), 0.0, 1.0),
                            pxx[sel], pyy[sel], int(nperseg))  # fmt: skip


def band_average(est: SpectralEstimate, f_lo: float, f_hi: float, *,
                 bands_per_decade: int = BANDS_PER_DECADE) -> SpectralEstimate:  # fmt: skip
    """Average an estimate over log-spaced bands of ``[f_lo, f_hi]``.

    In each band the response is ``sum P_xy / sum P_xx`` (the H1 estimate of the band), the
    coherence ``|sum P_xy|^2 / (sum P_xx sum P_yy)`` and the frequency the ``P_xx``-weighted
    mean; bands without a frequency of the estimate are dropped.

    Parameters
    ----------
    est : SpectralEstimate
    f_lo, f_hi : float
        Band edges of the whole range [Hz].
    bands_per_decade : int

    Returns
    -------
    SpectralEstimate
    """
    n_bands = max(1, int(np.ceil(bands_per_decade * np.log10(f_hi / f_lo))))
    edges = np.geomspace(f_lo, f_hi, n_bands + 1)
    which = np.searchsorted(edges, est.freqs_hz, side="right") - 1
    inside = (which >= 0) & (which < n_bands)
    pxy = est.response * est.pxx
    out = {k: [] for k in ("f", "h", "c", "xx", "yy")}
    for b in np.unique(which[inside]):
        sel = which == b
        sxx, syy, sxy = est.pxx[sel].sum(), est.pyy[sel].sum(), pxy[sel].sum()
        if sxx <= 0:
            continue
        out["f"].append(float(np.sum(est.freqs_hz[sel] * est.pxx[sel]) / sxx))
        out["h"].append(sxy / sxx)
        out["c"].append(float(min(1.0, abs(sxy) ** 2 / (sxx * syy))) if syy > 0 else 0.0)
        out["xx"].append(sxx)
        out["yy"].append(syy)
    return SpectralEstimate(np.array(out["f"]), np.array(out["h"], dtype=complex),
                            np.array(out["c"]), np.array(out["xx"]), np.array(out["yy"]),
                            est.nperseg)  # fmt: skip
