"""An independent float64 oracle, written from docs/conventions.md alone: it shares no code
with vkpick (no shared header, no camera code, no intersection test). Camera animation and
view frame, pixel rays through the pixel centres of a glFrustum-style frustum (or fovy),
a float64 ray-triangle test (Moller-Trumbore, not vkpick's watertight test), the eye-depth
clip [n, f], and the tie rule (lowest index on equal t).

Where float64 cannot tell what a float32 caster must answer (a hit point within EDGE_EPS of
a triangle's edge, two hits within TIE_REL of the same t, a hit within CLIP_REL of the
clip bounds), the ray is "uncertain" and any of the candidate answers is accepted; every
other ray has exactly one right answer.

Two hits at the same t are an exact tie, decided by the lowest index alone, where the docs
make the float32 t's provably equal: the same triangle again (identical vertices in the
same order: any caster computes the same t from the same operands), or two triangles whose
every step of the documented test is exact in float32 (exactly_computed)."""
import numpy as np

# A hit point closer than this to an edge (in units of max(t, |origin|, scene extent)) may
# fall on either side in float32: vkpick's frame, ray and vertices are rounded to float32.
EDGE_EPS = 5e-6
# Two hits whose t differ by less than this (relative) may be ordered either way.
TIE_REL = 1e-5
# Hits within this (relative) of the clip bounds (n, f; tmin, tmax) may be clipped either way.
CLIP_REL = 1e-5


def read_obj(path):
    """Triangles (F, 3, 3) float64 of an OBJ file as docs/conventions.md numbers them:
    faces in file order, a k-gon fanned into (v0, vi, vi+1), 1-based or negative indices."""
    verts, tris = [], []
    for line in open(path, encoding="utf-8", errors="replace"):
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "v":
            verts.append([float(c) for c in parts[1:4]])
        elif parts[0] == "f":
            idx = []
            for p in parts[1:]:
                i = int(p.split("/")[0])
                idx.append(i - 1 if i > 0 else len(verts) + i)
            for k in range(1, len(idx) - 1):
                tris.append([idx[0], idx[k], idx[k + 1]])
    v = np.asarray(verts, dtype=np.float32).astype(np.float64)  # vkpick reads floats
    return v[np.asarray(tris, dtype=np.int64)]


