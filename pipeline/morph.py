"""Multiresolution morphing (section 3.1 of the paper) and the baselines it is compared with.

Contour convention: ``points : ndarray of shape (N, 2), float64``, (x, y), closed, last vertex
not repeated, counterclockwise (positive shoelace area in the coordinates given). Source and
target correspond vertex by vertex; frames come as ``t.shape + (M, 2)`` and keep that
correspondence: vertex k of every frame is vertex k of source and target.

The MR morph
------------
Both shapes are decomposed (:func:`pipeline.decompose`); the coarse polygons move as rigidly as
possible (:class:`pipeline.arap.RigidPath`), and each detail triangle is interpolated:

* by **formula (5)** of the paper, ``alpha_t = (1 - t) alpha_S + t alpha_T`` (same for beta), for
  every detail whose triangle is proper (``|sin(alpha + beta)| >= MORPH_SINE``) in both shapes
  and on the same side of its coarse segment. Then ``alpha_t + beta_t`` stays between its end
  values, inside (0, pi) or (-pi, 0), and as the sine is concave there the length factor
  ``sin(beta_t) / sin(alpha_t + beta_t)`` never exceeds ``1 / MORPH_SINE``. Nearly flat triangles
  are left out on purpose: where ``alpha + beta`` nearly vanishes at one end, the factor tends to
  the ratio of two vanishing angles and the vertex slides along its segment in the last frames
  (measured: a jump of 12% of the shapes' size between frames 99 and 100 on an MPEG-7 pair).
* by the **two-ended ratio rule** for the others (the triangle flips side, or is flat or a fold in
  either shape). Formula (5) is singular there: on the way ``alpha_t + beta_t`` passes through 0
  while ``beta_t`` does not. Instead the removed vertex is placed twice, from each end of its
  coarse segment, by an interpolated angle and an interpolated length ratio (side over coarse
  segment), and the two estimates are averaged::

      C_a = A + rho_a(t) R(alpha_t) (B - A)        C_b = B + rho_b(t) R(-beta_t) (A - B)
      C   = (C_a + C_b) / 2

  Both estimates are exact at t = 0 and t = 1, so the ends are kept, and nothing divides by a
  sine, so nothing blows up.
* where a coarse segment has length 0 in either shape (a repeated vertex), the offset of the
  removed vertex from its segment's start is interpolated linearly.

The angles are interpolated as plain differences ``alpha_T - alpha_S``, never "the short way
round": by formulas (1) and (4) every vertex angle of every level is a sum of coarse and detail
angles, and only with plain differences do all of them move linearly from their source to their
target value. Taking the short way for one detail sends the angle of the neighbouring even
vertex through 0 = 2 pi, a fold of the curve; on 60 same-class MPEG-7 pairs this alone caused a
quarter of the self-intersecting frames.

Choice of the coarse vertices
-----------------------------
The coarse polygon must be positively oriented in both shapes, or the as-rigid-as-possible map
would contain a reflection. Beyond that, which vertices are coarse is free: shifting both shapes
cyclically by the same ``shift`` before decomposing, and the frames back afterwards, leaves the
correspondence unchanged but builds another hierarchy. It matters: on real silhouettes the
hierarchy decides whether thin parts cross on the way. So :class:`MRMorph` tries up to
``search`` shifts, first those whose coarse polygons are well shaped in both shapes and that
are multiples of large powers of two (so that the coarse levels keep vertex 0), previews each
on 19 frames (on the contours subsampled to at most PREVIEW_POINTS vertices) with GEOS's
``is_simple`` (:func:`pipeline.metrics.self_intersecting`, the predicate of the reports), and
keeps the first without a crossing that does not run wild (grow beyond 1.3 times the shapes'
extent, or move a vertex by more than 15% of it between preview frames); failing that, the one
with the fewest crossing frames. ``shift=0`` with ``search=1`` is the paper's plain choice. This
is ``method="mr-plain"``.

The robust morph (``method="mr"``)
----------------------------------
The MR morph of springs, spirals and thin legs can cross itself whatever the coarse vertices: the
coarse path cannot unwind a coil without one part passing through another. ``method="mr"``
keeps the MR morph wherever it is simple and takes another path where it is not:

* the search above previews 39 frames instead of 19 (CHECK_TIMES; the 19 among them), at full
  resolution, so that a crossing between two of the 19, or one finer than PREVIEW_POINTS, is
  found too;
* a clean MR morph whose vertices would move unevenly (one jumping more than PACE_ABOVE of the
  size between two of 101 frames) is re-timed: the same frames, at times that even out its
  largest vertex motion (``paced``);
* where no choice is clean, the **flow path**: both shapes flow by curve-shortening flow
  (:mod:`pipeline.flow`), which unwinds coils and retracts thin parts without ever crossing, to
  the first convexity defect of FLOW_RUNGS at which the MR morph of the two flowed shapes is
  clean; the morph runs source -> flowed source -> (MR) -> flowed target -> target, time shared
  by each part's largest vertex motion. The whole path is checked on 99 frames at full
  resolution; the least flow that passes is taken (``flow_defect``). Where that path is long
  (its largest vertex motion above LONG_PATH sizes, so that a vertex would jump more than 2% of
  the size between two of 101 frames), the two shapes may flow to different rungs: up to
  SHORTEN_TRIES pairs of rungs are tried, least flow first, and the shortest clean path is
  kept. Every frame is still a
  frame at every level (coarser levels subsample the finest frame from vertex 0), both ends are
  the inputs exactly, and vertex k is vertex k all the way.

If even the flow path cannot be made clean (an input that crosses itself), the path of the two
with fewer crossing frames is kept.

The check at full resolution of the first choice whose quick frames are clean can be left for
later: ``MRMorph(..., settle=False)`` returns that choice's morph at once, and ``settle()`` gives
the final one (the same morph, a re-timed copy, or the construction run again), which is always
what ``MRMorph(...)`` gives. :func:`pipeline.morph_images` settles beside drawing the first frames.

Baselines (Figures 6 and 9)
---------------------------
``"linear"``: vertex positions. ``"intrinsic"``: Sederberg et al. 1993, angles and lengths of the
fine polygon interpolated with no closing; it returns the OPEN chain of N + 1 points, whose last
point misses the first by the closure gap. ``"intrinsic-affine"``: the gap spread linearly along
the chain. ``"intrinsic-tweak"``: Sederberg's edge tweaking, the smallest weighted change of the
edge lengths that closes the polygon (closed form, two Lagrange multipliers).
"""

