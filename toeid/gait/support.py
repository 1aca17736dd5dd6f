"""Walking phases (Table II), support polygons and the ZMP stability margin.

Per foot the contact is "sole" (flat), "toe" (heel-off on the toe link, toes),
"tip" (heel-off on the sole's front edge, rigid feet), "heel" (rotating about the
heel edge) or "swing". A foot's supporting set is its sole rectangle (heel edge to the
toe joint line with toes, to the tip for rigid feet), the toe joint line for "toe",
the heel line for "heel" and the tip line for "tip". A passive toe link lying on the
ground cannot take a moment about its joint, so it is not part of the supporting set:
a ZMP under it and outside the hull of the supporting sets lets the robot rotate
about the toe joint, Table II's unstable cases 1b, 3b, 5b. (Under the trailing toe in
double support but inside the hull, the other foot carries the moment.) The support polygon is the
convex hull of the supporting sets; the margin is the signed distance from the ZMP to
its boundary (positive inside, negative outside; a line has no inside).

Phase labels name the trailing foot first and the leading foot second (in the paper's
Table II the right foot trails): "SS_sole", "DS_soles", "DS_sole_heel", "DS_toe_sole",
"DS_toe_heel"; rigid feet use the same labels ("toe" = on the sole tip). Others, should
they occur, are "SS_<contact>" or "DS_<trailing>_<leading>".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.gait.plan import FootMotion, FootPoints

__all__ = ["StabilityReport", "assess_stability", "convex_hull", "phase_labels", "signed_distance"]

F64 = NDArray[np.float64]


def convex_hull(points: F64) -> F64:
    """Convex hull of 2-D points, counter-clockwise, without repeated end (monotone chain).

    Args:
        points: (P, 2).

    Returns:
        (H, 2) hull vertices; fewer than 3 for a segment or a point.
    """
    pts = sorted({(round(float(x), 12), round(float(y), 12)) for x, y in points})
    if len(pts) <= 2:
        return np.array(pts, dtype=float).reshape(-1, 2)

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def signed_distance(polygon: F64, points: F64) -> F64:
    """Signed distance of points to a convex polygon's boundary (positive inside).

    Args:
        polygon: (H, 2) counter-clockwise vertices (H ≥ 1).
        points: (N, 2).

    Returns:
        (N,) [m]; for a segment or point the (negative) distance to it.
    """
    p = np.asarray(points, dtype=float)
    h = polygon.shape[0]
    if h == 1:
        return np.asarray(-np.linalg.norm(p - polygon[0], axis=1), dtype=np.float64)
    edges = [(polygon[k], polygon[(k + 1) % h]) for k in range(h if h > 2 else 1)]
    dist = np.full(p.shape[0], np.inf)
    inside = np.ones(p.shape[0], dtype=bool)
    for a, b in edges:
        d = b - a
        rel = p - a
        s = np.clip((rel @ d) / (d @ d), 0.0, 1.0)
        dist = np.minimum(dist, np.linalg.norm(rel - s[:, None] * d, axis=1))
        inside &= (d[0] * rel[:, 1] - d[1] * rel[:, 0]) > 0
    if h < 3:
        inside[:] = False
    return np.where(inside, dist, -dist)


def _rect(x0: float, x1: float, y: float, w: float) -> F64:
    return np.array([[x0, y - w / 2], [x1, y - w / 2], [x1, y + w / 2], [x0, y + w / 2]])


def _line(x: float, y: float, w: float) -> F64:
    return np.array([[x, y - w / 2], [x, y + w / 2]])


def _support_keys(foot: FootPoints, feet: dict[str, FootMotion]) -> list[tuple[object, ...]]:
    """Per sample, what identifies its support polygon: per foot the contact and where.

    A flat sole is identified by its ankle (x, y), a rotating foot by its pivot's
    ground x (fixed during the rotation) and y, a swinging foot by its contact alone;
    positions are rounded to 1e-9 m. Computed over the arrays, rounded with Python's
    ``round`` once per distinct value.
    """
    rounded: dict[float, float] = {}

    def r9(values: F64) -> list[float]:
        out = []
        for v in values.tolist():
            if v not in rounded:
                rounded[v] = round(v, 9)
            out.append(rounded[v])
        return out

    columns: list[list[object]] = []
    for s in ("r", "l"):
        f = feet[s]
        contact = np.asarray(f.contact).astype(str)
        x = np.array(f.pos[:, 0], dtype=np.float64)
        for label in _PIVOTS:
            m = contact == label
            if m.any():
                x[m] = _pivot_x(foot, label, x[m], f.pitch[m])
        xs, ys = r9(x), r9(np.asarray(f.pos[:, 1], dtype=np.float64))
        swing = (contact == "swing").tolist()
        columns.append(contact.tolist())
        columns.append([None if sw else v for sw, v in zip(swing, xs, strict=True)])
        columns.append([None if sw else v for sw, v in zip(swing, ys, strict=True)])
    return list(zip(*columns, strict=True))


#: The point a foot rotates about, by its contact.
_PIVOTS = {"toe": "toe_joint", "tip": "tip", "heel": "heel"}


def _pivot_x(
    foot: FootPoints, contact: str, ankle_x: F64 | float, pitch: F64 | float
) -> F64 | float:
    """Ground x of the pivot of a rotating foot (scalars or arrays) [m].

    Rotations keep the pivot on the ground; it follows from the ankle and the pitch.
    """
    px, pz = getattr(foot, _PIVOTS[contact])
    x: F64 | float = ankle_x + np.cos(pitch) * px + np.sin(pitch) * pz
    return x


def _foot_sets(
    foot: FootPoints, contact: str, ankle_x: float, ankle_y: float, pitch: float
) -> tuple[F64 | None, F64 | None]:
    """(supporting set, passive toe rectangle) of one foot on the ground, world x–y."""
    w = foot.sole_width

    def ground_x(pivot: str) -> float:
        return float(_pivot_x(foot, pivot, ankle_x, pitch))

    toe_x, tip_x, heel_x = foot.toe_joint[0], foot.tip[0], foot.heel[0]
    if contact == "sole":
        front = toe_x if foot.has_toe else tip_x
        passive = _rect(ankle_x + toe_x, ankle_x + tip_x, ankle_y, w) if foot.has_toe else None
        return _rect(ankle_x + heel_x, ankle_x + front, ankle_y, w), passive
    if contact == "toe":
        x = ground_x("toe")
        return _line(x, ankle_y, w), _rect(x, x + (tip_x - toe_x), ankle_y, w)
    if contact == "tip":
        return _line(ground_x("tip"), ankle_y, w), None
    if contact == "heel":
        return _line(ground_x("heel"), ankle_y, w), None
    return None, None


def phase_labels(
    contact_r: NDArray[np.str_],
    contact_l: NDArray[np.str_],
    trailing: NDArray[np.str_] | None = None,
) -> NDArray[np.str_]:
    """Table II phase label per sample (see the module docstring).

    Args:
        contact_r: (N,) right foot contact.
        contact_l: (N,) left foot contact.
        trailing: (N,) "r" or "l", the foot behind (or the next to swing when level).
            ``None`` (contacts only, e.g. a joints file): in double support the trailing
            foot is the one on its toe (``toe``, or a rigid foot's ``tip``) and the
            leading one the one on its heel; two flat soles are ``DS_soles``.

    Returns:
        (N,) labels ``SS_<stance contact>``, ``DS_soles``, ``DS_<trailing>_<leading>``
        (``tip`` reads ``toe``), or ``flight`` when no foot touches the ground.
    """
    names = {"sole": "sole", "toe": "toe", "tip": "toe", "heel": "heel"}
    cr = np.asarray(contact_r).astype(str)
    cl = np.asarray(contact_l).astype(str)
    nr = np.array([names.get(c, c) for c in cr.tolist()], dtype="<U16")
    nl = np.array([names.get(c, c) for c in cl.tolist()], dtype="<U16")
    if trailing is None:
        rank = {"toe": 0, "sole": 1, "heel": 2}
        rr = np.array([rank.get(c, 1) for c in nr.tolist()])
        rl = np.array([rank.get(c, 1) for c in nl.tolist()])
        right_back = rr <= rl
    else:
        right_back = np.asarray(trailing) == "r"
    back = np.where(right_back, nr, nl)
    front = np.where(right_back, nl, nr)
    swing_r, swing_l = cr == "swing", cl == "swing"
    ds = np.char.add(np.char.add("DS_", back), np.char.add("_", front))
    out = np.where((back == "sole") & (front == "sole"), "DS_soles", ds)
    out = np.where(swing_r ^ swing_l, np.char.add("SS_", np.where(swing_r, nl, nr)), out)
    return np.asarray(np.where(swing_r & swing_l, "flight", out), dtype="<U16")


@dataclass(frozen=True)
class StabilityReport:
    """Support polygons, margin and Table II's unstable cases along a walk.

    Attributes:
        polygon_index: (N,) index into ``polygons`` per sample.
        polygons: Support polygons (H, 2), counter-clockwise [m].
        passive_toes: Per polygon, the passive toe rectangles on the ground.
        margin: (N,) signed ZMP distance to the support polygon's boundary [m].
        under_passive_toe: (N,) ZMP outside the polygon and under a grounded passive toe
            link (Table II 1b/3b/5b).
        unstable: (N,) ZMP outside the polygon (margin < 0).
        intervals: (t_start, t_end, reason) of each unstable stretch [s].
    """

    polygon_index: NDArray[np.int64]
    polygons: tuple[F64, ...]
    passive_toes: tuple[tuple[F64, ...], ...]
    margin: F64
    under_passive_toe: NDArray[np.bool_]
    unstable: NDArray[np.bool_]
    intervals: tuple[tuple[float, float, str], ...]


def assess_stability(
    t: F64, foot: FootPoints, feet: dict[str, FootMotion], zmp: F64
) -> StabilityReport:
    """Support polygon per sample, ZMP margin and unstable stretches.

    Args:
        t: (N,) [s].
        foot: Foot points.
        feet: Per side, the foot motion at the samples.
        zmp: (N, 2) [m].

    Returns:
        The report.
    """
    n = t.size
    keys = _support_keys(foot, feet)
    key_index: dict[tuple[object, ...], int] = {}
    polygons: list[F64] = []
    passives: list[tuple[F64, ...]] = []
    idx = np.empty(n, dtype=np.int64)
    for i, k in enumerate(keys):
        if k not in key_index:
            support: list[F64] = []
            passive: list[F64] = []
            for s in ("r", "l"):
                f = feet[s]
                sets, toe = _foot_sets(
                    foot,
                    str(f.contact[i]),
                    float(f.pos[i, 0]),
                    float(f.pos[i, 1]),
                    float(f.pitch[i]),
                )
                if sets is not None:
                    support.append(sets)
                if toe is not None:
                    passive.append(toe)
            key_index[k] = len(polygons)
            polygons.append(convex_hull(np.concatenate(support)))
            passives.append(tuple(passive))
        idx[i] = key_index[k]
    margin = np.empty(n)
    under = np.zeros(n, dtype=bool)
    for j, poly in enumerate(polygons):
        m = idx == j
        margin[m] = signed_distance(poly, zmp[m])
        for rect in passives[j]:
            x0, x1 = rect[:, 0].min(), rect[:, 0].max()
            y0, y1 = rect[:, 1].min(), rect[:, 1].max()
            z = zmp[m]
            under[m] |= (z[:, 0] > x0) & (z[:, 0] < x1) & (z[:, 1] > y0) & (z[:, 1] < y1)
    outside = margin < 0
    under &= outside
    unstable = outside
    intervals: list[tuple[float, float, str]] = []
    i = 0
    while i < n:
        if not unstable[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and unstable[j + 1]:
            j += 1
        worst = float(margin[i : j + 1].min())
        if under[i : j + 1].any():
            why = "ZMP under a passive toe (Table II 1b/3b/5b)"
        else:
            why = "ZMP outside the support polygon"
        intervals.append((float(t[i]), float(t[j]), f"{why}, by up to {-worst * 1000:.1f} mm"))
        i = j + 1
    return StabilityReport(
        polygon_index=idx,
        polygons=tuple(polygons),
        passive_toes=tuple(passives),
        margin=margin,
        under_passive_toe=under,
        unstable=unstable,
        intervals=tuple(intervals),
    )