class Camera:
    """The camera at time tau (docs/conventions.md, "Camera animation" and "Projection and
    viewport"), in float64."""

    def __init__(self, cam, tau):
        if "eye" in cam:
            o, a = np.array(cam["eye"], float), np.array(cam["at"], float)
        else:
            lam = tau / cam["duration"]
            o = (1 - lam) * np.array(cam["o0"], float) + lam * np.array(cam["o1"], float)
            a = (1 - lam) * np.array(cam["a0"], float) + lam * np.array(cam["a1"], float)
        u = np.array(cam.get("up", [0, 1, 0]), float)
        n = o - a
        self.eye = o
        self.z = n / np.linalg.norm(n)
        un = np.cross(u, n)
        self.x = un / np.linalg.norm(un)
        self.y = np.cross(self.z, self.x)
        self.w, self.h = cam["width"], cam["height"]
        if "frustum" in cam:
            f = cam["frustum"]
            self.l, self.r, self.b, self.t, self.n, self.f = (
                f["l"], f["r"], f["b"], f["t"], f["n"], f["f"])
        else:
            self.n, self.f = cam["near"], cam["far"]
            self.t = self.n * np.tan(np.radians(cam["fovy_deg"]) / 2)
            self.b = -self.t
            self.r = self.t * self.w / self.h
            self.l = -self.r

    def rays(self):
        """Origins and unit directions (w*h, 3), row-major from the top-left pixel."""
        xp, yp = np.meshgrid(np.arange(self.w, dtype=float), np.arange(self.h, dtype=float))
        xn = self.l + (self.r - self.l) * (xp.ravel() + 0.5) / self.w
        yn = self.t - (self.t - self.b) * (yp.ravel() + 0.5) / self.h
        d = xn[:, None] * self.x + yn[:, None] * self.y - self.n * self.z
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        return np.broadcast_to(self.eye, d.shape).copy(), d

    def pairs(self, tris):
        """(ray, triangle) index pairs that can hit: each triangle against the pixels its
        projection covers, grown by two pixels (a hit point's projection is the pixel's
        centre, and a triangle in front of the eye projects onto a triangle holding it);
        a triangle reaching behind the eye plane against every pixel."""
        rel = tris - self.eye
        depth = rel @ -self.z  # eye depth of every vertex
        front = (depth > 1e-9 * np.abs(rel).max()).all(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            # Near-plane coordinates of the vertices, then pixel coordinates.
            xn = (rel @ self.x) * self.n / depth
            yn = (rel @ self.y) * self.n / depth
            px = (xn - self.l) / (self.r - self.l) * self.w - 0.5
            py = (self.t - yn) / (self.t - self.b) * self.h - 0.5
        x0 = np.where(front, np.floor(np.nan_to_num(px.min(1))) - 2, 0).clip(0, self.w)
        x1 = np.where(front, np.ceil(np.nan_to_num(px.max(1))) + 2, self.w - 1).clip(-1, self.w - 1)
        y0 = np.where(front, np.floor(np.nan_to_num(py.min(1))) - 2, 0).clip(0, self.h)
        y1 = np.where(front, np.ceil(np.nan_to_num(py.max(1))) + 2, self.h - 1).clip(-1, self.h - 1)
        wx = (x1 - x0 + 1).clip(0).astype(np.int64)
        wy = (y1 - y0 + 1).clip(0).astype(np.int64)
        counts = wx * wy
        tri = np.repeat(np.arange(len(tris)), counts)
        local = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        xs = x0.astype(np.int64)[tri] + local % wx[tri]
        ys = y0.astype(np.int64)[tri] + local // wx[tri]
        return ys * self.w + xs, tri


def all_pairs(n_rays, n_tris):
    ray = np.repeat(np.arange(n_rays), n_tris)
    return ray, np.tile(np.arange(n_tris), n_rays)


def intersect(orig, dirs, tris):
    """Moller-Trumbore for matching rows of orig, dirs (N, 3) and tris (N, 3, 3): t (in
    units of |dir|, nan where the ray is parallel or the triangle has zero area), a, b and
    the hit point's signed distance to the nearest edge (negative outside)."""
    v0, e1, e2 = tris[:, 0], tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    p = np.cross(dirs, e2)
    det = np.einsum("nk,nk->n", p, e1)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        s = orig - v0
        a = np.einsum("nk,nk->n", s, p) * inv
        q = np.cross(s, e1)
        b = np.einsum("nk,nk->n", dirs, q) * inv
        t = np.einsum("nk,nk->n", q, e2) * inv
        area2 = np.linalg.norm(np.cross(e1, e2), axis=1)  # twice the area
        # Distance of the point to each edge line: barycentric weight * the height over it.
        margin = np.minimum(np.minimum(a * area2 / np.linalg.norm(e2, axis=1),
                                       b * area2 / np.linalg.norm(e1, axis=1)),
                            (1 - a - b) * area2 / np.linalg.norm(tris[:, 2] - tris[:, 1], axis=1))
    ok = np.isfinite(t) & np.isfinite(margin) & (area2 > 0)
    return np.where(ok, t, np.nan), a, b, np.where(ok, margin, -np.inf)


def first_copies(tris):
    """For each triangle the lowest index of a triangle with identical vertices in the same
    order (itself when it has no earlier copy)."""
    _, first, inverse = np.unique(tris.reshape(len(tris), 9), axis=0, return_index=True,
                                  return_inverse=True)
    return first[inverse.reshape(-1)]


def _power_of_two(x):
    return (x != 0) & (np.frexp(np.abs(x))[0] == 0.5)


def _on_grid(x):
    """Multiples of 1/16 below 32 in magnitude: 10 significant bits once translated."""
    return (np.abs(x) < 32) & (x * 16 == np.round(x * 16))


def exactly_computed(orig, dirs, tris):
    """Per (ray, triangle) row: whether every step of the documented watertight test is
    exact in float32, so that its t is the true one. So when the direction has one nonzero
    component d_k, a power of two (the shear is zero, the scale 1/d_k exact); the triangle
    lies in a plane p_k = c with (c - o_k) / d_k a power of two (every vertex's scaled z
    is that power of two); the origin and the vertices are multiples of 1/16 below 32 in
    magnitude (translated coordinates have 10 significant bits, so the edge functions'
    products have 20 and their sums at most 23: exact); and the projected doubled area, the
    determinant, is a power of two (its reciprocal is exact). Then t = (c - o_k) / d_k and
    the barycentrics are exact, in float32 and in float64 alike."""
    n = len(dirs)
    nz = dirs != 0
    k = np.argmax(nz, axis=1)
    rows = np.arange(n)
    dk = dirs[rows, k]
    pk = tris[rows, :, k]
    flat = (pk == pk[:, :1]).all(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        dist = (pk[:, 0] - orig[rows, k]) / dk
    area2 = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])[rows, k]
    return ((nz.sum(axis=1) == 1) & _power_of_two(dk) & flat & _power_of_two(dist) & (dist > 0)
            & _on_grid(orig).all(axis=1) & _on_grid(tris).all(axis=(1, 2)) & _power_of_two(area2))