import copy
import logging

import numpy as np

from .arap import RigidPath, _quality, common_triangulation
from .errors import InputError
from .flow import Flow
from .geometry import check_points, cyclic_next, extent, require_ccw, signed_area
from .multires import _analyze, check_resolution, from_angle_length, to_angle_length

__all__ = ["MRMorph", "morph", "morph_sequence", "check_method", "METHODS", "MORPH_SINE"]

log = logging.getLogger("pipeline")

#: The morph methods, for ``morph(..., method=...)``.
METHODS = ("mr", "mr-plain", "linear", "intrinsic", "intrinsic-affine", "intrinsic-tweak")

#: A detail triangle with ``|sin(alpha + beta)|`` below this in either shape is interpolated by the
#: ratio rule instead of formula (5). It bounds formula (5)'s length factor by its inverse.
MORPH_SINE = 0.1

#: Coarse polygons whose worst triangle has a shape quality (1: equilateral, 0: flat) below this in
#: either shape are tried only after the others; below ``MIN_COARSE_QUALITY`` they are refused.
GOOD_COARSE_QUALITY = 0.2
MIN_COARSE_QUALITY = 1e-3

#: Times at which a candidate hierarchy is previewed for crossings (19 frames: 9 found measurably
#: fewer crossing-free hierarchies), and the most vertices a preview frame has: finer contours are
#: previewed at the finest level with at most that many vertices, which keeps the search cheap
#: at 10,000 points and more (crossings mostly start at the coarser levels).
PREVIEW_TIMES = np.linspace(0, 1, 21)[1:-1]
PREVIEW_POINTS = 1024
#: The robust morph previews a hierarchy whose quick frames are clean on these, at full
#: resolution (PREVIEW_TIMES among them, and the ends): a crossing between two of the 19 is found
#: too, and the pace is measured.
CHECK_TIMES = np.linspace(0, 1, 41)
#: The preview frames tested first: a candidate that crosses in one of them is rejected at once.
QUICK = slice(2, None, 4)

#: How many choices of coarse vertices are previewed at most (before the robust morph takes the
#: flow path; Norway's pairs at 12,288 points find theirs after 40 to 50), and how many for the MR
#: morph between two flowed shapes (smooth, they rarely need more than two).
SEARCH, INNER_SEARCH = 64, 8

#: The convexity defects (:func:`pipeline.flow.convexity_defect`) tried, least flow first, where
#: the MR morph crosses itself, and the frames the whole path is checked on.
FLOW_RUNGS = (6.0, 3.0, 1.5, 0.8, 0.4, 0.2, 0.1, 0.05, 0.02)
ROBUST_TIMES = np.linspace(0, 1, 101)
#: A morph whose frames grow beyond this times the extent of source and target together runs wild:
#: a hierarchy or a flow path that does is not clean.
WILD_GROW = 1.3
#: A flow path whose largest vertex motion exceeds this many sizes of the inputs is shortened by
#: letting the two shapes flow to different rungs (at most SHORTEN_TRIES pairs of rungs, among the
#: rungs up to two past the one found, one shape flowing at least as far as to it): 1.95 leaves
#: each of 100 evenly paced steps under 2%.
LONG_PATH, SHORTEN_TRIES = 1.95, 12
#: Choices of coarse vertices previewed for each pair of rungs tried when shortening (a pair whose
#: flowed shapes need more is not worth its time: most tried pairs cross in all of them).
SHORTEN_SEARCH = 2
#: The inner MR morph of the flow path is paced by its largest vertex motion over this many frames.
PACE_FRAMES = 41
#: An MR morph in which a vertex would move more than this fraction of the shapes' size between
#: two of 101 frames (measured on CHECK_TIMES) is re-timed so that its largest vertex motion is
#: even: the same frames, shown at other times.
PACE_ABOVE = 0.015

#: Vertex-frames synthesised together; longer runs of times are done block by block, so that the
#: working arrays stay small enough for the caches.
FRAME_BLOCK = 400_000


