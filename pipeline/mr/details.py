"""How the detail triangles of one level move from source to target (the details rule of the MR morph).

Points are complex numbers ``x + iy`` here: a turn by ``alpha`` is a product with ``exp(i alpha)``.
Every removed vertex of level ``j + 1`` is ``base + coef * (B - A)`` on its coarse segment ``A -> B``
of level ``j``:

* **formula (5)** of the paper, ``alpha_t = (1 - t) alpha_S + t alpha_T`` (the same for beta), for
  every detail whose triangle is proper (``|sin(alpha + beta)| >= MORPH_SINE``) in both shapes, on
  the same side of its coarse segment, and paced evenly (:func:`even_paced`): ``base = A`` and
  ``coef = sin(beta) exp(i alpha) / sin(alpha + beta)``. Then ``alpha_t + beta_t`` stays between
  its end values, inside (0, pi) or (-pi, 0), and as the sine is concave there the length factor
  never exceeds ``1 / MORPH_SINE``. Nearly flat triangles are left out on purpose: where
  ``alpha + beta`` nearly vanishes at one end, the factor tends to the ratio of two vanishing
  angles and the vertex slides along its segment in the last frames.
* the **two-ended ratio rule** for the others (the triangle flips side, or is flat or a fold in
  either shape), where formula (5) is singular: the removed vertex is placed from each end of its
  segment by an interpolated angle and an interpolated length ratio (side over coarse segment),
  and the two estimates are averaged; seen from the midpoint, ``base = (A + B) / 2`` and
  ``coef = (rho_a exp(i alpha) - rho_b exp(-i beta)) / 2``. Both estimates are exact at t = 0 and
  t = 1, and nothing divides by a sine.
* the **offset rule** where a coarse segment has length 0 in either shape (a repeated vertex):
  the removed vertex's offset from the segment's start moves linearly.

The angles are interpolated as plain differences ``alpha_T - alpha_S``, never "the short way
round": by formulas (1) and (4) every vertex angle of every level is a sum of coarse and detail
angles, and only plain differences move all of them linearly (the short way for one detail sends
the neighbouring even vertex's angle through 0 = 2 pi, a fold of the curve).
"""

import numpy as np

from ..geometry import cyclic_next

__all__ = ["DetailPath", "even_step", "MORPH_SINE"]

#: A detail triangle with ``|sin(alpha + beta)|`` below this in either shape is interpolated by the
#: ratio rule instead of formula (5). It bounds formula (5)'s length factor by its inverse.
MORPH_SINE = 0.1
#: Formula (5)'s pace is checked at this many times (:func:`even_paced`).
PACE_SAMPLES = 21
_PACE_TIMES = np.linspace(0, 1, PACE_SAMPLES)[:, None]


def _sides(poly):
    """Detail triangles of a level polygon: start A, removed vertex C, |AB|, |AC|, |CB|."""
    a, c = poly[0::2], poly[1::2]
    b = cyclic_next(a)
    return a, c, np.hypot(*(b - a).T), np.hypot(*(c - a).T), np.hypot(*(c - b).T)


def _lerp(v0, dv, t):
    """``v0 + t * dv`` for times ``t`` (...) and values (m,): shape ``t.shape + (m,)``, one allocation."""
    out = np.multiply.outer(t, dv)
    out += v0
    return out


def even_step(t):
    """The step of an evenly spaced 1-D ``t`` of more than two times, else None."""
    if t.ndim == 1 and len(t) > 2:
        h = np.diff(t)
        if np.all(np.abs(h - h[0]) <= 1e-12):
            return float(h[0])
    return None


def _phases(phi0, dphi, t, step=None):
    """``exp(i (phi0 + t * dphi))`` for times ``t`` (...) and angles (m,): shape ``t.shape + (m,)``.

    ``step`` is ``even_step(t)``, found once by the caller. On an evenly spaced 1-D ``t`` the phases
    are ``exp(i (phi0 + t0 dphi))`` times the powers of one step ``exp(i h dphi)``, taken by doubling:
    frames ``n .. 2n-1`` are frames ``0 .. n-1`` times the step to the power n. That is one complex
    multiplication per value instead of a cosine and a sine, and each value is a product of at
    most ``log2(T) + 1`` rounded factors, so the rounding stays within a few units in the last place.
    """
    if step is not None:
        out = np.empty((len(t), len(phi0)), dtype=np.complex128)
        out[0] = np.exp(1j * (phi0 + t[0] * dphi))
        power = np.exp(1j * step * dphi)
        done = 1
        while done < len(t):
            k = min(done, len(t) - done)
            np.multiply(out[:k], power, out=out[done : done + k])
            power = power * power
            done += k
        return out
    angle = phi0 + t[..., None] * dphi
    out = np.empty(angle.shape, dtype=np.complex128)
    np.cos(angle, out=out.real)  # into the halves of the result: no complex product, no sum
    np.sin(angle, out=out.imag)
    return out