def nearest(orig, dirs, tris, pairs, extent, lo_bound, hi_bound, measure, exact=None):
    """The nearest hit of each ray among the given (ray, triangle) pairs.

    measure(t, ray) -> the quantity clipped to [lo_bound[ray], hi_bound[ray]] (eye depth for
    pixel rays, t itself for cast rays); exact (per pair, optional): exactly_computed.
    Returns prim (-1: miss), t, a, b, certain (one right answer), accept (per ray, the
    answers a float32 caster may give when not certain) and tied (per ray: the answer was
    decided by the tie rule over an exact tie)."""
    R = len(dirs)
    ray, tri = pairs
    t, a, b, margin = intersect(orig[ray], dirs[ray], tris[tri])
    first = first_copies(tris)[tri]
    exact = np.zeros(len(tri), dtype=bool) if exact is None else exact
    scale = EDGE_EPS * np.maximum(np.maximum(np.nan_to_num(t) * np.linalg.norm(dirs[ray], axis=1),
                                             np.linalg.norm(orig[ray], axis=1)), extent)
    m = measure(np.nan_to_num(t), ray)
    lo, hi = lo_bound[ray], hi_bound[ray]
    lo_slack = CLIP_REL * np.abs(lo)
    hi_slack = np.where(np.isfinite(hi), CLIP_REL * np.abs(hi), 0.0)
    ok = np.isfinite(t) & (t > 0)
    possible = ok & (margin > -scale) & (m >= lo - lo_slack) & (m <= hi + hi_slack)
    certain_hit = ok & (margin > scale) & (m >= lo + lo_slack) & (m <= hi - hi_slack)
    keep = np.nonzero(possible)[0]
    order = keep[np.lexsort((tri[keep], t[keep], ray[keep]))]
    prim = np.full(R, -1)
    best_t, best_a, best_b = np.full(R, np.inf), np.zeros(R), np.zeros(R)
    certain = np.ones(R, dtype=bool)
    tied = np.zeros(R, dtype=bool)
    accept = [[-1] for _ in range(R)]
    starts = np.searchsorted(ray[order], np.arange(R + 1))
    for r in np.nonzero(np.diff(starts))[0]:
        group = order[starts[r]:starts[r + 1]]
        sure = group[certain_hit[group]]
        if len(sure) == 0:  # only uncertain hits: a miss, or any of them (a higher copy of
            certain[r] = False  # a triangle hits only where its first copy does, and loses)
            accept[r] = [-1] + sorted(set(first[group].tolist()))
            continue
        s = sure[0]  # the nearest sure hit, the lowest index among equal t (lexsort)
        prim[r], best_t[r], best_a[r], best_b[r] = tri[s], t[s], a[s], b[s]
        near = group[(t[group] <= t[s] * (1 + TIE_REL)) & (group != s)]
        # A higher index exactly tied with the winner loses by the tie rule: decided.
        lost = (tri[near] > tri[s]) & ((first[near] == first[s])
                                       | (exact[near] & exact[s] & (t[near] == t[s])))
        rivals = near[~lost]
        tied[r] = lost.any()
        certain[r] = len(rivals) == 0
        accept[r] = [int(tri[s])] + sorted(set(first[rivals].tolist()) - {int(tri[s])})
    return prim, best_t, best_a, best_b, certain, accept, tied


def cast_pixels(cam, tau, tris, extent):
    """The oracle's answer for every pixel of the frame at tau (row-major) and the rays."""
    c = Camera(cam, tau)
    orig, dirs = c.rays()
    R = len(dirs)
    depth_per_t = dirs @ -c.z
    result = nearest(orig, dirs, tris, c.pairs(tris), extent, np.full(R, c.n), np.full(R, c.f),
                     lambda t, ray: t * depth_per_t[ray])
    return result, (orig, dirs)


def cast_rays(orig, dirs, tris, extent, tmin, tmax, chunk_rays=64):
    """The oracle's answer for arbitrary rays: t in units of |dir|, tmin <= t <= tmax."""
    parts = []
    for lo in range(0, len(dirs), chunk_rays):
        sl = slice(lo, lo + chunk_rays)
        ray, tri = all_pairs(len(dirs[sl]), len(tris))
        # Only rays along an axis can be exactly computed: the others skip the test.
        exact = np.zeros(len(ray), dtype=bool)
        along = ((dirs[sl] != 0).sum(axis=1) == 1)[ray]
        if along.any():
            exact[along] = exactly_computed(orig[sl][ray[along]], dirs[sl][ray[along]], tris[tri[along]])
        parts.append(nearest(orig[sl], dirs[sl], tris, (ray, tri), extent, tmin[sl], tmax[sl],
                             lambda t, ray: t, exact))
    return tuple(sum((p[5] for p in parts), []) if i == 5 else np.concatenate([p[i] for p in parts])
                 for i in range(7))
