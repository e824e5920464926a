//! Helpers for the GPU tests: every context has validation on, and dropping a test's
//! context (at the end of the test) fails the test if the validation layer reported
//! anything on it, or in this process while its device and instance were destroyed.
#![allow(dead_code)]

use std::ops::Deref;

use vkpick_engine::{Context, ContextDesc, Hit, Limits, Query, Ray, Scene, Triangle, View};

mod rng;
mod view;
#[allow(unused_imports)] // as dead_code above: not every test takes it
pub use rng::Rng;
use view::axis_view;

/// A context for one test. Dropping it fails the test if validation reported anything on
/// it, then destroys the device (once the test's scenes are gone) and fails the test if
/// validation reported anything in this process, teardown included.
pub struct TestContext(Option<Context>);

impl Deref for TestContext {
    type Target = Context;
    fn deref(&self) -> &Context {
        self.0.as_ref().expect("the context is alive until dropped")
    }
}

impl Drop for TestContext {
    fn drop(&mut self) {
        let ctx = self.0.take();
        if let (Some(ctx), false) = (&ctx, std::thread::panicking()) {
            assert_no_validation_messages(ctx);
        }
        drop(ctx);
        if !std::thread::panicking() {
            assert_eq!(
                vkpick_engine::validation_messages_total(),
                0,
                "validation messages (printed above), counting those of device and \
                 instance destruction"
            );
        }
    }
}

pub fn context_desc(desc: ContextDesc) -> TestContext {
    let ctx = Context::new(&ContextDesc {
        validation: true,
        ..desc
    })
    .expect("a Vulkan device with the validation layer (lavapipe here)");
    assert!(
        ctx.validation_enabled(),
        "validation was asked for but is off"
    );
    TestContext(Some(ctx))
}

pub fn context_with(limits: Limits) -> TestContext {
    context_desc(ContextDesc {
        limits,
        ..ContextDesc::default()
    })
}

pub fn context() -> TestContext {
    context_with(Limits::default())
}

fn assert_no_validation_messages(ctx: &Context) {
    assert_eq!(
        ctx.validation_messages(),
        0,
        "validation messages (printed above)"
    );
}

/// Whether this run takes the discrete-GPU memory paths (VKPICK_FORCE_STAGED=1, as ctest's
/// second run of the cast and BVH suites sets), read here independently of the engine.
pub fn force_staged_env() -> bool {
    std::env::var("VKPICK_FORCE_STAGED").is_ok_and(|v| !v.is_empty() && v != "0")
}

/// Asserts that `scene` took the memory paths the device's properties and the knob call
/// for: staged scene data where device-local memory is not mappable or staging is forced,
/// non-coherent mappings where forced.
pub fn assert_memory_paths(ctx: &Context, scene: &Scene, forced: bool) {
    assert_eq!(ctx.force_staged(), forced, "the context's force_staged");
    let stats = scene.stats().unwrap();
    let mappable = ctx.device_info().device_local_mappable;
    assert_eq!(
        stats.staged,
        forced || !mappable,
        "staged upload (forced: {forced}, device-local memory mappable: {mappable})"
    );
    if forced {
        assert!(
            stats.non_coherent,
            "forced: mappings are treated as non-coherent"
        );
    }
}

pub fn tri(v0: [f32; 3], v1: [f32; 3], v2: [f32; 3]) -> Triangle {
    Triangle {
        v0: [v0[0], v0[1], v0[2], 1.0],
        v1: [v1[0], v1[1], v1[2], 0.0],
        v2: [v2[0], v2[1], v2[2], 0.0],
    }
}

/// The triangle of the hand-computed cases: z = -5, hit at t = 5 by the -z ray from the
/// origin with a = 0.25, b = 0.5.
pub fn unit_tri() -> Triangle {
    tri([-1.0, -1.0, -5.0], [1.0, -1.0, -5.0], [0.0, 1.0, -5.0])
}

pub fn ray(origin: [f32; 3], dir: [f32; 3], tmin: f32, tmax: f32) -> Ray {
    Ray {
        origin: [origin[0], origin[1], origin[2], tmin],
        direction: [dir[0], dir[1], dir[2], tmax],
    }
}

pub fn down_z(x: f32, y: f32) -> Ray {
    ray([x, y, 0.0], [0.0, 0.0, -1.0], 0.0, f32::INFINITY)
}

pub fn miss() -> Hit {
    Hit::MISS
}

