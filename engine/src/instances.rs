//! Instanced scenes on the host: the instance description, its checks, the flattened soup
//! an instanced scene stands for, and each instance's placement (its inverse, world box and
//! the margin constants of the two-level traversal, shaders/shared/bvh.h "Two-level BVH").
//!
//! The contract: instance i's triangle j is triangle `first_triangle + j` of the flattened
//! soup, whose vertices are the mesh's local vertices (x, y, z) mapped per row r as
//! `float((M[r][0] x + M[r][1] y) + (M[r][2] z + M[r][3]))` in double (glm's
//! `dmat4 * dvec4(v, 1)` order, as host/load/gltf_reader.cpp flattens a glTF node), and
//! whose zero-area flag is the host's rule on those world vertices. Every acceleration
//! answers exactly what brute force answers on that soup.

use crate::bvh::gpu::BVH_MARGIN;
use crate::bvh::{amplification, Aabb};
use crate::error::{Error, Result};
use crate::gpu_types::Triangle;

/// One placement of a mesh: `world` is the row-major 3x4 matrix (rotation, scale, shear and
/// translation) taking the mesh's local coordinates to world ones; its triangle j reports
/// prim `first_triangle + j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshInstance {
    pub mesh: u32,
    pub world: [f64; 12],
    pub first_triangle: u32,
}

/// The largest condition number bound (|A|_F |A^-1|_F of the 3x3 part) an instance may
/// have: past it the double inverse and the margin's kappa^2 stop meaning much.
pub const MAX_CONDITION: f64 = (1u64 << 20) as f64;

/// An upper bound of the spectral norm |A|_2 of the 3x3 matrix `x(r, c)`: the smaller of
/// the Frobenius norm and sqrt(|A|_1 |A|_inf) (both bound it from above; the second is 1
/// for a permutation and at most sqrt(3) for a rotation, where the Frobenius norm is
/// sqrt(3)), raised by 2^-40 so that the double rounding of the sums cannot take it under.
fn norm2_bound(x: &dyn Fn(usize, usize) -> f64) -> f64 {
    let frobenius = (0..9).map(|k| x(k / 3, k % 3).powi(2)).sum::<f64>().sqrt();
    let row = |r: usize| (0..3).map(|c| x(r, c).abs()).sum::<f64>();
    let col = |c: usize| (0..3).map(|r| x(r, c).abs()).sum::<f64>();
    let inf = (0..3).map(row).fold(0.0, f64::max);
    let one = (0..3).map(col).fold(0.0, f64::max);
    frobenius.min((one * inf).sqrt()) * (1.0 + f64::powi(2.0, -40))
}

/// An upper bound of `sigma_max^2 / (sigma_min sigma_mid)` of the 3x3 matrix `x(r, c)`
/// with determinant `det` (None when the bound cannot be had): how much the map can shrink
/// a triangle's smallest sine (the sine at a corner is `|e x f| / (|e| |f|)`, and
/// `|Ae x Af| >= sigma_min sigma_mid |e x f|`, `|Ae| |Af| <= sigma_max^2 |e| |f|`). As
/// `sigma_max^3 / |det|`, with `sigma_max^2 = lambda_max(A^T A) <= |A^T A|_inf`: 1 for a
/// rotation or a uniform scale, where `kappa^2` can be 9. The row sums are raised and
/// `|det|` lowered past their double rounding (2^-48 of the sums of the magnitudes of
/// their terms, far more than the few roundings each has).
fn shrink_bound(x: &dyn Fn(usize, usize) -> f64, det: f64) -> Option<f64> {
    let gram = |r: usize, c: usize| (0..3).map(|k| x(k, r) * x(k, c)).sum::<f64>();
    let gram_mag = |r: usize, c: usize| (0..3).map(|k| (x(k, r) * x(k, c)).abs()).sum::<f64>();
    let row = |r: usize| {
        (0..3)
            .map(|c| gram(r, c).abs() + gram_mag(r, c) * f64::powi(2.0, -48))
            .sum::<f64>()
    };
    let s_inf = (0..3).map(row).fold(0.0, f64::max);
    // The six products of the determinant's expansion, in magnitude.
    let perm: f64 = [
        (0, 1, 2),
        (0, 2, 1),
        (1, 0, 2),
        (1, 2, 0),
        (2, 0, 1),
        (2, 1, 0),
    ]
    .iter()
    .map(|&(i, j, k)| (x(0, i) * x(1, j) * x(2, k)).abs())
    .sum();
    let det_lo = det.abs() - perm * f64::powi(2.0, -48);
    let bound = s_inf.powf(1.5) / det_lo * (1.0 + f64::powi(2.0, -40));
    (det_lo > 0.0 && bound.is_finite()).then_some(bound)
}

