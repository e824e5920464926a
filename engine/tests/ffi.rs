//! The C ABI, called as C would call it.

use std::ffi::CStr;
use std::ptr::{null, null_mut};

use vkpick_engine::ffi::*;
use vkpick_engine::gpu_types::{QUERY_ANY, QUERY_HITS};

mod common;

fn last_error() -> String {
    // SAFETY: vkp_last_error returns a NUL-terminated thread-local string.
    unsafe { CStr::from_ptr(vkp_last_error()) }
        .to_string_lossy()
        .into_owned()
}

fn text(chars: &[std::ffi::c_char]) -> String {
    // SAFETY: the engine NUL-terminates every string field.
    unsafe { CStr::from_ptr(chars.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

fn desc(index: i32, name: Option<&CStr>) -> VkpContextDesc {
    VkpContextDesc {
        device_index: index,
        device_name: name.map_or(null(), |n| n.as_ptr()),
        validation: 1,
    }
}

const TRIANGLE: VkpTriangle = VkpTriangle {
    v0: [-1.0, -1.0, -5.0, 1.0],
    v1: [1.0, -1.0, -5.0, 0.0],
    v2: [0.0, 1.0, -5.0, 0.0],
};

const DOWN: VkpRay = VkpRay {
    origin: [0.0, 0.0, 0.0, 0.0],
    direction: [0.0, 0.0, -1.0, f32::INFINITY],
};

/// VkpView is View: the engine tests' simple view.
fn view(w: u32, h: u32) -> VkpView {
    common::simple_view(w, h)
}

const NO_HIT: VkpHit = VkpHit {
    t: 0.0,
    prim: -9,
    a: 0.0,
    b: 0.0,
};

#[test]
fn version_and_empty_last_error() {
    // SAFETY: a static NUL-terminated string.
    let version = unsafe { CStr::from_ptr(vkp_version()) };
    assert_eq!(version.to_str().unwrap(), env!("CARGO_PKG_VERSION"));
    // A fresh thread has no error yet.
    std::thread::spawn(|| assert_eq!(last_error(), ""))
        .join()
        .unwrap();
}

#[test]
fn enumerate_devices_marks_one_chosen() {
    let d = desc(-1, None);
    let mut count = 0u32;
    // SAFETY: valid pointers throughout.
    unsafe {
        assert_eq!(
            vkp_enumerate_devices(&d, null_mut(), 0, null_mut()),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(last_error(), "invalid argument: count is NULL");
        assert_eq!(
            vkp_enumerate_devices(&d, null_mut(), 0, &mut count),
            VkpStatus::VKP_OK
        );
        assert!(count >= 1);
        assert_eq!(
            vkp_enumerate_devices(&d, null_mut(), 1, &mut count),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        let mut infos: Vec<VkpDeviceInfo> = (0..count).map(|_| std::mem::zeroed()).collect();
        assert_eq!(
            vkp_enumerate_devices(&d, infos.as_mut_ptr(), count, &mut count),
            VkpStatus::VKP_OK
        );
        assert_eq!(infos.iter().filter(|i| i.chosen == 1).count(), 1);
        let chosen = infos.iter().find(|i| i.chosen == 1).unwrap();
        assert_eq!(chosen.suitable, 1);
        assert_eq!(text(&chosen.reject_reason), "");
        assert!(!text(&chosen.name).is_empty());
        assert!(chosen.api_version >= ash::vk::API_VERSION_1_2);
        assert!(chosen.max_storage_buffer_range > 0);
        // A name that matches nothing: listed, none chosen, each says why.
        let bogus = desc(-1, Some(c"no such device 1234"));
        assert_eq!(
            vkp_enumerate_devices(&bogus, infos.as_mut_ptr(), count, &mut count),
            VkpStatus::VKP_OK
        );
        assert!(infos.iter().all(|i| i.chosen == 0));
        assert!(
            text(&infos[0].reject_reason).contains("does not contain"),
            "{}",
            text(&infos[0].reject_reason)
        );
    }
}

#[test]
fn device_overrides() {
    let mut ctx: *mut VkpContext = null_mut();
    // SAFETY: valid pointers throughout.
    unsafe {
        let bogus = desc(-1, Some(c"no such device 1234"));
        assert_eq!(
            vkp_context_create(&bogus, &mut ctx),
            VkpStatus::VKP_NO_DEVICE
        );
        assert!(
            last_error().contains("no device name contains \"no such device 1234\""),
            "{}",
            last_error()
        );
        assert!(ctx.is_null());
        assert_eq!(
            vkp_context_create(&desc(99, None), &mut ctx),
            VkpStatus::VKP_NO_DEVICE
        );
        assert!(
            last_error().contains("device index 99 is out of range"),
            "{}",
            last_error()
        );
        assert_eq!(
            vkp_context_create(&desc(-5, None), &mut ctx),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(
            vkp_context_create(&desc(0, Some(c"x")), &mut ctx),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(
            vkp_context_create(&desc(-1, None), null_mut()),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        // Index 0 works, and the device's own name (in any case) selects it.
        assert_eq!(
            vkp_context_create(&desc(0, None), &mut ctx),
            VkpStatus::VKP_OK
        );
        let mut info: VkpDeviceInfo = std::mem::zeroed();
        assert_eq!(vkp_context_device_info(ctx, &mut info), VkpStatus::VKP_OK);
        assert_eq!(info.chosen, 1);
        assert_eq!(vkp_context_validation_messages(ctx), 0);
        vkp_context_destroy(ctx);
        let name = std::ffi::CString::new(text(&info.name).to_uppercase()).unwrap();
        let mut ctx2: *mut VkpContext = null_mut();
        assert_eq!(
            vkp_context_create(&desc(-1, Some(&name)), &mut ctx2),
            VkpStatus::VKP_OK
        );
        assert_eq!(vkp_context_validation_messages(ctx2), 0);
        vkp_context_destroy(ctx2);
    }
}

/// A query other than the nearest hit through the ABI, on `rays` (ray 0 meets the one
/// triangle of `scene`, ray 1 misses): two slots a ray, then any hit; an unknown kind is
/// refused.
fn assert_other_queries(scene: *mut VkpScene, rays: &[VkpRay; 2]) {
    let cast = |kind: u32, slots: u32, two: &mut [VkpHit; 4]| {
        // SAFETY: valid pointers; two holds 2 rays * 2 slots.
        unsafe {
            vkp_query_rays(
                scene,
                &VkpQuery { kind, slots },
                rays.as_ptr(),
                2,
                two.as_mut_ptr(),
            )
        }
    };
    // Ray 0 meets the triangle once, so its second slot misses.
    let mut two = [NO_HIT; 4];
    assert_eq!(cast(QUERY_HITS, 2, &mut two), VkpStatus::VKP_OK);
    assert_eq!((two[0].t, two[0].prim), (5.0, 0));
    assert_eq!([two[1].prim, two[2].prim, two[3].prim], [-1, -1, -1]);
    assert_eq!(cast(QUERY_ANY, 1, &mut two), VkpStatus::VKP_OK);
    assert_eq!([two[0].prim >= 0, two[1].prim >= 0], [true, false]);
    assert_eq!(cast(9, 1, &mut two), VkpStatus::VKP_INVALID_ARGUMENT);
}

/// The casts' refusals of bad arguments, each with a message naming the problem; the
/// engine must refuse the invalid pointers without touching them.
fn assert_casts_refuse_bad_arguments(scene: *mut VkpScene, v: &VkpView) {
    let rays = [DOWN];
    let pixels: [u32; 2] = [0, 0];
    let mut hits = [NO_HIT; 4];
    // SAFETY: valid pointers, except the invalid ones passed on purpose.
    unsafe {
        let outside: [u32; 2] = [2, 0];
        assert_eq!(
            vkp_query_pixels(scene, null(), v, outside.as_ptr(), 1, hits.as_mut_ptr()),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(
            last_error(),
            "invalid argument: pixel 0 is (2, 0), outside the 2x2 view"
        );
        assert_eq!(
            vkp_query_frame(scene, null(), v, 1, 4, hits.as_mut_ptr()),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert!(last_error().contains("1..5"), "{}", last_error());
        let empty = view(0, 2);
        assert_eq!(
            vkp_query_frame(scene, null(), &empty, 0, 1, hits.as_mut_ptr()),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert!(last_error().contains("0x2"), "{}", last_error());
        let mut nan = *v;
        nan.depth[1] = f32::NAN;
        assert_eq!(
            vkp_query_frame(scene, null(), &nan, 0, 1, hits.as_mut_ptr()),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(last_error(), "invalid argument: view.depth[1] is NaN");
        let nan_ray = [VkpRay {
            direction: [0.0, f32::NAN, -1.0, 1.0],
            ..DOWN
        }];
        assert_eq!(
            vkp_query_rays(scene, null(), nan_ray.as_ptr(), 1, hits.as_mut_ptr()),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(last_error(), "invalid argument: ray 0.direction[1] is NaN");
        assert_eq!(
            vkp_query_rays(null_mut(), null(), rays.as_ptr(), 1, hits.as_mut_ptr()),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(last_error(), "invalid argument: scene is NULL");
        assert_eq!(
            vkp_query_rays(scene, null(), rays.as_ptr(), 1, null_mut()),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(
            vkp_query_rays(scene, null(), null(), 1, hits.as_mut_ptr()),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(
            vkp_query_pixels(scene, null(), null(), pixels.as_ptr(), 1, hits.as_mut_ptr()),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        // Hits written over the rays they come from.
        let mut both = [DOWN, DOWN];
        let alias = both.as_mut_ptr().cast::<VkpHit>();
        assert_eq!(
            vkp_query_rays(scene, null(), both.as_ptr(), 2, alias),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert!(last_error().contains("overlaps"));
        // Zero rays need no pointers.
        assert_eq!(
            vkp_query_rays(scene, null(), null(), 0, null_mut()),
            VkpStatus::VKP_OK
        );
    }
}

#[test]
fn scene_and_casts_through_the_c_abi() {
    let mut ctx: *mut VkpContext = null_mut();
    let mut scene: *mut VkpScene = null_mut();
    let mut hits = [NO_HIT; 4];
    let v = view(2, 2);
    // SAFETY: valid pointers throughout, except where the test passes invalid ones on
    // purpose (the engine must refuse them without touching them).
    unsafe {
        assert_eq!(
            vkp_context_create(&desc(-1, None), &mut ctx),
            VkpStatus::VKP_OK
        );
        assert_eq!(
            vkp_scene_create(ctx, null(), &TRIANGLE, 0, &mut scene),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert!(last_error().contains("count is 0"));
        assert_eq!(
            vkp_scene_create(ctx, null(), null(), 1, &mut scene),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(
            vkp_scene_create(null_mut(), null(), &TRIANGLE, 1, &mut scene),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(last_error(), "invalid argument: ctx is NULL");
        assert_eq!(
            vkp_scene_create(ctx, null(), &TRIANGLE, 1, &mut scene),
            VkpStatus::VKP_OK
        );

        let rays = [
            DOWN,
            VkpRay {
                origin: [5.0, 0.0, 0.0, 0.0],
                ..DOWN
            },
        ];
        assert_eq!(
            vkp_query_rays(scene, null(), rays.as_ptr(), 2, hits.as_mut_ptr()),
            VkpStatus::VKP_OK
        );
        assert_eq!(
            (hits[0].t, hits[0].prim, hits[0].a, hits[0].b),
            (5.0, 0, 0.25, 0.5)
        );
        assert_eq!(
            (hits[1].t, hits[1].prim, hits[1].a, hits[1].b),
            (f32::INFINITY, -1, 0.0, 0.0)
        );

        // Pixels and frame: the 2x2 view's four pixels, both ways.
        let pixels: [u32; 8] = [0, 0, 1, 0, 0, 1, 1, 1];
        assert_eq!(
            vkp_query_pixels(scene, null(), &v, pixels.as_ptr(), 4, hits.as_mut_ptr()),
            VkpStatus::VKP_OK
        );
        let mut frame = [NO_HIT; 4];
        assert_eq!(
            vkp_query_frame(scene, null(), &v, 0, 4, frame.as_mut_ptr()),
            VkpStatus::VKP_OK
        );
        for (h, f) in hits.iter().zip(&frame) {
            assert_eq!(
                (h.t.to_bits(), h.prim, h.a.to_bits(), h.b.to_bits()),
                (f.t.to_bits(), f.prim, f.a.to_bits(), f.b.to_bits())
            );
        }

        assert_other_queries(scene, &rays);
        assert_casts_refuse_bad_arguments(scene, &v);

        assert_eq!(vkp_context_validation_messages(ctx), 0);
        // The scene keeps the device alive after its context is gone.
        vkp_context_destroy(ctx);
        assert_eq!(
            vkp_query_rays(scene, null(), rays.as_ptr(), 1, hits.as_mut_ptr()),
            VkpStatus::VKP_OK
        );
        assert_eq!(hits[0].prim, 0);
        vkp_scene_destroy(scene);
        vkp_scene_destroy(null_mut());
        vkp_context_destroy(null_mut());
        assert_eq!(vkp_context_validation_messages(null()), 0);
    }
}

#[test]
fn scene_description_chooses_the_acceleration_and_stats_report_it() {
    let mut ctx: *mut VkpContext = null_mut();
    // SAFETY: valid pointers throughout, except where the test passes invalid ones on
    // purpose.
    unsafe {
        assert_eq!(
            vkp_context_create(&desc(-1, None), &mut ctx),
            VkpStatus::VKP_OK
        );
        let mut stats = VkpSceneStats::default();
        let mut hits = [NO_HIT; 1];
        for (accel, nodes) in [(VkpAccel::VKP_ACCEL_BVH, 1), (VkpAccel::VKP_ACCEL_BRUTE, 0)] {
            let mut scene: *mut VkpScene = null_mut();
            let d = VkpSceneDesc {
                accel: accel as u32,
            };
            assert_eq!(
                vkp_scene_create(ctx, &d, &TRIANGLE, 1, &mut scene),
                VkpStatus::VKP_OK
            );
            assert_eq!(
                vkp_query_rays(scene, null(), &DOWN, 1, hits.as_mut_ptr()),
                VkpStatus::VKP_OK
            );
            assert_eq!((hits[0].t, hits[0].prim), (5.0, 0));
            assert_eq!(vkp_scene_stats(scene, &mut stats), VkpStatus::VKP_OK);
            assert_eq!(stats.accel, accel as u32);
            assert_eq!(stats.triangles, 1);
            assert_eq!(stats.nodes, nodes);
            assert!(stats.device_bytes >= 48);
            assert_eq!(stats.bytes_per_triangle, stats.device_bytes as f64);
            assert_eq!(
                vkp_scene_stats(scene, null_mut()),
                VkpStatus::VKP_INVALID_ARGUMENT
            );
            vkp_scene_destroy(scene);
        }
        let mut scene: *mut VkpScene = null_mut();
        let bad = VkpSceneDesc { accel: 7 };
        assert_eq!(
            vkp_scene_create(ctx, &bad, &TRIANGLE, 1, &mut scene),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert!(last_error().contains("desc.accel is 7"), "{}", last_error());
        assert!(scene.is_null(), "no scene on failure");
        // A NULL desc is the default: a BVH.
        assert_eq!(
            vkp_scene_create(ctx, null(), &TRIANGLE, 1, &mut scene),
            VkpStatus::VKP_OK
        );
        assert_eq!(vkp_scene_stats(scene, &mut stats), VkpStatus::VKP_OK);
        assert_eq!(stats.accel, VkpAccel::VKP_ACCEL_BVH as u32);
        assert_eq!(
            vkp_scene_stats(null(), &mut stats),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        vkp_scene_destroy(scene);
        assert_eq!(vkp_context_validation_messages(ctx), 0);
        vkp_context_destroy(ctx);
    }
}

/// The instanced `scene` and its brute-force twin `flat` (the triangle placed at x = 0 as
/// prims 0.. and at x = 10 as prims 3..) with the two instances swapped, the second 2
/// nearer, answer `rays` (down from x = 0 and x = 10) swapped; a wrong matrix count and
/// NULL matrices are refused.
fn assert_instances_move(scene: *mut VkpScene, flat: *mut VkpScene, rays: &[VkpRay; 2]) {
    let mut hits = [NO_HIT; 2];
    // SAFETY: valid pointers, except the NULL matrices passed on purpose.
    unsafe {
        let mut stats: VkpSceneStats = std::mem::zeroed();
        assert_eq!(vkp_scene_stats(scene, &mut stats), VkpStatus::VKP_OK);
        assert_eq!((stats.instances, stats.triangles), (2, 4));
        // Swap them: the ray at x = 10 now meets instance 0 (prim 0), and the one at 0
        // instance 1 (prim 3), 2 nearer.
        let moved = [
            [1.0, 0.0, 0.0, 10.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0],
        ];
        for s in [scene, flat] {
            assert_eq!(
                vkp_scene_set_instance_transforms(s, moved.as_ptr().cast(), 2),
                VkpStatus::VKP_OK
            );
            assert_eq!(
                vkp_query_rays(s, null(), rays.as_ptr(), 2, hits.as_mut_ptr()),
                VkpStatus::VKP_OK
            );
            assert_eq!((hits[0].prim, hits[1].prim), (3, 0));
            assert_eq!(hits[0].t, 3.0);
        }
        assert_eq!(
            vkp_scene_set_instance_transforms(scene, moved.as_ptr().cast(), 1),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert!(last_error().contains("1 world matrices for 2 instances"));
        assert_eq!(
            vkp_scene_set_instance_transforms(scene, null(), 2),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
    }
}

/// The refusals of instanced scenes made from `mesh` placed by (valid) `instances`: a
/// bad mesh index, overlapping triangle ranges, a non-finite matrix, ids past 2^31, no
/// mesh, an unknown acceleration; each with a message naming the problem.
fn assert_instanced_scenes_refuse_bad_arguments(
    ctx: *mut VkpContext,
    mesh: &VkpMesh,
    instances: [VkpInstance; 2],
) {
    let mut scene: *mut VkpScene = null_mut();
    let bvh = VkpAccel::VKP_ACCEL_BVH as u32;
    // SAFETY: valid pointers, except the invalid ones passed on purpose.
    unsafe {
        let create = |instances: &[VkpInstance], out: *mut *mut VkpScene| {
            vkp_scene_create_instanced(
                ctx,
                mesh,
                1,
                instances.as_ptr(),
                instances.len() as u32,
                bvh,
                out,
            )
        };
        // `bad` is refused with `status` and a message containing `message`.
        let refuses = |bad: &[VkpInstance], status: VkpStatus, message: &str| {
            let mut out: *mut VkpScene = null_mut();
            assert_eq!(create(bad, &mut out), status);
            assert!(last_error().contains(message), "{}", last_error());
            assert!(out.is_null(), "a refused scene was made");
        };
        let invalid = VkpStatus::VKP_INVALID_ARGUMENT;
        let mut bad = instances;
        bad[1].mesh = 4;
        refuses(&bad, invalid, "instance 1: mesh 4 is out of range");
        let mut bad = instances;
        bad[1].first_triangle = 0;
        refuses(&bad, invalid, "instance 1: first_triangle 0");
        let mut bad = instances;
        bad[0].world[3] = f64::NAN;
        refuses(
            &bad,
            invalid,
            "instance 0: the world matrix has a non-finite entry",
        );
        let mut bad = instances;
        bad[1].first_triangle = i32::MAX as u32;
        refuses(&bad, VkpStatus::VKP_TOO_LARGE, "at most 2147483647");
        assert_eq!(
            vkp_scene_create_instanced(ctx, mesh, 0, instances.as_ptr(), 2, bvh, &mut scene),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(
            vkp_scene_create_instanced(ctx, mesh, 1, instances.as_ptr(), 2, 7, &mut scene),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
    }
    assert!(scene.is_null(), "a refused scene was made");
}

#[test]
fn instanced_scenes_through_the_c_abi() {
    let mut ctx: *mut VkpContext = null_mut();
    let mut scene: *mut VkpScene = null_mut();
    let mut flat: *mut VkpScene = null_mut();
    // The triangle at z = -5 as a mesh, placed twice: as it is and moved 10 along x.
    let mesh = VkpMesh {
        triangles: &TRIANGLE,
        count: 1,
    };
    let at = |x: f64| [1.0, 0.0, 0.0, x, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let instances = [
        VkpInstance {
            mesh: 0,
            first_triangle: 0,
            world: at(0.0),
        },
        VkpInstance {
            mesh: 0,
            first_triangle: 3,
            world: at(10.0),
        },
    ];
    let rays = [
        DOWN,
        VkpRay {
            origin: [10.0, 0.0, 0.0, 0.0],
            ..DOWN
        },
    ];
    let mut hits = [NO_HIT; 2];
    let bvh = VkpAccel::VKP_ACCEL_BVH as u32;
    // SAFETY: valid pointers throughout, except where the test passes invalid ones on
    // purpose (the engine must refuse them without touching them).
    unsafe {
        assert_eq!(
            vkp_context_create(&desc(-1, None), &mut ctx),
            VkpStatus::VKP_OK
        );
        assert_instanced_scenes_refuse_bad_arguments(ctx, &mesh, instances);
        let create = |instances: &[VkpInstance], out: *mut *mut VkpScene| {
            vkp_scene_create_instanced(
                ctx,
                &mesh,
                1,
                instances.as_ptr(),
                instances.len() as u32,
                bvh,
                out,
            )
        };
        assert_eq!(create(&instances, &mut scene), VkpStatus::VKP_OK);
        assert_eq!(
            vkp_scene_create_instanced(
                ctx,
                &mesh,
                1,
                instances.as_ptr(),
                2,
                VkpAccel::VKP_ACCEL_BRUTE as u32,
                &mut flat
            ),
            VkpStatus::VKP_OK
        );
        for s in [scene, flat] {
            assert_eq!(
                vkp_query_rays(s, null(), rays.as_ptr(), 2, hits.as_mut_ptr()),
                VkpStatus::VKP_OK
            );
            assert_eq!((hits[0].prim, hits[1].prim), (0, 3));
            assert_eq!(hits[0].t, 5.0);
        }
        assert_instances_move(scene, flat, &rays);
        assert_eq!(vkp_context_validation_messages(ctx), 0);
        vkp_scene_destroy(scene);
        vkp_scene_destroy(flat);
        vkp_context_destroy(ctx);
    }
}

#[test]
fn a_host_bvh_through_the_c_abi() {
    let mut ctx: *mut VkpContext = null_mut();
    let mut bvh: *mut VkpBvh = null_mut();
    let mut scene: *mut VkpScene = null_mut();
    let mut hits = [NO_HIT; 1];
    // SAFETY: valid pointers throughout, except where the test passes invalid ones on
    // purpose (the engine must refuse them without touching them).
    unsafe {
        assert_eq!(
            vkp_bvh_build(&TRIANGLE, 0, &mut bvh),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert!(last_error().contains("count is 0"));
        assert_eq!(vkp_bvh_build(&TRIANGLE, 1, &mut bvh), VkpStatus::VKP_OK);
        assert_eq!(
            vkp_context_create(&desc(-1, None), &mut ctx),
            VkpStatus::VKP_OK
        );
        assert_eq!(
            vkp_scene_create_from_bvh(ctx, null(), &mut scene),
            VkpStatus::VKP_INVALID_ARGUMENT
        );
        assert_eq!(last_error(), "invalid argument: bvh is NULL");
        assert_eq!(
            vkp_scene_create_from_bvh(ctx, bvh, &mut scene),
            VkpStatus::VKP_OK
        );
        vkp_bvh_destroy(bvh); // the scene does not need it
        vkp_bvh_destroy(null_mut());
        assert_eq!(
            vkp_query_rays(scene, null(), &DOWN, 1, hits.as_mut_ptr()),
            VkpStatus::VKP_OK
        );
        assert_eq!(
            (hits[0].t, hits[0].prim, hits[0].a, hits[0].b),
            (5.0, 0, 0.25, 0.5)
        );
        let mut stats = std::mem::zeroed::<VkpSceneStats>();
        assert_eq!(vkp_scene_stats(scene, &mut stats), VkpStatus::VKP_OK);
        assert_eq!(
            (stats.accel, stats.build_ms, stats.triangles),
            (VkpAccel::VKP_ACCEL_BVH as u32, 0.0, 1)
        );
        vkp_scene_destroy(scene);
        vkp_context_destroy(ctx);
    }
}
