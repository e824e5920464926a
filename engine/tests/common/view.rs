//! The axis-aligned view of the tests and the engine's unit tests (each takes this file by
//! path).

use super::View;

/// An eye at `eye` looking along -z (+x right, +y up), `frustum` (left, right, bottom, top)
/// on the near plane n = 1, far 100, w x h pixels.
pub fn axis_view(eye: [f32; 3], frustum: [f32; 4], w: u32, h: u32) -> View {
    View {
        eye: [eye[0], eye[1], eye[2], 0.0],
        x: [1.0, 0.0, 0.0, 0.0],
        y: [0.0, 1.0, 0.0, 0.0],
        z: [0.0, 0.0, 1.0, 0.0],
        frustum,
        depth: [1.0, 100.0, 0.0, 0.0],
        size: [w, h, 0, 0],
    }
}
