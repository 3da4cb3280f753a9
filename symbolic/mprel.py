"""MPREl: the largest-area origin-centred ellipse inside the MPRE region, with its certificate.

The ellipse is h = d - (a beta^2 + b beta r + c r^2) >= 0, d = 1, in the (beta [rad], r [rad/s])
plane. The region is the connected part of the plane around the origin that the walls (the four
MPRE curves and the lines beta = +-beta_max, as polylines) enclose. The ellipse is convex and
holds the origin, so it lies inside the region exactly when no wall point is strictly inside it:
the fit constrains q = a beta^2 + b beta r + c r^2 >= 1 at every wall node. That is linear in
(a, b, c), but the area pi / sqrt(ac - b^2/4) is maximised at a vertex of that polyhedron and
has a local maximum at many of them, so a coarse search over orientation and axis ratio (scale
exact) seeds a Nelder-Mead search from the best shape of each orientation sector. The certificate then checks (1) h <= tol at
every node and, exactly, on every polyline segment between nodes, and (2) independently, on a
raster: flood-fill the region from the origin and find no ellipse grid point outside it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.optimize import minimize

from ..vehicles.config import Ellipse

# Largest h allowed on the walls after the fit is scaled onto them [-] (d = 1): float rounding.
H_TOL = 1e-12


@dataclass(frozen=True)
class FitSettings:
    """How the ellipse is fitted and certified."""

    n_starts: int = 12  # orientation sectors, one local search from each
    search_theta: int = 180  # coarse search: orientations over [0, pi)
    search_aspect: int = 60  # coarse search: minor/major axis ratios, log-spaced
    min_aspect: float = 0.02  # smallest minor/major ratio searched [-]
    line_spacing: float = 2e-3  # node spacing on the lines beta = +-beta_max [rad/s]
    grid_spacing: float = 2.5e-3  # raster cell of the dense grid check [rad and rad/s]


def nodes(walls: list[np.ndarray]) -> np.ndarray:
    """All wall nodes stacked, (n, 2)."""
    return np.concatenate(walls)


def node_spacing(walls: list[np.ndarray]) -> float:
    """Largest distance between consecutive nodes of any wall [in the (beta, r) plane]."""
    return max(float(np.max(np.hypot(*np.diff(w, axis=0).T))) for w in walls if len(w) > 1)


def quad(points: np.ndarray, abc) -> np.ndarray:
    """q = a beta^2 + b beta r + c r^2 at each point."""
    a, b, c = abc
    beta, r = points[:, 0], points[:, 1]
    return a * beta * beta + b * beta * r + c * r * r


def segment_min_q(walls: list[np.ndarray], abc) -> float:
    """Exact minimum of q over every straight segment between consecutive wall nodes.

    Along a segment p0 + t (p1 - p0), q is a convex quadratic in t: its minimum on [0, 1] is at
    the clipped vertex.
    """
    a, b, c = abc
    Q = np.array([[a, b / 2], [b / 2, c]])
    best = math.inf
    for w in walls:
        p0, step = w[:-1], np.diff(w, axis=0)
        qa = np.einsum("ij,jk,ik->i", step, Q, step)
        qb = np.einsum("ij,jk,ik->i", p0, Q, step)
        t = np.clip(np.divide(-qb, qa, out=np.zeros_like(qa), where=qa > 0), 0.0, 1.0)
        p = p0 + t[:, None] * step
        best = min(best, float(np.min(quad(p, abc))), float(np.min(quad(w, abc))))
    return best


def coarse_search(points: np.ndarray, n_theta: int, n_aspect: int, min_aspect: float):
    """Brute force over shapes: for each orientation theta and axis ratio k, the scale that
    puts the nearest point on the ellipse is exact, so (theta, k, scale) covers all (a, b, c).

    Returns (area [n_theta, n_aspect], theta, aspect, scale) with q = s * q0.
    """
    theta = np.arange(n_theta) * (math.pi / n_theta)
    aspect = np.geomspace(min_aspect, 1.0, n_aspect)
    area = np.empty((n_theta, n_aspect))
    scale = np.empty((n_theta, n_aspect))
    for i, th in enumerate(theta):
        along = (points @ np.array([math.cos(th), math.sin(th)])) ** 2
        across = (points @ np.array([-math.sin(th), math.cos(th)])) ** 2
        # q0 = along + across / k^2; the largest feasible ellipse has min q0 / s = 1
        s_min = np.min(along[:, None] + across[:, None] / aspect[None, :] ** 2, axis=0)
        scale[i] = 1.0 / s_min
        area[i] = math.pi * s_min * aspect  # pi / sqrt(det(Q0 / s_min)), det Q0 = 1/k^2
    return area, theta, aspect, scale


def shape_to_abc(theta: float, aspect: float, scale: float) -> tuple[float, float, float]:
    """(a, b, c) of q = scale (along^2 + across^2 / aspect^2) at orientation theta."""
    u = np.array([math.cos(theta), math.sin(theta)])
    v = np.array([-math.sin(theta), math.cos(theta)])
    Q = scale * (np.outer(u, u) + np.outer(v, v) / aspect**2)
    return float(Q[0, 0]), float(2 * Q[0, 1]), float(Q[1, 1])


def brute_force(points: np.ndarray, n_theta: int = 720, n_aspect: int = 400,
                min_aspect: float = 0.02) -> Ellipse:
    """The best ellipse of a (theta, aspect) grid search on these points, scale exact."""
    area, theta, aspect, scale = coarse_search(points, n_theta, n_aspect, min_aspect)
    i, j = np.unravel_index(np.argmax(area), area.shape)
    return Ellipse(*shape_to_abc(theta[i], aspect[j], scale[i, j]))


def touching(walls: list[np.ndarray], abc, rel_tol: float = 1e-6) -> list[int]:
    """Indices of the walls the ellipse touches: exact segment minimum of q within rel_tol of
    the overall minimum."""
    mins = [segment_min_q([w], abc) for w in walls]
    return [i for i, m in enumerate(mins) if m <= min(mins) * (1 + rel_tol)]


def _area(params: np.ndarray, points: np.ndarray) -> float:
    """Area of the largest ellipse of orientation theta and axis ratio exp(log_k) [rad^2/s]."""
    theta, log_k = params
    k = math.exp(min(log_k, 0.0))  # the major axis is along theta: k <= 1
    along = (points @ np.array([math.cos(theta), math.sin(theta)])) ** 2
    across = (points @ np.array([-math.sin(theta), math.cos(theta)])) ** 2
    return math.pi * k * float(np.min(along + across / (k * k)))


@dataclass(frozen=True)
class FitResult:
    """The fitted ellipse and how the starts went."""

    ellipse: Ellipse
    start_areas: tuple[float, ...]  # area reached from each start [rad^2/s], after scaling
    n_points: int  # wall nodes on the region's edge, the fit's constraints
    scale_loss: float  # relative area given up to put the exact segment minimum at q = 1


def _scaled_onto(walls: list[np.ndarray], abc) -> Ellipse:
    """Scale (a, b, c) so that min q over the wall polylines (segments included) is exactly 1."""
    q_min = segment_min_q(walls, abc)
    e = Ellipse(*(float(v / q_min) for v in abc))
    # rounding can leave min q a few ulp below 1: nudge until it is not
    while segment_min_q(walls, (e.a, e.b, e.c)) < 1.0:
        e = Ellipse(*(math.nextafter(v, math.inf) for v in (e.a, e.b, e.c)))
    return e


def edge_nodes(walls: list[np.ndarray], beta_max: float, spacing: float) -> np.ndarray:
    """The wall nodes next to the region (within one raster cell of it).

    Nodes hidden behind another wall (curve pieces past an intersection, line pieces beyond the
    curves) can never be the first thing an ellipse grown from the origin touches, so the fit
    leaves them out; the certificate still checks every node and segment.
    """
    b_mid, r_mid, _, region, _ = region_raster(walls, spacing, beta_max)
    near = ndimage.binary_dilation(region, structure=np.ones((3, 3), bool), iterations=2)
    pts = nodes(walls)
    ib = np.clip(np.round((pts[:, 0] - b_mid[0]) / spacing).astype(int), 0, len(b_mid) - 1)
    ir = np.clip(np.round((pts[:, 1] - r_mid[0]) / spacing).astype(int), 0, len(r_mid) - 1)
    return pts[near[ib, ir]]


def fit_ellipse(walls: list[np.ndarray], beta_max: float,
                settings: FitSettings = FitSettings()) -> FitResult:
    """The largest-area origin-centred ellipse with no wall point inside, d = 1.

    A coarse (theta, aspect) search, then Nelder-Mead on (theta, log aspect) from the best
    shape of each of ``n_starts`` orientation sectors (the area has many local maxima: every
    choice of touching nodes is one); the scale is exact throughout.
    """
    points = edge_nodes(walls, beta_max, settings.grid_spacing)
    area, theta, aspect, _ = coarse_search(points, settings.search_theta,
                                           settings.search_aspect, settings.min_aspect)
    results = []
    for sector in np.array_split(np.arange(len(theta)), settings.n_starts):
        i, j = np.unravel_index(np.argmax(area[sector]), area[sector].shape)
        x0 = np.array([theta[sector][i], math.log(aspect[j])])
        sol = minimize(lambda p: -_area(p, points), x0, method="Nelder-Mead",
                       options={"xatol": 1e-12, "fatol": 1e-15, "maxiter": 4000})
        th, log_k = sol.x
        k = math.exp(min(log_k, 0.0))
        s = 1.0 / (_area(sol.x, points) / (math.pi * k))
        raw = shape_to_abc(th, k, s)
        results.append((_scaled_onto(walls, raw), raw))
    best, raw = max(results, key=lambda er: er[0].area)
    loss = 1.0 - best.area / Ellipse(*raw).area
    return FitResult(best, tuple(e.area for e, _ in results), len(points), loss)


@dataclass(frozen=True)
class Certificate:
    """The fitted ellipse checked against the region it must lie in."""

    n_nodes: int  # wall nodes checked
    node_spacing: float  # largest gap between consecutive wall nodes [(beta, r) plane]
    max_h_nodes: float  # largest h at a node [-]; must be <= H_TOL
    max_h_segments: float  # largest h anywhere on the wall polylines, exact [-]
    tol: float  # H_TOL
    grid_spacing: float  # raster cell [rad, rad/s]
    grid_points_in_ellipse: int  # raster cell centres with h > 0
    grid_points_outside: int  # of those, in no wall cell and outside the region: must be 0
    grid_points_on_wall: int  # of those, in a cell a wall passes through (the touch points)
    region_closed: bool  # the flood fill from the origin does not reach the raster border
    region_area: float  # raster area of the region [rad^2/s]

    @property
    def ok(self) -> bool:
        """All checks pass."""
        return (self.max_h_nodes <= self.tol and self.max_h_segments <= self.tol
                and self.grid_points_outside == 0 and self.region_closed)


def region_raster(walls: list[np.ndarray], spacing: float, beta_max: float):
    """Raster the walls (cell = spacing) and label the region around the origin.

    Walls are resampled at spacing/4 along their arc length, so a wall never steps past a
    cell diagonally; the region is labelled 4-connected, so it cannot leak through one either.
    Returns (beta centres, r centres, wall mask, region mask, closed).
    """
    r_all = nodes(walls)[:, 1]
    b_edges = np.arange(-beta_max - 4 * spacing, beta_max + 4 * spacing + spacing, spacing)
    r_edges = np.arange(r_all.min() - 4 * spacing, r_all.max() + 4 * spacing + spacing, spacing)
    wall = np.zeros((len(b_edges) - 1, len(r_edges) - 1), dtype=bool)
    for w in walls:
        s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(w, axis=0).T))]
        t = np.linspace(0.0, s[-1], max(2, int(math.ceil(s[-1] / (spacing / 4))) + 1))
        pb, pr = np.interp(t, s, w[:, 0]), np.interp(t, s, w[:, 1])
        ib = np.clip(np.searchsorted(b_edges, pb) - 1, 0, wall.shape[0] - 1)
        ir = np.clip(np.searchsorted(r_edges, pr) - 1, 0, wall.shape[1] - 1)
        wall[ib, ir] = True
    labels, _ = ndimage.label(~wall)  # default structure: 4-connected
    b_mid, r_mid = (b_edges[:-1] + b_edges[1:]) / 2, (r_edges[:-1] + r_edges[1:]) / 2
    origin = labels[np.searchsorted(b_edges, 0.0) - 1, np.searchsorted(r_edges, 0.0) - 1]
    region = labels == origin
    border = np.concatenate([region[0], region[-1], region[:, 0], region[:, -1]])
    return b_mid, r_mid, wall, region, origin != 0 and not border.any()


def certify(walls: list[np.ndarray], ellipse: Ellipse, beta_max: float,
            grid_spacing: float = FitSettings.grid_spacing) -> Certificate:
    """Check the ellipse against the walls (nodes and segments) and on a raster of the region."""
    abc = (ellipse.a, ellipse.b, ellipse.c)
    pts = nodes(walls)
    b_mid, r_mid, wall, region, closed = region_raster(walls, grid_spacing, beta_max)
    B, R = np.meshgrid(b_mid, r_mid, indexing="ij")
    inside = ellipse.h(B, R) > 0
    return Certificate(
        n_nodes=len(pts), node_spacing=node_spacing(walls),
        max_h_nodes=float(ellipse.d - np.min(quad(pts, abc))),
        max_h_segments=float(ellipse.d - segment_min_q(walls, abc)), tol=H_TOL,
        grid_spacing=grid_spacing, grid_points_in_ellipse=int(inside.sum()),
        grid_points_outside=int((inside & ~region & ~wall).sum()),
        grid_points_on_wall=int((inside & wall).sum()), region_closed=bool(closed),
        region_area=float(region.sum() * grid_spacing**2))