def even_paced(alpha_s, beta_s, alpha_t, beta_t, *, slack=5.0):
    """Whether formula (5) moves each removed vertex at an even pace along its coarse segment.

    The side ratios ``sin(beta_t) / sin(alpha_t + beta_t)`` and ``sin(alpha_t) / sin(alpha_t + beta_t)``
    are sampled at PACE_SAMPLES times; no step may exceed ``slack`` times the mean step needed to
    go from the first to the last value, plus 1% of the segment. Triangles close to a needle at one
    end (``alpha + beta`` near +-pi) fail it: there the ratios change fastest in the last frames.
    """
    t = _PACE_TIMES
    a = (1 - t) * alpha_s + t * alpha_t
    b = (1 - t) * beta_s + t * beta_t
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = np.ones(alpha_s.shape, dtype=bool)
        sab = np.sin(a + b)
        for ratio in (np.sin(b) / sab, np.sin(a) / sab):
            steps = np.abs(np.diff(ratio, axis=0))
            mean = np.abs(ratio[-1] - ratio[0]) / (PACE_SAMPLES - 1)
            ok &= np.all(steps <= slack * mean + 0.01, axis=0)
    return ok


def _complex(v):
    return v[..., 0] + 1j * v[..., 1]


class DetailPath:
    """How the details of one level move: built once from both shapes' details and level polygons.

    Parameters
    ----------
    ds, dt : Details
        The details of the level in source and target (:class:`pipeline.multires.Details`).
    poly_s, poly_t : ndarray of shape (2m, 2), float64
        The polygons of the next finer level in source and target.

    Attributes
    ----------
    counts : dict
        How many details follow formula (5), the ratio rule and the offset rule.
    """

    def __init__(self, ds, dt, poly_s, poly_t):
        a_s, c_s, len_s, ca_s, cb_s = _sides(poly_s)
        a_t, c_t, len_t, ca_t, cb_t = _sides(poly_t)
        stable = _proper(ds) & _proper(dt) & (np.sign(ds.alpha) == np.sign(dt.alpha))
        idx = np.flatnonzero(stable)
        stable[idx] = even_paced(ds.alpha[idx], ds.beta[idx], dt.alpha[idx], dt.beta[idx])
        based = (len_s > 0) & (len_t > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            rho_a = np.where(based, ca_s / len_s, 0.0), np.where(based, ca_t / len_t, 0.0)
            rho_b = np.where(based, cb_s / len_s, 0.0), np.where(based, cb_t / len_t, 0.0)
        # The rule that most entries use is computed on all of them (no gather, no scatter);
        # the other rule overwrites its few entries.
        self.formula5 = np.flatnonzero(stable)
        self.ratio = np.flatnonzero(~stable & based)
        self.dense = "formula5" if len(self.formula5) > len(self.ratio) else "ratio"
        self.alpha = ds.alpha, dt.alpha - ds.alpha
        self.beta = ds.beta, dt.beta - ds.beta
        self.half_rho_a = 0.5 * rho_a[0], 0.5 * (rho_a[1] - rho_a[0])
        self.half_rho_b = 0.5 * rho_b[0], 0.5 * (rho_b[1] - rho_b[0])
        self.offset = o = np.flatnonzero(~based)
        self.off0 = _complex(c_s - a_s)[o]
        self.doff = _complex(c_t - a_t)[o] - self.off0
        self.counts = {"formula5": len(self.formula5), "ratio": len(self.ratio), "offset": len(o)}

    def _formula5(self, t, idx=None, step=None):
        """``sin(beta) / sin(alpha + beta) * exp(i alpha)``: formula (3) with the angles of formula (5)."""
        pick = (lambda v: v) if idx is None else (lambda v: v[idx])  # noqa: E731
        ea = _phases(pick(self.alpha[0]), pick(self.alpha[1]), t, step)
        eb = _phases(pick(self.beta[0]), pick(self.beta[1]), t, step)
        with np.errstate(divide="ignore", invalid="ignore"):  # entries of the other rules are overwritten
            scale = eb.imag / (ea * eb).imag
        ea *= scale
        return ea

    def _ratio(self, t, idx=None, step=None):
        """``(rho_a exp(i alpha) - rho_b exp(-i beta) + 1) / 2``: the ratio rule, seen from the midpoint."""
        pick = (lambda v: v) if idx is None else (lambda v: v[idx])  # noqa: E731
        from_a = _phases(pick(self.alpha[0]), pick(self.alpha[1]), t, step)
        from_a *= _lerp(pick(self.half_rho_a[0]), pick(self.half_rho_a[1]), t)
        from_b = _phases(-pick(self.beta[0]), -pick(self.beta[1]), t, step)
        from_b *= _lerp(pick(self.half_rho_b[0]), pick(self.half_rho_b[1]), t)
        from_a -= from_b
        from_a += 0.5
        return from_a

    def apex(self, a, t, out, step=None):
        """Write the removed vertices (complex) for coarse polygons ``a`` (complex, ``t.shape + (m,)``) into ``out``.

        ``step``: ``even_step(t)``."""
        if self.dense == "formula5":
            coef = self._formula5(t, step=step)
            if len(self.ratio):
                coef[..., self.ratio] = self._ratio(t, self.ratio, step)
        else:
            coef = self._ratio(t, step=step)
            if len(self.formula5):
                coef[..., self.formula5] = self._formula5(t, self.formula5, step)
        o = self.offset
        coef[..., o] = 0
        e = np.empty_like(a)  # the coarse segments B - A
        np.subtract(a[..., 1:], a[..., :-1], out=e[..., :-1])
        np.subtract(a[..., 0], a[..., -1], out=e[..., -1])
        coef *= e
        np.add(coef, a, out=out)
        if len(o):
            out[..., o] += self.off0 + t[..., None] * self.doff


def _proper(d):
    """Details whose triangle is proper enough for formula (5) (not flat, sine at least MORPH_SINE)."""
    return ~d.flat & (np.abs(np.sin(d.alpha + d.beta)) >= MORPH_SINE)