def _wrap(a):
    """Angles to [-pi, pi)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


def check_times(t):
    """Times as a float64 array, all finite and in [0, 1]."""
    t = np.asarray(t, dtype=np.float64)
    if not np.all(np.isfinite(t)) or np.any(t < 0) or np.any(t > 1):
        raise InputError("t must hold times between 0 and 1")
    return t


def _check_pair(source, target):
    src = check_points(source, name="source", allow_frames=False)
    tgt = check_points(target, name="target", allow_frames=False)
    if src.shape != tgt.shape:
        raise InputError(
            f"source and target must have the same number of vertices, got {len(src)} and {len(tgt)}; "
            "resample both to the same N (pipeline.resample)"
        )
    require_ccw(src, name="source", func="pipeline.morph")
    require_ccw(tgt, name="target", func="pipeline.morph")
    return src, tgt


class LinearPath:
    """Coarse vertices moved in straight lines: the last resort when no rigid path exists."""

    def __init__(self, source, target):
        self.source, self.target = np.asarray(source, float), np.asarray(target, float)

    def __call__(self, t):
        t = np.asarray(t, dtype=np.float64)[..., None, None]
        return (1 - t) * self.source + t * self.target


class _NoCoarse(Exception):
    """No shift makes the polygons of a level positively oriented in both shapes."""


def _crossing(frames):
    """Which frames (T, N, 2) are not simple, by GEOS: the predicate of :mod:`pipeline.metrics`."""
    from .metrics import self_intersecting

    return self_intersecting(frames)


def _largest_moves(frames):
    """The largest move of a vertex between each two consecutive frames (T, N, 2): shape (T - 1,).

    The root of the largest squared move (a quarter of the time of ``np.hypot`` on every move; the
    moves here are far from overflow, and the root is taken of the largest only)."""
    d = np.diff(frames, axis=0)
    d *= d
    return np.sqrt((d[..., 0] + d[..., 1]).max(axis=1))


def _pacing(moved, times, *, above=0.0):
    """How to re-time a morph so that its largest vertex motion is even: (motion fractions, times).

    ``moved``: :func:`_largest_moves` of the frames at increasing ``times`` from 0 to 1; None when
    no vertex moves more than ``above`` between two of them. Re-timed, ``t`` shows the frame at
    ``np.interp(t, *pacing)``.
    """
    if len(moved) == 0 or moved.max() <= above or moved.sum() == 0:
        return None
    cum = np.concatenate([[0.0], np.cumsum(moved + 1e-9 * moved.mean())])  # strictly increasing
    return cum / cum[-1], np.asarray(times, dtype=np.float64)


def _checked_pace(frames, size):
    """The pacing of a clean MR morph from its frames at CHECK_TIMES: None unless a vertex would
    move more than PACE_ABOVE of ``size`` between two of 101 frames."""
    return _pacing(_largest_moves(frames), CHECK_TIMES, above=PACE_ABOVE * size * 100 / (len(CHECK_TIMES) - 1))


def _preview_score(preview, size, times=PREVIEW_TIMES):
    """How bad a previewed hierarchy is: (crossing frames, plus all of them again when the morph runs
    wild, i.e. grows beyond 1.3 times the shapes' extent or moves a vertex by more than 15% of it
    between two of the PREVIEW_TIMES frames; then the largest extent). Smaller is better; 0 first is
    accepted. ``preview`` holds the frames at ``times``: PREVIEW_TIMES, or CHECK_TIMES (whose two
    ends, the inputs themselves, are not counted)."""
    if len(times) == len(CHECK_TIMES):
        crossing = int(_crossing(preview[1:-1]).sum())
        shown = preview[2:-1:2]  # the frames of PREVIEW_TIMES
    else:
        crossing = int(_crossing(preview).sum())
        shown = preview
    grow = float(extent(preview).max()) / size
    jump = float(_largest_moves(shown).max()) / size
    wild = grow > WILD_GROW or jump > 0.15
    return (crossing + (len(preview) if wild else 0), grow)


def _path_faults(path, size):
    """(crossing frames of a flow path on ROBUST_TIMES, ends excluded; whether it grows beyond
    WILD_GROW times ``size``, the extent of source and target together): (0, False) is clean."""
    f = path.frames(ROBUST_TIMES[1:-1])
    return int(_crossing(f).sum()), bool(float(extent(f).max()) > WILD_GROW * size)


def _trailing_zeros(s):
    return (s & -s).bit_length() - 1 if s else 64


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


def _even_step(t):
    """The step of an evenly spaced 1-D ``t`` of more than two times, else None."""
    if t.ndim == 1 and len(t) > 2:
        h = np.diff(t)
        if np.all(np.abs(h - h[0]) <= 1e-12):
            return float(h[0])
    return None


def _phases(phi0, dphi, t, step=None):
    """``exp(i (phi0 + t * dphi))`` for times ``t`` (...) and angles (m,): shape ``t.shape + (m,)``.

    ``step`` is ``_even_step(t)``, found once by the caller. On an evenly spaced 1-D ``t`` (the
    usual case) the phases are ``exp(i (phi0 + t0 dphi))``
    times the powers of one step ``exp(i h dphi)``, taken by doubling: frames ``n .. 2n-1`` are
    frames ``0 .. n-1`` times the step to the power n. That is one complex multiplication per
    value instead of a cosine and a sine, and each value is a product of at most
    ``log2(T) + 1`` rounded factors, so the rounding stays within a few units in the last place.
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
    return np.cos(angle) + 1j * np.sin(angle)


_PACE_SAMPLES = {}  # samples -> the times of _even_paced, made once


def _even_paced(alpha_s, beta_s, alpha_t, beta_t, *, samples=21, slack=5.0):
    """Whether formula (5) moves each removed vertex at an even pace along its coarse segment.

    The side ratios ``sin(beta_t) / sin(alpha_t + beta_t)`` and ``sin(alpha_t) / sin(alpha_t + beta_t)``
    are sampled at ``samples`` times; no step may exceed ``slack`` times the mean step needed to
    go from the first to the last value, plus 1% of the segment. Triangles close to a needle at one
    end (``alpha + beta`` near +-pi) fail it: there the ratios change fastest in the last frames.
    """
    t = _PACE_SAMPLES.get(samples)
    if t is None:
        t = _PACE_SAMPLES.setdefault(samples, np.linspace(0, 1, samples)[:, None])
    a = (1 - t) * alpha_s + t * alpha_t
    b = (1 - t) * beta_s + t * beta_t
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = np.ones(alpha_s.shape, dtype=bool)
        sab = np.sin(a + b)
        for ratio in (np.sin(b) / sab, np.sin(a) / sab):
            steps = np.abs(np.diff(ratio, axis=0))
            mean = np.abs(ratio[-1] - ratio[0]) / (samples - 1)
            ok &= np.all(steps <= slack * mean + 0.01, axis=0)
    return ok


