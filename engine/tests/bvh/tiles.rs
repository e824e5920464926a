//! Screen-tile bins (the engine's accel/tiles.rs): the same frames through the bins, bit
//! for bit brute force's.

use crate::common::*;
use crate::soups::*;
use crate::{grid_view, partial_frame_agrees};
use vkpick_engine::instances::flag_zero_area;
use vkpick_engine::{Accel, Hit, Query, TileMode, Triangle};

fn tile_frames(scene: &vkpick_engine::Scene) -> u64 {
    scene.stats().unwrap().tile_frames
}

#[test]
fn tiled_frames_agree_with_brute_force_over_many_magnitudes() {
    let ctx = context();
    for (scale, tris, view) in magnitude_cases() {
        let (bins, brute) = both_in(&ctx, &tris, TileMode::Always);
        let what = format!("tiles, scale {scale}");
        assert_same(&frame(&bins, &view), &frame(&brute, &view), &what);
        assert_eq!(
            tile_frames(&bins),
            1,
            "{what}: the frame did not go through the bins"
        );
        let any = frame_query(&bins, Query::Any, &view);
        assert_any(&any, &frame(&brute, &view), &what);
    }
}

#[test]
fn tiled_frames_agree_with_the_eye_inside_the_soup_and_on_shared_edges() {
    let ctx = context();
    // Triangles all around the eye, some crossing its plane and the near plane.
    let (bins, brute) = both_in(&ctx, &soup(4000, 1.0, 31), TileMode::Always);
    let mut view = view_of(1.0, 72, 40, 3);
    view.eye = [0.05, -0.02, 0.1, 0.0];
    view.depth = [0.01, 50.0, 0.0, 0.0];
    view.frustum = [-0.012, 0.009, -0.006, 0.007];
    assert_same(
        &frame(&bins, &view),
        &frame(&brute, &view),
        "tiles, eye inside",
    );
    // An axis-aligned grid seen head-on: pixel rays along shared edges and vertices.
    let grid = grid_quads(40);
    let (bins, brute) = both_in(&ctx, &grid, TileMode::Always);
    let mut view = grid_view();
    assert_same(&frame(&bins, &view), &frame(&brute, &view), "tiles, grid");
    // Shifted by half a pixel, so that grid lines run through pixel centres, and every
    // fourth through the first column and row of a tile: a tile's bin must keep the
    // triangles whose edge meets its border.
    view.frustum = [-2.025, 1.975, -1.975, 2.025];
    assert_same(
        &frame(&bins, &view),
        &frame(&brute, &view),
        "tiles, grid on pixel centres",
    );
    assert_eq!(tile_frames(&bins), 2);
}

#[test]
fn tiled_partial_frames_start_mid_row_and_span_batches() {
    let bins = partial_frame_agrees(TileMode::Always, "tiles, partial frame");
    // One view binned once, for all its batches.
    assert_eq!(tile_frames(&bins), 1);
}

#[test]
fn a_tile_over_its_cap_is_traversed_and_auto_keeps_long_lists_off_the_bins() {
    let ctx = context();
    // 50,000 overlapping triangles in front of the frame's four middle tiles: more than
    // TILE_MAX_ENTRIES (49,152) each, so those tiles' rays come back for the traversal.
    let mut r = Rng::new(77);
    let tris: Vec<Triangle> = (0..50_000)
        .map(|_| {
            let (x, y, z) = (
                r.range(-0.5, -0.4),
                r.range(-0.5, -0.4),
                r.range(-11.0, -9.0),
            );
            flag_zero_area(tri([x, y, z], [x + 1.0, y, z], [x, y + 1.0, z + 0.01]))
        })
        .collect();
    let (bins, brute) = both_in(&ctx, &tris, TileMode::Always);
    // 32x32 pixels: the triangles cover pixel centres 15 and 16 and are binned to columns
    // and rows 14 .. 17, tiles 1 and 2 of each axis; the tiles around them have empty lists.
    let view = simple_view(32, 32);
    assert_same(
        &frame(&bins, &view),
        &frame(&brute, &view),
        "tiles, overflowing tile",
    );
    assert_eq!(tile_frames(&bins), 1);
    // The same frame under Auto: the lists are far too long, so it is traversed.
    let auto = ctx.create_scene(&tris, Accel::Bvh).unwrap();
    auto.set_tile_mode(TileMode::Auto).unwrap();
    assert_same(
        &frame(&auto, &view),
        &frame(&brute, &view),
        "auto, long lists",
    );
    assert_eq!(
        tile_frames(&auto),
        0,
        "auto took the bins for lists of ~50,000"
    );
}

#[test]
fn views_the_bins_cannot_serve_are_traversed() {
    let ctx = context();
    let (bins, brute) = both_in(&ctx, &soup(500, 1.0, 12), TileMode::Always);
    let mut view = view_of(1.0, 32, 24, 5);
    view.frustum[0] = 0.0; // l == r: every column the centre ray
    view.frustum[1] = 0.0;
    assert_same(&frame(&bins, &view), &frame(&brute, &view), "l == r");
    assert_eq!(tile_frames(&bins), 0);
    // Pixel lists and hit lists are traversed too.
    let view = view_of(1.0, 32, 24, 5);
    let pixels: Vec<[u32; 2]> = (0..24).flat_map(|y| (0..32).map(move |x| [x, y])).collect();
    let mut a = vec![Hit::MISS; pixels.len()];
    bins.query_pixels(Query::Nearest, &view, &pixels, &mut a)
        .unwrap();
    assert_same(&a, &frame(&brute, &view), "pixels");
    let lists = frame_query(&bins, Query::Hits(3), &view);
    assert_eq!(lists, frame_query(&brute, Query::Hits(3), &view));
    assert_eq!(tile_frames(&bins), 0);
}
