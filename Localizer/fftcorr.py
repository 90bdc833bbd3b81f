"""Sums of many cross-correlations computed at once with real FFTs.

For template stacks T_k (h x w) and image stacks M_k (Hr x Wr) the result at
offset (dy, dx) is  sum_k sum_{y,x} T_k[y, x] * M_k[y + dy, x + dx]  for every
offset at which the template lies inside the image ("valid" correlation).
Spectra are summed over k in the frequency domain, so K correlations cost 2K
forward transforms and one inverse transform.  Circular wrap-around cannot
reach the valid part because the FFT is at least as large as the image.

The transforms are OpenCV's (``cv2.dft``, spectra in its packed real "CCS" layout, multiplied with
``cv2.mulSpectrums``): as fast as SciPy's here, and the onboard program already imports OpenCV, while
``scipy.fft`` alone costs 0.4 s of CPU to import, an eighth of the program's run.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import cv2
import numpy as np

# float32 FFT results round to the exact integer for integer-valued inputs as
# long as the sums stay small (tests/test_fftcorr.py checks it at the limit);
# beyond that float64 is used.
FLOAT32_EXACT_LIMIT = 2 ** 19


def fft_shape_for(image_shape: tuple[int, int]) -> tuple[int, int]:
    """A fast FFT size (a product of 2, 3 and 5) at least as large as the image."""
    return cv2.getOptimalDFTSize(int(image_shape[0])), cv2.getOptimalDFTSize(int(image_shape[1]))


class Correlator:
    """Valid-mode correlations between templates and images of fixed shapes."""

    def __init__(self, template_shape: tuple[int, int], image_shape: tuple[int, int], *,
                 exact_bound: float | None = None, workers: int = 1) -> None:
        h, w = template_shape
        hr, wr = image_shape
        self.template_rows = h
        self.out_shape = (hr - h + 1, wr - w + 1)
        if self.out_shape[0] < 1 or self.out_shape[1] < 1:
            raise ValueError(f"image {image_shape} smaller than template {template_shape}")
        self.fs = fft_shape_for((hr, wr))
        self.dtype = np.float32 if (exact_bound is not None and exact_bound < FLOAT32_EXACT_LIMIT) \
            else np.float64
        self.workers = workers

    def _each(self, fn, stack: np.ndarray) -> np.ndarray:
        """``fn`` on every 2-D slice of a (K, y, x) or (y, x) stack (K slices on ``workers`` threads:
        OpenCV releases the GIL)."""
        if stack.ndim == 2:
            return fn(stack)
        if self.workers > 1 and len(stack) > 1:
            with ThreadPoolExecutor(self.workers) as pool:
                return np.stack(list(pool.map(fn, stack)))
        return np.stack([fn(s) for s in stack])

    def _forward(self, rows: int):
        def dft(a: np.ndarray) -> np.ndarray:
            padded = np.zeros(self.fs, self.dtype)
            padded[:a.shape[0], :a.shape[1]] = a
            return cv2.dft(padded, nonzeroRows=rows)
        return dft

    def spectra(self, stack: np.ndarray) -> np.ndarray:
        """Forward spectra (CCS layout) of a (K, y, x) or (y, x) stack, zero padded to the FFT size."""
        stack = np.asarray(stack)
        return self._each(self._forward(stack.shape[-2]), stack)

    def template_spectra(self, stack: np.ndarray) -> np.ndarray:
        """The same as ``spectra`` for a template (the transform skips its zero padding's rows)."""
        stack = np.asarray(stack)
        return self._each(self._forward(min(self.template_rows, stack.shape[-2])), stack)

    @staticmethod
    def cross(t_spectrum: np.ndarray, m_spectrum: np.ndarray) -> np.ndarray:
        """The cross spectrum conj(T) * M of one template and one image spectrum."""
        return cv2.mulSpectrums(m_spectrum, t_spectrum, 0, conjB=True)

    def inverse(self, spectrum: np.ndarray) -> np.ndarray:
        """Valid part of the inverse transform of a (summed) cross spectrum (or a stack of them)."""
        rows, cols = self.out_shape

        def idft(s: np.ndarray) -> np.ndarray:
            out = cv2.idft(s, flags=cv2.DFT_REAL_OUTPUT | cv2.DFT_SCALE, nonzeroRows=rows)
            return out[:rows, :cols]
        return self._each(idft, spectrum)

    def correlate_sum(self, t_spectra: np.ndarray, m_spectra: np.ndarray) -> np.ndarray:
        """sum_k corr(T_k, M_k) from their spectra (K, ...) each."""
        if t_spectra.ndim == 2:
            return self.inverse(self.cross(t_spectra, m_spectra))
        acc = self.cross(t_spectra[0], m_spectra[0])
        for t, m in zip(t_spectra[1:], m_spectra[1:]):
            acc += self.cross(t, m)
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
    ft = corr.spectra(np.stack([tv.astype(np.float64), t, t * t]))
    fm = corr.spectra(np.stack([mv.astype(np.float64), m, m * m]))

    def corr_of(a: int, b: int) -> np.ndarray:
        return corr.inverse(corr.cross(ft[a], fm[b]))
    return (np.rint(corr_of(0, 0)), corr_of(1, 0), corr_of(2, 0), corr_of(0, 1), corr_of(0, 2), corr_of(1, 1))