/// The host's zero-area rule (host/scene/mesh.cpp, `to_gpu_triangles`): v0.w is 0 when the
/// float cross product (p1 - p0) x (p2 - p0) is exactly zero, 1 otherwise.
pub fn flag_zero_area(mut t: Triangle) -> Triangle {
    let e1 = [t.v1[0] - t.v0[0], t.v1[1] - t.v0[1], t.v1[2] - t.v0[2]];
    let e2 = [t.v2[0] - t.v0[0], t.v2[1] - t.v0[1], t.v2[2] - t.v0[2]];
    let c = [
        e1[1] * e2[2] - e2[1] * e1[2],
        e1[2] * e2[0] - e2[2] * e1[0],
        e1[0] * e2[1] - e2[0] * e1[1],
    ];
    t.v0[3] = if c == [0.0; 3] { 0.0 } else { 1.0 };
    t.v1[3] = 0.0;
    t.v2[3] = 0.0;
    t
}

/// Local vertex `v` through `m` (the contract's formula).
pub fn world_point(m: &[f64; 12], v: [f32; 3]) -> [f32; 3] {
    let (x, y, z) = (f64::from(v[0]), f64::from(v[1]), f64::from(v[2]));
    let row =
        |r: usize| ((m[4 * r] * x + m[4 * r + 1] * y) + (m[4 * r + 2] * z + m[4 * r + 3])) as f32;
    [row(0), row(1), row(2)]
}

/// Triangle `t` of a mesh placed by `m`, with the zero-area rule on its world vertices.
pub fn world_triangle(m: &[f64; 12], t: &Triangle) -> Triangle {
    let w = |v: [f32; 4]| {
        let p = world_point(m, [v[0], v[1], v[2]]);
        [p[0], p[1], p[2], 0.0]
    };
    flag_zero_area(Triangle {
        v0: w(t.v0),
        v1: w(t.v1),
        v2: w(t.v2),
    })
}

/// The flattened soup of `instances` of `meshes` (checked by [`check`]): `total` triangles,
/// those no instance covers (gaps between ranges) of zero area, so they never hit.
pub fn flatten(meshes: &[&[Triangle]], instances: &[MeshInstance], total: u32) -> Vec<Triangle> {
    let gap = Triangle {
        v0: [0.0; 4],
        v1: [0.0; 4],
        v2: [0.0; 4],
    };
    let mut out = vec![gap; total as usize];
    for inst in instances {
        let mesh = meshes[inst.mesh as usize];
        let first = inst.first_triangle as usize;
        for (dst, t) in out[first..first + mesh.len()].iter_mut().zip(mesh) {
            *dst = world_triangle(&inst.world, t);
        }
    }
    out
}

/// Checks meshes and instances: every mesh has triangles, every instance names a mesh,
/// ranges `first_triangle .. first_triangle + len` come in increasing order without
/// overlap, and the total stays a 31-bit index. Returns the flattened soup's size (the end
/// of the last range). Matrices are checked by [`place`].
pub fn check(meshes: &[&[Triangle]], instances: &[MeshInstance]) -> Result<u32> {
    let bad = |m: String| Err(Error::InvalidArgument(m));
    if meshes.is_empty() {
        return bad("an instanced scene needs at least one mesh (mesh count is 0)".into());
    }
    if instances.is_empty() {
        return bad("an instanced scene needs at least one instance (instance count is 0)".into());
    }
    if let Some(k) = meshes.iter().position(|m| m.is_empty()) {
        return bad(format!("mesh {k} has no triangles"));
    }
    let mut end = 0u64;
    for (i, inst) in instances.iter().enumerate() {
        let Some(mesh) = meshes.get(inst.mesh as usize) else {
            return bad(format!(
                "instance {i}: mesh {} is out of range ({} meshes)",
                inst.mesh,
                meshes.len()
            ));
        };
        let first = u64::from(inst.first_triangle);
        if first < end {
            return bad(format!(
                "instance {i}: first_triangle {first} is before the end of instance {}'s \
                 triangles ({end}); ranges must come in increasing order without overlap",
                i - 1
            ));
        }
        end = first + mesh.len() as u64;
        if end > i32::MAX as u64 {
            return Err(Error::TooLarge(format!(
                "instance {i}: its triangles end at {end}; at most {} fit (prim is a 32-bit \
                 signed index)",
                i32::MAX
            )));
        }
    }
    Ok(end as u32)
}