/// The hit of `down_z(0.0, 0.0)` on `unit_tri()` as triangle `prim`:
/// p - v0 = (1, 1, 0) = a (2, 0, 0) + b (1, 2, 0): b = 1/2, a = 1/4; all exact in float.
pub fn unit_tri_hit(prim: i32) -> Hit {
    Hit {
        t: 5.0,
        prim,
        a: 0.25,
        b: 0.5,
    }
}

/// `n` hit records no cast would write, so a test sees every record the engine filled in.
pub fn poisoned_hits(n: usize) -> Vec<Hit> {
    vec![
        Hit {
            t: -1.0,
            prim: -7,
            a: -1.0,
            b: -1.0
        };
        n
    ]
}

pub fn cast_rays(scene: &vkpick_engine::Scene, rays: &[Ray]) -> Vec<Hit> {
    let mut hits = poisoned_hits(rays.len());
    scene.query_rays(Query::Nearest, rays, &mut hits).unwrap();
    hits
}

/// Any-hit answers: some hit exactly where the nearest query hits, a miss (-1) elsewhere.
pub fn assert_any(any: &[Hit], nearest: &[Hit], what: &str) {
    for (i, (a, n)) in any.iter().zip(nearest).enumerate() {
        assert_eq!(
            a.prim >= 0,
            n.prim >= 0,
            "{what}: ray {i}: any {a:?} nearest {n:?}"
        );
        assert!(a.prim >= -1, "{what}: ray {i}: {a:?}");
    }
}

/// Eye at the origin looking along -z, frustum [-1, 1]^2 on the near plane n = 1, far 100.
pub fn simple_view(w: u32, h: u32) -> View {
    axis_view([0.0; 3], [-1.0, 1.0, -1.0, 1.0], w, h)
}

pub fn close(actual: f32, expected: f64, what: &str) {
    let tol = 1e-5 * expected.abs().max(1.0);
    assert!(
        (f64::from(actual) - expected).abs() <= tol,
        "{what}: got {actual}, expected {expected}"
    );
}

/// A pinhole view from `eye` looking at `at`, +y up, w x h pixels. `depth` gives the near
/// and far planes from the distance between the two; the frustum is [-0.6, 0.6] x
/// [-0.45, 0.45] times the near distance (a 4:3 opening).
pub fn look_at(
    eye: [f32; 3],
    at: [f32; 3],
    w: u32,
    h: u32,
    depth: impl FnOnce(f32) -> (f32, f32),
) -> View {
    let n = [eye[0] - at[0], eye[1] - at[1], eye[2] - at[2]];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let z = [n[0] / len, n[1] / len, n[2] / len];
    // x = up x z with up = (0, 1, 0); y = z x x.
    let xl = (z[2] * z[2] + z[0] * z[0]).sqrt();
    let x = [z[2] / xl, 0.0, -z[0] / xl];
    let y = [
        z[1] * x[2] - z[2] * x[1],
        z[2] * x[0] - z[0] * x[2],
        z[0] * x[1] - z[1] * x[0],
    ];
    let (near, far) = depth(len);
    View {
        eye: [eye[0], eye[1], eye[2], 0.0],
        x: [x[0], x[1], x[2], 0.0],
        y: [y[0], y[1], y[2], 0.0],
        z: [z[0], z[1], z[2], 0.0],
        frustum: [-near * 0.6, near * 0.6, -near * 0.45, near * 0.45],
        depth: [near, far, 0.0, 0.0],
        size: [w, h, 0, 0],
    }
}

/// Asserts that `got` and `want` (answers of the scenes `names`) are the same hit for hit,
/// bit for bit, and that something was hit (a comparison of misses proves little); returns
/// how many hit.
pub fn assert_bit_same(got: &[Hit], want: &[Hit], what: &str, names: [&str; 2]) -> usize {
    assert_eq!(got.len(), want.len());
    let [got_name, want_name] = names;
    let mut hits = 0;
    for (i, (a, b)) in got.iter().zip(want).enumerate() {
        assert!(
            a.prim == b.prim
                && a.t.to_bits() == b.t.to_bits()
                && a.a.to_bits() == b.a.to_bits()
                && a.b.to_bits() == b.b.to_bits(),
            "{what}: ray {i}: {got_name} {a:?} {want_name} {b:?}"
        );
        hits += usize::from(a.prim >= 0);
    }
    assert!(
        hits > 0,
        "{what}: nothing was hit; the comparison proves little"
    );
    hits
}
