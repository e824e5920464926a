//! Helpers for the GPU tests: every context has validation on, and every test ends by
//! asserting that the validation layer reported nothing.
#![allow(dead_code)]

use vkpick_engine::{Context, ContextDesc, Hit, Limits, Ray, Triangle, View};

pub fn context_with(limits: Limits) -> Context {
    Context::new(&ContextDesc {
        validation: true,
        limits,
        ..ContextDesc::default()
    })
    .expect("a Vulkan device with the validation layer (lavapipe here)")
}

pub fn context() -> Context {
    context_with(Limits::default())
}

pub fn assert_no_validation_messages(ctx: &Context) {
    assert_eq!(
        ctx.validation_messages(),
        0,
        "validation messages (printed above)"
    );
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
    scene.cast_rays(rays, &mut hits).unwrap();
    hits
}

/// Eye at the origin looking along -z, frustum [-1, 1]^2 on the near plane n = 1, far 100.
pub fn simple_view(w: u32, h: u32) -> View {
    View {
        eye: [0.0, 0.0, 0.0, 0.0],
        x: [1.0, 0.0, 0.0, 0.0],
        y: [0.0, 1.0, 0.0, 0.0],
        z: [0.0, 0.0, 1.0, 0.0],
        frustum: [-1.0, 1.0, -1.0, 1.0],
        depth: [1.0, 100.0, 0.0, 0.0],
        size: [w, h, 0, 0],
    }
}

pub fn close(actual: f32, expected: f64, what: &str) {
    let tol = 1e-5 * expected.abs().max(1.0);
    assert!(
        (f64::from(actual) - expected).abs() <= tol,
        "{what}: got {actual}, expected {expected}"
    );
}