/// What the two-level traversal needs to know of a mesh (its bottom-level BVH's figures).
#[derive(Debug, Clone, Copy)]
pub struct MeshBound {
    /// The box of all its triangles (zero-area ones included) in local space.
    pub local_box: Aabb,
    /// The largest amplification of its triangles.
    pub amp: f32,
    /// The smallest altitude of its triangles (double; 0 when one has no area).
    pub min_altitude: f64,
}

impl MeshBound {
    pub fn of(triangles: &[Triangle]) -> MeshBound {
        let mut local_box = Aabb::EMPTY;
        let mut amp = 0f32;
        let mut min_altitude = f64::INFINITY;
        for t in triangles {
            local_box.grow(&crate::bvh::triangle_box(t));
            amp = amp.max(amplification(t));
            min_altitude = min_altitude.min(altitude(t));
        }
        MeshBound {
            local_box,
            amp,
            min_altitude,
        }
    }
}

/// The smallest altitude of a triangle, 2 area / longest edge, in double (0 without area).
fn altitude(t: &Triangle) -> f64 {
    let p = [t.v0, t.v1, t.v2].map(|v| [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])]);
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let norm = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let (e, f, g) = (sub(p[1], p[0]), sub(p[2], p[0]), sub(p[2], p[1]));
    let c = [
        e[1] * f[2] - e[2] * f[1],
        e[2] * f[0] - e[0] * f[2],
        e[0] * f[1] - e[1] * f[0],
    ];
    let longest = norm(e).max(norm(f)).max(norm(g));
    let h = norm(c) / longest;
    if h.is_finite() {
        h
    } else {
        0.0
    }
}

/// An instance's placement: what the instance table and the top level hold for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// The inverse, row-major 3x4: local = inverse * (world, 1).
    pub inverse: [f64; 12],
    /// A box holding every world vertex of the instance (after rounding to float).
    pub world_box: Aabb,
    /// Largest |coordinate| of `world_box` (E_i).
    pub extent: f32,
    /// The top-level amplification: at least any world triangle's (+inf: exhaustive).
    pub amp: f32,
    /// The margin constants c0, c1 of bvh.h (c0 = +inf: exhaustive).
    pub c0: f32,
    pub c1: f32,
}

impl Placement {
    /// Whether every ray reaching the instance tests all its triangles (the margin's
    /// rounding bound does not hold, or the mesh has a triangle without area).
    pub fn exhaustive(&self) -> bool {
        self.c0 == f32::INFINITY
    }
}

/// The next float above `f` (f32::next_up, which needs a newer Rust than the crate's).
fn next_up(f: f32) -> f32 {
    if f.is_nan() || f == f32::INFINITY {
        f
    } else if f == 0.0 {
        f32::from_bits(1)
    } else if f > 0.0 {
        f32::from_bits(f.to_bits() + 1)
    } else {
        f32::from_bits(f.to_bits() - 1)
    }
}

/// The smallest float at or above `x`.
fn up(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) < x {
        next_up(f)
    } else {
        f
    }
}

/// The largest float at or below `x`.
fn down(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) > x {
        -next_up(-f)
    } else {
        f
    }
}