class _DetailPath:
    """How the details of one level move from source to target (precomputed once).

    Points are complex numbers ``x + iy`` here: a turn by ``alpha`` is a product with
    ``exp(i alpha)``. Every removed vertex is ``base + coef * (B - A)`` with, for formula (5),
    ``base = A`` and ``coef = sin(beta) exp(i alpha) / sin(alpha + beta)``; for the ratio rule
    ``base = (A + B) / 2`` and ``coef = (rho_a exp(i alpha) - rho_b exp(-i beta)) / 2``.
    """

    def __init__(self, ds, dt, poly_s, poly_t):
        a_s, c_s, len_s, ca_s, cb_s = _sides(poly_s)
        a_t, c_t, len_t, ca_t, cb_t = _sides(poly_t)
        proper = lambda d: ~d.flat & (np.abs(np.sin(d.alpha + d.beta)) >= MORPH_SINE)  # noqa: E731
        stable = proper(ds) & proper(dt) & (np.sign(ds.alpha) == np.sign(dt.alpha))
        idx = np.flatnonzero(stable)
        stable[idx] = _even_paced(ds.alpha[idx], ds.beta[idx], dt.alpha[idx], dt.beta[idx])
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
        as_complex = lambda v: v[..., 0] + 1j * v[..., 1]  # noqa: E731
        self.off0 = as_complex(c_s - a_s)[o]
        self.doff = as_complex(c_t - a_t)[o] - self.off0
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

        ``step``: ``_even_step(t)``."""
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


class _FlowMorph:
    """The flow path: source flow ``fs``, the MR morph ``inner`` of the flowed shapes, target flow ``ft``.

    Time is shared among the three parts in proportion to their largest vertex motion, and each
    part is paced by it, so that no vertex jumps more between two frames than the path requires.
    """

    def __init__(self, fs, inner, ft):
        self.fs, self.inner, self.ft = fs, inner, ft
        tk = np.linspace(0, 1, PACE_FRAMES)
        moved = _largest_moves(inner.frames(tk))
        self.inner_length = float(moved.sum())
        self._pace = _pacing(moved, tk)
        lengths = np.array([fs.length, self.inner_length, ft.length])
        self.length = float(lengths.sum())  # the largest vertex motion along the whole path
        total = self.length if self.length > 0 else 1.0
        self.t1, self.t2 = lengths[0] / total, 1 - lengths[2] / total

    def frames(self, t):
        """Frames ``t.shape + (N, 2)`` at times in [0, 1]."""
        t = np.asarray(t, dtype=np.float64)
        flat = t.ravel()
        out = np.empty(flat.shape + self.fs.checkpoints.shape[1:])
        t1, t2 = self.t1, self.t2
        lead, tail = flat < t1, flat > t2
        mid = ~(lead | tail)
        if lead.any():
            out[lead] = self.fs.at(flat[lead] / t1)
        if mid.any():
            u = (flat[mid] - t1) / (t2 - t1) if t2 > t1 else np.zeros(mid.sum())
            out[mid] = self.inner.frames(u if self._pace is None else np.interp(u, *self._pace))
        if tail.any():
            out[tail] = self.ft.at((1 - flat[tail]) / (1 - t2))
        return out.reshape(t.shape + out.shape[1:])


class MRMorph:
    """A multiresolution morph between two contours, prepared once for any times and levels.

    Parameters
    ----------
    source, target : ndarray of shape (N, 2), float64
        Counterclockwise contours, ``N = coarse * 2**n``, corresponding vertex by vertex.
    coarse : int, keyword-only
        Number D of coarse vertices (default 3: a triangle).
    shift : int, optional, keyword-only
        Use the coarse vertices ``shift, shift + N/D, ...``; by default they are chosen (see the
        module docstring).
    search : int, keyword-only
        How many choices of coarse vertices to preview at most when ``shift`` is None (1: take
        the first whose coarse polygons are positively oriented).
    robust : bool, keyword-only
        True (default, ``method="mr"``): where no choice of coarse vertices gives a morph whose
        preview is simple, take the flow path (see "The robust morph" in the module docstring), and
        re-time a morph that moves unevenly. False (``method="mr-plain"``): the MR morph alone.
    settle : bool, keyword-only
        True (default): the robust morph is checked whole before it is returned. False: it is
        returned as soon as a choice of coarse vertices previews clean on the few quick frames
        (the expensive check at full resolution is left for :meth:`settle`, which a caller can
        run beside drawing the first frames). Only with ``robust``, without ``shift``.

    Attributes
    ----------
    path : {'mr', 'flow'}
        ``'mr'``: the frames are those of the MR morph of source and target; ``'flow'``: the flow
        path was taken.
    flow_defect : tuple of two floats, or None
        On the flow path, the convexity defects the source and the target flowed to.
    paced : bool
        Whether the MR morph was re-timed to an even pace (its frames shown at other times).
    tried : int
        How many choices of coarse vertices were previewed.
    shift : int
        The cyclic shift applied to both shapes before decomposing (0: the coarse vertices are
        ``0, N/D, 2N/D, ...``).
    rigid_level : int
        The level whose polygon moves as rigidly as possible: 0 (the coarse polygon) unless no
        shift makes the coarse polygons positively oriented in both shapes; then the first finer
        level whose polygons have a triangulation valid in both.
    linear_coarse : bool
        True in the last resort where not even those exist and the coarse polygon moves linearly.
    preview_crossings : int
        Self-intersecting frames among the preview frames of the chosen hierarchy (-1 when not
        previewed).
    source_mr, target_mr : MRCurve
        The decompositions of the shifted shapes.
    coarse_path : RigidPath
        The as-rigid-as-possible path of the coarse polygon.

    Raises
    ------
    InputError
        When N is not ``coarse * 2**n``, a contour is clockwise, or no choice of coarse vertices is
        positively oriented in both shapes.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    >>> circle = np.c_[np.cos(t), np.sin(t)]
    >>> star = circle * (1 + 0.3 * np.cos(5 * t))[:, None]
    >>> m = MRMorph(circle, star)
    >>> frames = m.frames(np.linspace(0, 1, 5))
    >>> frames.shape, m.shift
    ((5, 48, 2), 0)
    >>> bool(np.allclose(frames[-1], star))
    True
    """

    def __init__(self, source, target, *, coarse=3, shift=None, search=SEARCH, robust=True, settle=True):
        src, tgt = _check_pair(source, target)
        n = check_resolution(len(src), coarse, name="source")
        self.coarse = coarse
        self.preview_crossings, self.tried = -1, 1
        self.path, self.flow, self.flow_defect, self._pace = "mr", None, None, None
        self._unsettled = None
        if shift is not None:
            if not isinstance(shift, (int, np.integer)):
                raise InputError(f"shift must be an integer, got {shift!r}")
            self._build(src, tgt, int(shift) % len(src))
            return
        if not isinstance(search, (int, np.integer)) or search < 1:
            raise InputError(f"search must be a positive integer, got {search!r}")
        level = min(n, int(np.floor(np.log2(max(PREVIEW_POINTS // coarse, 1)))))
        size = float(extent(np.concatenate([src, tgt])))
        # the robust morph previews the 39 frames between the ends of CHECK_TIMES (those of
        # PREVIEW_TIMES among them): crossings that fall between the 19 are found too, and the pace
        times = CHECK_TIMES if robust else PREVIEW_TIMES
        later = robust and not settle and search > 1
        best, rejected = self._search(src, tgt, n, search, level, size, times, whole=n if robust else level, later=later)
        if later and best is not None and best[0] is None:  # a choice previews clean quickly: checked by settle()
            self._adopt(self._small_morph(src, tgt, n, best[1], n)[0], best[1])
            self.preview_crossings, self._unsettled = 0, (src, tgt, search, size)
            return
        clean = best is not None and best[0] is not None and best[0][0] == 0
        if robust and clean:
            self._pace = _checked_pace(best[2], size)
        flow_crossing = self._robust(src, tgt) if robust and search > 1 and not clean else -1
        if not clean and flow_crossing != 0:  # nothing clean: the best of all, by whole previews
            for choice in rejected:
                score = _preview_score(self._preview(src, tgt, n, choice, level, times), size, times)
                if best is None or score < best[0]:
                    best = (score, choice, None)
        elif best is None:  # the flow path is clean; the hierarchy behind the attributes: the first choice
            best = (_preview_score(self._preview(src, tgt, n, rejected[0], level, times), size, times), rejected[0], None)
        small, self._small = getattr(self, "_small", None), None
        if small is not None and small[0] == (best[1], n):  # the last preview showed every vertex: it is the morph
            self._adopt(small[1], best[1])
        else:
            self._build(src, tgt, *best[1])
        if best[0] is not None:
            self.preview_crossings = best[0][0]
        if self.flow is not None and flow_crossing > 0:  # neither is clean: the one that crosses less
            if int(_crossing(self._mr_frames(ROBUST_TIMES[1:-1], self.levels)).sum()) <= flow_crossing:
                self.flow = None
        if self.flow is not None:
            self.path = "flow"
        self._say(flow_crossing)

    def _adopt(self, small, choice):
        """Become the morph that a preview at full resolution of ``choice`` built (on the shifted shapes)."""
        self.__dict__.update({k: v for k, v in vars(small).items() if k not in ("path", "flow", "_pace", "_unsettled")})
        self.shift, self.rigid_level, self.linear_coarse = choice
        self._small = None

    @property
    def settled(self):
        """Whether the morph is final (False only for ``settle=False`` before :meth:`settle`)."""
        return self._unsettled is None

    def settle(self):
        """The final morph: this one when its check at full resolution is clean and it moves evenly.

        For a morph made with ``settle=False``: its choice of coarse vertices is checked on the
        CHECK_TIMES frames at full resolution, as the constructor would have. Clean and evenly
        paced, the morph is final as it is and is returned itself; clean but uneven, a copy is
        returned, re-timed; not clean, the whole construction is run again (the search goes on,
        and the flow path may be taken). Either way the result equals ``MRMorph(source, target,
        coarse=coarse)``. The morph itself is never changed, so that frames may be drawn from it
        meanwhile. A settled morph returns itself.
        """
        if self._unsettled is None:
            return self
        src, tgt, search, size = self._unsettled
        frames = self._mr_frames(CHECK_TIMES, self.levels)  # what the constructor's check would have computed
        if _preview_score(frames, size, CHECK_TIMES)[0] != 0:
            return MRMorph(src, tgt, coarse=self.coarse, search=search)
        pace = _checked_pace(frames, size)
        if pace is None:  # final as it is (only the mark changes: the frames do not)
            self._unsettled = None
            self._say()
            return self
        final = copy.copy(self)
        final._unsettled, final._pace = None, pace
        final._say()
        return final

    def _say(self, flow_crossing=0):
        """Log what the morph chose, once it is final."""
        if self.flow is not None:
            log.info("the MR morph crosses itself: the shapes flow to convexity defects %g and %g first%s", *self.flow_defect,
                     "" if flow_crossing == 0 else f" ({flow_crossing} crossing frames of {len(ROBUST_TIMES) - 2} remain)")
        elif self._pace is not None:
            log.info("the MR morph is re-timed: a vertex would jump more than %g of the size between frames", PACE_ABOVE)
        if self.shift or self.rigid_level or self.linear_coarse:
            log.info("coarse vertices shifted by %d, rigid level %d%s (preview crossings: %d)", self.shift,
                     self.rigid_level, ", linear coarse path" if self.linear_coarse else "", self.preview_crossings)

    def _search(self, src, tgt, n, search, level, size, times=PREVIEW_TIMES, whole=None, later=False):
        """Preview up to ``search`` choices of coarse vertices; stop at the first clean one.

        Each choice is previewed on the QUICK frames of PREVIEW_TIMES at ``level`` first, and only
        if those are simple on all of ``times``, at level ``whole`` (default: ``level``). Returns
        ``(best, rejected)``: best = (preview score, choice, frames) of those previewed whole, or
        None; rejected: the choices that crossed in the quick frames. Sets ``self.tried``. With
        ``later``, the first choice whose quick frames are simple ends the search unchecked:
        best = (None, choice, None).
        """
        best, rejected, whole = None, [], level if whole is None else whole
        for tried, choice in enumerate(self._choices(src, tgt, n), start=1):
            self.tried = tried
            if search == 1:
                return (None, choice, None), rejected
            # most candidates cross in many frames: a few spread-out frames reject them cheaply, and
            # only a candidate that passes is previewed whole (the choice is the same either way)
            if _crossing(self._preview(src, tgt, n, choice, level, PREVIEW_TIMES[QUICK])).any():
                rejected.append(choice)
            elif later:
                return (None, choice, None), rejected
            else:
                frames = self._preview(src, tgt, n, choice, whole, times)
                score = _preview_score(frames, size, times)
                if best is None or score < best[0]:
                    best = (score, choice, frames)
                if score[0] == 0:
                    break
            if tried >= search:
                break
        return best, rejected

    def _robust(self, src, tgt):
        """Source -> (flow) -> flowed source -> (MR) -> flowed target -> (flow, backwards) -> target.

        Both shapes flow towards convex (:mod:`pipeline.flow`; the flow never crosses itself), and
        the least flow is taken, from the ladder FLOW_RUNGS of convexity defects, for which the MR
        morph of the flowed shapes previews clean and the whole path checks clean on ROBUST_TIMES
        frames at full resolution (the two ends are the inputs and not checked) and does not grow
        beyond WILD_GROW. Returns the number of crossing frames of the path taken (-1 when none
        could be built).
        """
        flows = Flow(src), Flow(tgt)
        best, last, size = None, None, extent(np.concatenate([src, tgt]))
        for i, rung in enumerate(FLOW_RUNGS):
            fs, ft = flows[0].until(rung), flows[1].until(rung)
            if last is not None and (len(fs.motion), len(ft.motion)) == last:
                continue  # both flows stopped short of this rung: the same path again
            last = (len(fs.motion), len(ft.motion))
            path = self._flow_path(fs, ft)
            if path is None:
                continue
            faults = _path_faults(path, size)
            if best is None or faults < best[0]:
                best = (faults, path, (rung, rung))
            if faults == (0, False):
                if path.length > LONG_PATH * size:
                    best = self._shorten(flows, FLOW_RUNGS[: i + 3], rung, best, size)
                break
        if best is None:
            return -1
        self.flow, self.flow_defect = best[1], best[2]
        return best[0][0]

    def _flow_path(self, fs, ft, search=INNER_SEARCH):
        """The flow path through flows ``fs`` and ``ft``, or None if the MR morph between their ends previews crossing."""
        inner = MRMorph(fs.end, ft.end, coarse=self.coarse, search=search, robust=False)
        return None if inner.preview_crossings else _FlowMorph(fs, inner, ft)

    def _shorten(self, flows, rungs, found, best, size):
        """A shorter clean flow path than ``best``'s, the two shapes flowing to different ``rungs``.

        One shape flows at least as far as to ``found`` (the rung of ``best``: with less flow on
        both sides the MR morph between them crossed). Pairs of rungs are tried in the order of
        their flows' length, at most SHORTEN_TRIES of them, none whose flows alone are as long as
        the best path; the first clean path shorter than LONG_PATH times ``size`` ends the search.
        Returns the new best ((0, False), path, (source rung, target rung)).
        """
        pairs = sorted((flows[0].until(a).length + flows[1].until(b).length, a, b)
                       for a in rungs for b in rungs if a != b and min(a, b) <= found)
        for _, a, b in [p for p in pairs if p[0] < best[1].length][:SHORTEN_TRIES]:
            if best[1].length <= LONG_PATH * size:
                break
            path = self._flow_path(flows[0].until(a), flows[1].until(b), SHORTEN_SEARCH)
            if path is None or path.length >= best[1].length:
                continue
            if _path_faults(path, size) == (0, False):
                best = ((0, False), path, (a, b))
        return best

    def _preview(self, src, tgt, n, choice, level, times=PREVIEW_TIMES):
        """The frames at ``times``, at ``level``, of the hierarchy ``choice`` = (shift, rigid, linear).

        The same frames as the full morph's, from a morph of the contours subsampled to the one level
        the frames need: the polygon of level j of a shifted hierarchy is the shifted contour
        subsampled, and its details depend on nothing finer. A preview thus costs the few hundred
        points it shows, not the whole contour. The small morph of the last choice is kept, so
        that previewing it again at other times costs only those frames.
        """
        small, upto, level = self._small_morph(src, tgt, n, choice, level)
        f = small.frames(times)  # its finest level is level `upto` of the full morph
        return np.roll(f, choice[0] // 2 ** (n - upto), axis=-2)[..., :: 2 ** (upto - level), :]

    def _small_morph(self, src, tgt, n, choice, level):
        """The morph of :meth:`_preview` for ``choice`` at ``level`` (kept for the next call):
        (morph, the level of the full morph that is its finest, the level shown)."""
        shift, rigid, linear = choice
        level = max(level, rigid)
        upto = max(level, n - _trailing_zeros(shift)) if shift else level
        stride = 2 ** (n - upto)  # the shift is a multiple of it
        cached = getattr(self, "_small", None)
        if cached is not None and cached[0] == (choice, level):
            return cached[1], upto, level
        small = MRMorph.__new__(MRMorph)
        small.coarse, small.preview_crossings, small.path, small.flow, small._pace = self.coarse, -1, "mr", None, None
        small._unsettled = None
        small._build(np.roll(src, -shift, axis=0)[::stride], np.roll(tgt, -shift, axis=0)[::stride], 0, rigid, linear)
        self._small = ((choice, level), small)
        return small, upto, level

    def _choices(self, src, tgt, n):
        """(shift, rigid level, linear) choices to try, best first.

        The coarse polygon itself first; only if no shift makes it positively oriented in both
        shapes, the polygons of levels 1, 2, 3 (6, 12, 24 vertices for D = 3), moved as rigidly as
        possible on a triangulation valid in both shapes. As a last resort (24 of the 980,000 pairs
        of MPEG-7 images, spirals all) the least inverted coarse polygons move linearly: they pass
        through a flat polygon on the way, but never through a reflection.
        """
        for rigid in range(0, min(n, 3) + 1):
            try:
                for s in self._candidates(src, tgt, n, rigid):
                    yield s, rigid, False
                return
            except _NoCoarse:
                continue
        step = 2**n
        idx = (np.arange(step)[:, None] + step * np.arange(self.coarse)) % len(src)
        q = np.minimum(signed_area(src[idx]), signed_area(tgt[idx]))
        for s in np.argsort(-q, kind="stable"):
            yield int(s), 0, True

    def _candidates(self, src, tgt, n, rigid=0):
        """Shifts whose level-``rigid`` polygons are positively oriented in both shapes (a valid common
        triangulation), best first, lazily: first the well-shaped ones, then the poorly shaped ones,
        each in order of the power of two that divides the shift (so that coarse levels keep vertex
        0), then of the shift. Raises _NoCoarse when there is none.
        """
        d, step = self.coarse * 2**rigid, 2 ** (n - rigid)
        shifts = np.arange(step)
        low_bit = np.bitwise_and(shifts, -shifts)  # 2**(trailing zeros); 0 for the shift 0
        zeros = np.where(shifts > 0, np.log2(np.maximum(low_bit, 1)), 64)
        order = np.lexsort((shifts, -zeros))  # the last key first
        idx = (shifts[:, None] + step * np.arange(d)) % len(src)
        if d == 3:  # one triangle: every shift's quality at once
            tri = np.array([[0, 1, 2]])
            q = np.minimum(_quality(src[idx], tri), _quality(tgt[idx], tri))[:, 0]
            quality = q.__getitem__
        else:

            def quality(s):
                tri = common_triangulation(src[idx[s]], tgt[idx[s]])
                return -1.0 if tri is None else float(np.minimum(_quality(src[idx[s]], tri), _quality(tgt[idx[s]], tri)).min())

        poor, found = [], False
        for s in order if d == 3 else order[:256]:  # a triangulation per shift costs more for D > 3
            q_s = quality(s)
            if q_s >= GOOD_COARSE_QUALITY:
                found = True
                yield int(s)
            elif q_s > MIN_COARSE_QUALITY:
                poor.append(int(s))
        if not poor and not found:
            raise _NoCoarse()
        yield from poor

    def _build(self, src, tgt, shift, rigid=0, linear=False):
        self.shift, self.rigid_level, self.linear_coarse = shift, rigid, linear
        n = check_resolution(len(src), self.coarse, name="source")
        self.source_mr, self._polys_s = _analyze(np.roll(src, -shift, axis=0), n)
        self.target_mr, self._polys_t = _analyze(np.roll(tgt, -shift, axis=0), n)
        s0, t0 = self._polys_s[rigid], self._polys_t[rigid]
        self.coarse_path = LinearPath(self._polys_s[0], self._polys_t[0]) if linear else RigidPath(s0, t0)
        self._details = [None] * n  # built when a frame first needs the level (a preview needs few)

    def _detail(self, j):
        """How the details of level j move (level j to j + 1), built on first use."""
        if self._details[j] is None:
            self._details[j] = _DetailPath(self.source_mr.details[j], self.target_mr.details[j],
                                           self._polys_s[j + 1], self._polys_t[j + 1])
        return self._details[j]

    @property
    def paced(self):
        """Whether the MR morph is re-timed to an even pace."""
        return self._pace is not None

    @property
    def levels(self):
        """The finest level ``n`` (``N = D * 2**n``)."""
        return self.source_mr.levels

    @property
    def rules(self):
        """How many details per level use formula (5), the ratio rule and the offset rule."""
        return [self._detail(j).counts for j in range(self.rigid_level, self.levels)]

    def frames(self, t, *, level=None):
        """The morph at times ``t``, synthesised up to ``level``.

        Parameters
        ----------
        t : float or ndarray of shape (T,)
            Times in [0, 1]: 0 gives the source, 1 the target.
        level : int, optional, keyword-only
            Level of detail, ``0 <= level <= levels``; the finest when None.

        Returns
        -------
        frames : ndarray of shape ``t.shape + (D * 2**level, 2)``, float64
            Every ``2**(levels - level)``-th vertex of the finest frame, from vertex 0. With
            ``shift = 0`` this is the level's polygon of the hierarchy, synthesised no further.
            With a shift whose lowest set bit is ``2**z``, the hierarchy's polygons only contain
            vertex 0 from level ``levels - z`` up, so coarser frames are synthesised to that level
            and subsampled.
        """
        t = check_times(t)
        level = self.source_mr._level(level)
        if self.flow is not None:  # the finest frames of the flow path, subsampled from vertex 0
            return self.flow.frames(t)[..., :: 2 ** (self.levels - level), :]
        return self._mr_frames(t if self._pace is None else np.interp(t, *self._pace), level)

    def _mr_frames(self, t, level):
        """The multiresolution morph's frames at checked times ``t``, up to ``level``."""
        block = max(4, FRAME_BLOCK // (self.coarse * 2**level))
        if t.ndim == 1 and len(t) > block:  # blocks of frames stay in cache: 25% faster at 12288 points
            out = np.empty(t.shape + (self.coarse * 2**level, 2))
            for i in range(0, len(t), block):
                out[i : i + block] = self._mr_frames(t[i : i + block], level)
            return out
        upto = max(level, self.levels - _trailing_zeros(self.shift)) if self.shift else level
        upto = max(upto, self.rigid_level)
        coarse = self.coarse_path(t)
        p = coarse[..., 0] + 1j * coarse[..., 1]  # complex x + iy from here to the end
        step = _even_step(t)
        for d in map(self._detail, range(self.rigid_level, upto)):
            fine = np.empty(p.shape[:-1] + (2 * p.shape[-1],), dtype=np.complex128)
            fine[..., 0::2] = p
            d.apex(p, t, out=fine[..., 1::2], step=step)
            p = fine
        roll = self.shift // 2 ** (self.levels - upto)
        if roll:
            p = np.roll(p, roll, axis=-1)
        p = np.ascontiguousarray(p[..., :: 2 ** (upto - level)])
        return p.view(np.float64).reshape(p.shape + (2,))


def _linear(src, tgt, t):
    tt = t[..., None, None]
    return (1 - tt) * src + tt * tgt


def _intrinsic_chain(src, tgt, t):
    """Sederberg's intrinsic interpolation: the open chain (..., N + 1, 2) and the edge data."""
    th_s, l_s = to_angle_length(src)
    th_t, l_t = to_angle_length(tgt)
    tt = t[..., None]
    theta = (1 - tt) * th_s + tt * th_t
    lengths = (1 - tt) * l_s + tt * l_t
    d_s, d_t = src[1] - src[0], tgt[1] - tgt[0]
    phi_s = np.arctan2(d_s[1], d_s[0])
    direction = phi_s + t * _wrap(np.arctan2(d_t[1], d_t[0]) - phi_s)
    anchor = (1 - t)[..., None] * src[0] + t[..., None] * tgt[0]
    chain = from_angle_length(theta, lengths, anchor=anchor, direction=direction, closed=False)
    return chain, lengths, l_s, l_t


def _intrinsic_affine(src, tgt, t):
    chain, *_ = _intrinsic_chain(src, tgt, t)
    n = len(src)
    gap = chain[..., -1:, :] - chain[..., :1, :]
    return chain[..., :-1, :] - (np.arange(n) / n)[:, None] * gap


def _intrinsic_tweak(src, tgt, t):
    """Edge tweaking (Sederberg et al. 1993): minimise sum S_k**2 / w_k subject to closure."""
    chain, lengths, l_s, l_t = _intrinsic_chain(src, tgt, t)
    edges = np.diff(chain, axis=-2)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(lengths[..., None] > 0, edges / lengths[..., None], 0.0)
    diff = np.abs(l_s - l_t)
    tol = max(1e-4 * diff.max(), 1e-9 * l_s.mean())
    w = np.maximum(diff, tol) ** 2  # weights: edges that change more may change more
    c, s = unit[..., 0], unit[..., 1]
    gap = np.stack([edges[..., 0].sum(axis=-1), edges[..., 1].sum(axis=-1)], axis=-1)  # what the chain misses the start by
    m00, m01, m11 = (w * c * c).sum(-1), (w * c * s).sum(-1), (w * s * s).sum(-1)
    det = m00 * m11 - m01**2
    det = np.where(det > 0, det, 1.0)
    mu0 = (m11 * gap[..., 0] - m01 * gap[..., 1]) / det
    mu1 = (m00 * gap[..., 1] - m01 * gap[..., 0]) / det
    tweak = -w * (mu0[..., None] * c + mu1[..., None] * s)
    closed_edges = (lengths + tweak)[..., None] * unit
    start = chain[..., :1, :]
    return np.concatenate([start, start + np.cumsum(closed_edges[..., :-1, :], axis=-2)], axis=-2)


_BASELINES = {
    "linear": _linear,
    "intrinsic": lambda s, g, t: _intrinsic_chain(s, g, t)[0],
    "intrinsic-affine": _intrinsic_affine,
    "intrinsic-tweak": _intrinsic_tweak,
}


def check_method(method):
    """Raise an InputError naming the valid methods unless ``method`` is one of :data:`METHODS`."""
    if method not in METHODS:
        valid = ", ".join(repr(m) for m in METHODS)
        raise InputError(f"{method!r} is not a valid method, must be one of {valid}")
    return method


def morph(source, target, t, *, method="mr", level=None, coarse=3):
    """Morph ``source`` into ``target``: the frames at times ``t``, all computed together.

    Parameters
    ----------
    source, target : ndarray of shape (N, 2), float64
        Counterclockwise contours corresponding vertex by vertex; ``N = coarse * 2**n`` for
        ``method="mr"`` or whenever ``level`` is given.
    t : float or ndarray of shape (T,)
        Times in [0, 1].
    method : {'mr', 'linear', 'intrinsic', 'intrinsic-affine', 'intrinsic-tweak'}, keyword-only
        ``'mr'``: the multiresolution morph of the paper; the others are the baselines (see the
        module docstring).
    level : int, optional, keyword-only
        Level of detail of the frames, M = ``coarse * 2**level`` vertices (finest when None). For
        the baselines this subsamples every ``2**(n - level)``-th vertex.
    coarse : int, keyword-only
        Number of coarse vertices D.

    Returns
    -------
    frames : ndarray of shape ``t.shape + (M, 2)``, float64
        ``M = N`` (or ``coarse * 2**level``); ``M = N + 1`` for ``'intrinsic'``, whose frames are
        open chains.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    >>> a, b = np.c_[np.cos(t), np.sin(t)], np.c_[2 * np.cos(t), np.sin(t)]
    >>> morph(a, b, [0.0, 0.5, 1.0]).shape
    (3, 24, 2)
    >>> morph(a, b, 0.5, method="linear", level=1).shape
    (6, 2)
    >>> morph(a, b, 0.5, method="cubic")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipeline.errors.InputError: 'cubic' is not a valid method, must be one of 'mr', 'mr-plain', 'linear', ...
    """
    check_method(method)
    t = check_times(t)
    if method in ("mr", "mr-plain"):
        return MRMorph(source, target, coarse=coarse, robust=method == "mr").frames(t, level=level)
    src, tgt = _check_pair(source, target)
    frames = _BASELINES[method](src, tgt, t)
    if level is not None:
        n = check_resolution(len(src), coarse, name="source")
        if not isinstance(level, (int, np.integer)) or not 0 <= level <= n:
            raise InputError(f"level must be an integer from 0 to {n}, got {level!r}")
        frames = frames[..., :: 2 ** (n - level), :]
    return frames


def morph_sequence(keyframes, frames_per_transition, **options):
    """Morph through a sequence of key shapes (the paper's crocodile - hedgehog - sea horse).

    Parameters
    ----------
    keyframes : sequence of ndarray of shape (N, 2), float64
        Two or more contours with the same N, corresponding vertex by vertex.
    frames_per_transition : int
        Frames from one key to the next (the key itself included, the next one not).
    **options
        Passed to :func:`morph` (``method``, ``level``, ``coarse``).

    Returns
    -------
    frames : ndarray of shape ((K - 1) * frames_per_transition + 1, M, 2), float64
        Frame ``i * frames_per_transition`` is key i exactly: the sequence is continuous at the keys.

    Examples
    --------
    >>> t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    >>> keys = [np.c_[s * np.cos(t), np.sin(t)] for s in (1, 2, 3)]
    >>> morph_sequence(keys, 10).shape
    (21, 24, 2)
    """
    keys = list(keyframes)
    if len(keys) < 2:
        raise InputError(f"a sequence needs at least 2 key shapes, got {len(keys)}")
    f = frames_per_transition
    if not isinstance(f, (int, np.integer)) or f < 1:
        raise InputError(f"frames_per_transition must be a positive integer, got {f!r}")
    t = np.arange(f) / f
    parts = [morph(a, b, t, **options) for a, b in zip(keys[:-1], keys[1:])]
    parts.append(morph(keys[-2], keys[-1], np.array([1.0]), **options))
    return np.concatenate(parts, axis=0)
