"""Sums of many cross-correlations computed at once with real FFTs.

For template stacks T_k (h x w) and image stacks M_k (Hr x Wr) the result at
offset (dy, dx) is  sum_k sum_{y,x} T_k[y, x] * M_k[y + dy, x + dx]  for every
offset at which the template lies inside the image ("valid" correlation).
Spectra are summed over k in the frequency domain, so K correlations cost 2K
forward transforms and one inverse transform.  Circular wrap-around cannot
reach the valid part because the FFT is at least as large as the image.
"""

from __future__ import annotations

import numpy as np
import scipy.fft

# float32 FFT results round to the exact integer for integer-valued inputs as
# long as the sums stay small; the localizer notes measured exactness up to
# about 2**19, so beyond that float64 is used.
FLOAT32_EXACT_LIMIT = 2 ** 19


def fft_shape_for(image_shape: tuple[int, int]) -> tuple[int, int]:
    """A fast real-FFT size at least as large as the image."""
    return (scipy.fft.next_fast_len(int(image_shape[0]), real=True),
            scipy.fft.next_fast_len(int(image_shape[1]), real=True))


class Correlator:
    """Valid-mode correlations between templates and images of fixed shapes."""

    def __init__(self, template_shape: tuple[int, int], image_shape: tuple[int, int], *,
                 exact_bound: float | None = None, workers: int = 1) -> None:
        h, w = template_shape
        hr, wr = image_shape
        self.out_shape = (hr - h + 1, wr - w + 1)
        if self.out_shape[0] < 1 or self.out_shape[1] < 1:
            raise ValueError(f"image {image_shape} smaller than template {template_shape}")
        self.fs = fft_shape_for((hr, wr))
        self.dtype = np.float32 if (exact_bound is not None and exact_bound < FLOAT32_EXACT_LIMIT) \
            else np.float64
        self.workers = workers

    def spectra(self, stack: np.ndarray) -> np.ndarray:
        """Forward spectra of a (K, y, x) or (y, x) stack, zero padded to the FFT size."""
        return scipy.fft.rfft2(np.asarray(stack).astype(self.dtype, copy=False), s=self.fs,
                               axes=(-2, -1), workers=self.workers)

    def template_spectra(self, stack: np.ndarray) -> np.ndarray:
        """Same as ``spectra`` for a stack much smaller than the FFT: the row
        transforms run only over the template's own rows (pruned zero padding)."""
        a = np.asarray(stack).astype(self.dtype, copy=False)
        rows = scipy.fft.rfft(a, n=self.fs[1], axis=-1, workers=self.workers)
        return scipy.fft.fft(rows, n=self.fs[0], axis=-2, workers=self.workers, overwrite_x=True)

    def inverse(self, spectrum: np.ndarray) -> np.ndarray:
        """Valid part of the inverse transform of a (summed) cross spectrum."""
        out = scipy.fft.irfft2(spectrum, s=self.fs, axes=(-2, -1), workers=self.workers)
        return out[..., :self.out_shape[0], :self.out_shape[1]]

    def correlate_sum(self, t_spectra: np.ndarray, m_spectra: np.ndarray) -> np.ndarray:
        """sum_k corr(T_k, M_k) from their spectra (K, ...) each."""
        acc = np.einsum("kij,kij->ij", np.conjugate(t_spectra), m_spectra) if t_spectra.ndim == 3 \
            else np.conjugate(t_spectra) * m_spectra
        return self.inverse(acc)


def correlation_sum(templates: np.ndarray, images: np.ndarray, *, exact_bound: float | None = None,
                    workers: int = 1) -> np.ndarray:
    """Valid-mode sum over k of corr(templates[k], images[k]) (2-D inputs mean K = 1)."""
    templates = templates[None] if templates.ndim == 2 else templates
    images = images[None] if images.ndim == 2 else images
    c = Correlator(templates.shape[1:], images.shape[1:], exact_bound=exact_bound, workers=workers)
    return c.correlate_sum(c.template_spectra(templates), c.spectra(images))


def masked_moments(t: np.ndarray, tv: np.ndarray, m: np.ndarray, mv: np.ndarray):
    """The overlap sums every masked second-order measure needs, at every offset.

    Returns (n, sum t, sum t^2, sum m, sum m^2, sum t*m) over the pixels valid in both the
    template (t, valid tv) and the map (m, valid mv); t and m must be zero where invalid.
    Six correlations from three spectra per image; n is rounded to the exact count.
    """
    corr = Correlator(t.shape, m.shape)
    ft = np.conjugate(corr.spectra(np.stack([tv.astype(np.float64), t, t * t])))
    fm = corr.spectra(np.stack([mv.astype(np.float64), m, m * m]))
    n = np.rint(corr.inverse(ft[0] * fm[0]))
    return (n, corr.inverse(ft[1] * fm[0]), corr.inverse(ft[2] * fm[0]),
            corr.inverse(ft[0] * fm[1]), corr.inverse(ft[0] * fm[2]),
            corr.inverse(ft[1] * fm[1]))