/// The inverse of the 3x3 part of `m` by its adjugate, and the part's determinant (the
/// inverse is not finite when the determinant is 0).
fn inverse3(m: &[f64; 12]) -> (f64, [[f64; 3]; 3]) {
    let a = |r: usize, c: usize| m[4 * r + c];
    let cof = [
        a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1),
        a(1, 2) * a(2, 0) - a(1, 0) * a(2, 2),
        a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0),
    ];
    let det = a(0, 0) * cof[0] + a(0, 1) * cof[1] + a(0, 2) * cof[2];
    let adj = [
        [
            cof[0],
            a(0, 2) * a(2, 1) - a(0, 1) * a(2, 2),
            a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1),
        ],
        [
            cof[1],
            a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0),
            a(0, 2) * a(1, 0) - a(0, 0) * a(1, 2),
        ],
        [
            cof[2],
            a(0, 1) * a(2, 0) - a(0, 0) * a(2, 1),
            a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0),
        ],
    ];
    (det, adj.map(|row| row.map(|v| v / det)))
}

/// The world box of a mesh whose local box is `lb` under `m`: the image of the local box,
/// widened by the double rounding of the vertex formula (at most 2^-50 of the sum of its
/// terms' magnitudes, generously), then rounded outwards; float rounding is monotonic, so
/// every rounded vertex is inside. With it, the largest of the rows' rounding bounds.
fn world_box(m: &[f64; 12], lb: &Aabb) -> (Aabb, f64) {
    let a = |r: usize, c: usize| m[4 * r + c];
    let mut lo = [0f32; 3];
    let mut hi = [0f32; 3];
    let mut err_max = 0f64;
    for r in 0..3 {
        let mut centre = a(r, 3);
        let mut half = 0.0;
        let mut size = a(r, 3).abs();
        for k in 0..3 {
            let (l, h) = (f64::from(lb.lo[k]), f64::from(lb.hi[k]));
            centre += a(r, k) * 0.5 * (l + h);
            half += a(r, k).abs() * 0.5 * (h - l);
            size += a(r, k).abs() * l.abs().max(h.abs());
        }
        let err = size * f64::powi(2.0, -50);
        err_max = err_max.max(err);
        lo[r] = down(centre - half - err - size * f64::powi(2.0, -50));
        hi[r] = up(centre + half + err + size * f64::powi(2.0, -50));
    }
    (Aabb { lo, hi }, err_max)
}

/// Places instance `index` (for messages) with matrix `m` over a mesh bounded by `mesh`:
/// refuses a non-finite, singular or ill-conditioned matrix; derives the margin (bvh.h,
/// docs/architecture.md "Two-level BVH (instances)").
pub fn place(index: usize, m: &[f64; 12], mesh: &MeshBound) -> Result<Placement> {
    let bad = |why: String| Err(Error::InvalidArgument(format!("instance {index}: {why}")));
    if let Some(k) = m.iter().position(|v| !v.is_finite()) {
        return bad(format!(
            "the world matrix has a non-finite entry (row {}, column {}: {})",
            k / 4,
            k % 4,
            m[k]
        ));
    }
    let a = |r: usize, c: usize| m[4 * r + c];
    let (det, inv3) = inverse3(m);
    if det == 0.0 || !inv3.iter().flatten().all(|v| v.is_finite()) {
        return bad("the world matrix is singular (its 3x3 part has no inverse)".into());
    }
    let (na, ni) = (
        norm2_bound(&|r, c| a(r, c)),
        norm2_bound(&|r, c| inv3[r][c]),
    );
    let kappa = na * ni;
    if kappa.is_nan() || kappa > MAX_CONDITION {
        return bad(format!(
            "the world matrix is ill-conditioned (condition number bound {kappa:.3e}, above \
             2^20)"
        ));
    }
    let mut inverse = [0f64; 12];
    for r in 0..3 {
        for c in 0..3 {
            inverse[4 * r + c] = inv3[r][c];
        }
        inverse[4 * r + 3] = -(0..3).map(|c| inv3[r][c] * a(c, 3)).sum::<f64>();
    }
    let (world_box, err_max) = world_box(m, &mesh.local_box);
    let (lo, hi) = (world_box.lo, world_box.hi);
    let extent = (0..3).fold(0f32, |e, k| e.max(lo[k].abs()).max(hi[k].abs()));
    let inv_inf = (0..3)
        .map(|r| (0..3).map(|c| inv3[r][c].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    // How far a rounded world vertex lies from the exact image (half an ulp of E_i, and the
    // double rounding), doubled.
    let eps_v = f64::from(extent) * f64::powi(2.0, -23) + 2.0 * err_max;
    // The smallest altitude of the exact image: at least sigma_min / kappa of the local one.
    let image_altitude = mesh.min_altitude / (ni * kappa);
    let bounded = mesh.amp < 1e30 && 3f64.sqrt() * eps_v <= image_altitude / 32.0;
    if !bounded {
        return Ok(Placement {
            inverse,
            world_box,
            extent,
            amp: f32::INFINITY,
            c0: f32::INFINITY,
            c1: 0.0,
        });
    }
    let margin = f64::from(BVH_MARGIN);
    // How much the map may raise a triangle's amplification: the smaller of two bounds.
    let kappa2 = kappa * kappa;
    let shrink = shrink_bound(&|r, c| a(r, c), det).map_or(kappa2, |s| s.min(kappa2));
    Ok(Placement {
        inverse,
        world_box,
        extent,
        // 2 shrink bounds a world triangle's amplification over its local one's; doubled.
        amp: up(4.0 * shrink * f64::from(mesh.amp)),
        c0: up(inv_inf * eps_v),
        c1: up(4.0 * shrink * margin * inv_inf),
    })
}

/// The rotation matrix of the unit quaternion `[w, x, y, z]`. Public for the engine's tests
/// (random instance rotations), not part of the API.
#[doc(hidden)]
pub fn quaternion_matrix([w, x, y, z]: [f64; 4]) -> [[f64; 3]; 3] {
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // r and k index several arrays in step
mod tests {
    use super::*;
    use crate::test_rng::Rng;

    fn identity() -> [f64; 12] {
        [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    }

    fn unit() -> MeshBound {
        MeshBound {
            local_box: Aabb {
                lo: [-1.0; 3],
                hi: [1.0; 3],
            },
            amp: 4.0,
            min_altitude: 0.5,
        }
    }

    #[test]
    fn the_inverse_inverts() {
        let m = [2.0, 1.0, 0.0, 5.0, 0.0, -3.0, 1.0, -7.0, 0.5, 0.0, 4.0, 1e3];
        let p = place(0, &m, &unit()).unwrap();
        for v in [[1.0, 2.0, 3.0], [-4.0, 0.5, 9.0]] {
            let w: [f64; 3] = std::array::from_fn(|r| {
                m[4 * r] * v[0] + m[4 * r + 1] * v[1] + m[4 * r + 2] * v[2] + m[4 * r + 3]
            });
            for r in 0..3 {
                let back = p.inverse[4 * r] * w[0]
                    + p.inverse[4 * r + 1] * w[1]
                    + p.inverse[4 * r + 2] * w[2]
                    + p.inverse[4 * r + 3];
                assert!((back - v[r]).abs() < 1e-9, "{back} against {}", v[r]);
            }
        }
        assert!(!p.exhaustive());
    }

    #[test]
    fn bad_matrices_are_refused_by_name() {
        let mut m = identity();
        m[6] = f64::NAN;
        let e = place(3, &m, &unit()).unwrap_err().to_string();
        assert!(e.contains("instance 3") && e.contains("non-finite"), "{e}");
        let mut m = identity();
        m[10] = 0.0;
        let e = place(1, &m, &unit()).unwrap_err().to_string();
        assert!(e.contains("singular"), "{e}");
        let mut m = identity();
        m[10] = 1e-9;
        let e = place(1, &m, &unit()).unwrap_err().to_string();
        assert!(e.contains("ill-conditioned"), "{e}");
    }

    /// The eigenvalues of the symmetric 3x3 `s` by cyclic Jacobi rotations (the test's
    /// own, independent of the bound's Gershgorin row sums).
    fn eigenvalues(mut s: [[f64; 3]; 3]) -> [f64; 3] {
        for _ in 0..64 {
            for (p, q) in [(0, 1), (0, 2), (1, 2)] {
                if s[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (s[q][q] - s[p][p]) / (2.0 * s[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let (c, sn) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                let mut r = [[0.0; 3]; 3];
                for i in 0..3 {
                    r[i][i] = 1.0;
                }
                r[p][p] = c;
                r[q][q] = c;
                r[p][q] = sn;
                r[q][p] = -sn;
                // s = r^T s r
                let mul = |a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]| {
                    let mut o = [[0.0; 3]; 3];
                    for i in 0..3 {
                        for j in 0..3 {
                            o[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
                        }
                    }
                    o
                };
                let rt: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| r[j][i]));
                s = mul(&mul(&rt, &s), &r);
            }
        }
        let mut e = [s[0][0], s[1][1], s[2][2]];
        e.sort_by(f64::total_cmp);
        e
    }

    fn rotation(r: &mut impl FnMut() -> f64) -> [[f64; 3]; 3] {
        // A random unit quaternion's matrix.
        let q = [r(), r(), r(), r()];
        let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        quaternion_matrix(q.map(|v| v / n))
    }

    fn det3(a: &[[f64; 3]; 3]) -> f64 {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    }

    #[test]
    fn the_shrink_bound_holds_and_is_one_for_rotations() {
        let mut rng = Rng::new(7);
        let mut r = move || rng.f64() * 2.0 - 1.0;
        for case in 0..2000 {
            let rot = rotation(&mut r);
            // Rotations, rotations with a uniform scale, and general maps (shear, mirror).
            let a: [[f64; 3]; 3] = match case % 3 {
                0 => rot,
                1 => rot.map(|row| row.map(|v| v * 7.5e-3)),
                _ => std::array::from_fn(|i| std::array::from_fn(|j| rot[i][j] + 0.8 * r())),
            };
            let det = det3(&a);
            let Some(bound) = shrink_bound(&|i, j| a[i][j], det) else {
                assert!(case % 3 == 2, "no bound for a rotation {a:?}");
                continue;
            };
            let gram: [[f64; 3]; 3] = std::array::from_fn(|i| {
                std::array::from_fn(|j| (0..3).map(|k| a[k][i] * a[k][j]).sum())
            });
            let [l_min, l_mid, l_max] = eigenvalues(gram);
            let exact = l_max / (l_min * l_mid).sqrt();
            assert!(
                bound >= exact * (1.0 - 1e-9),
                "case {case}: {bound} < {exact}"
            );
            if case % 3 < 2 {
                assert!(
                    bound < 1.0 + 1e-9,
                    "case {case}: a rotation's bound is {bound}"
                );
            }
            // And what it stands for: no world triangle's amplification beyond it.
            let p: [[f64; 3]; 3] = std::array::from_fn(|_| [r(), r(), r()]);
            let t = |v: [f64; 3]| -> [f32; 4] {
                let w: [f64; 3] = std::array::from_fn(|i| (0..3).map(|k| a[i][k] * v[k]).sum());
                [w[0] as f32, w[1] as f32, w[2] as f32, 0.0]
            };
            let f4 = |v: [f64; 3], w: f32| [v[0] as f32, v[1] as f32, v[2] as f32, w];
            let local = Triangle {
                v0: f4(p[0], 1.0),
                v1: f4(p[1], 0.0),
                v2: f4(p[2], 0.0),
            };
            let pf = [local.v0, local.v1, local.v2].map(|v| [v[0], v[1], v[2]].map(f64::from));
            let world = Triangle {
                v0: t(pf[0]),
                v1: t(pf[1]),
                v2: t(pf[2]),
            };
            let (al, aw) = (amplification(&local), amplification(&world));
            if al < 1e3 {
                assert!(
                    f64::from(aw) <= 1.01 * bound * f64::from(al),
                    "case {case}: amplification {aw} from {al}, bound {bound}"
                );
            }
        }
    }

    #[test]
    fn far_translations_of_small_meshes_are_exhaustive() {
        let mut m = identity();
        m[3] = 1e7;
        assert!(place(0, &m, &unit()).unwrap().exhaustive());
        m[3] = 10.0;
        assert!(!place(0, &m, &unit()).unwrap().exhaustive());
    }

    #[test]
    fn the_world_box_holds_every_rounded_vertex() {
        let m = [
            0.3, -0.8, 0.1, 1e5, 0.7, 0.2, -0.4, -3.0, 0.05, 0.5, 0.9, 0.25,
        ];
        let p = place(0, &m, &unit()).unwrap();
        for x in [-1.0f32, 1.0] {
            for y in [-1.0f32, 1.0] {
                for z in [-1.0f32, 1.0] {
                    let w = world_point(&m, [x, y, z]);
                    for k in 0..3 {
                        assert!(p.world_box.lo[k] <= w[k] && w[k] <= p.world_box.hi[k]);
                    }
                }
            }
        }
    }
}
