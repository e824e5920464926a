//! The arguments of a cast, checked before anything reaches the GPU: no NaN in a view or
//! a ray, a view of positive size, pixels inside the view, frame pixels inside the frame
//! (and below pixel index 2^32, which the shaders' 32-bit indices need).

use crate::error::{Error, Result};
use crate::gpu_types::{Ray, View};

/// `what` names the value in the error only: it is not formatted unless one is NaN (a cast
/// checks millions of rays).
fn check_floats(what: impl Fn() -> String, names: &[&str], values: &[[f32; 4]]) -> Result<()> {
    for (name, v) in names.iter().zip(values) {
        if let Some(i) = v.iter().position(|x| x.is_nan()) {
            return Err(Error::InvalidArgument(format!(
                "{}.{name}[{i}] is NaN",
                what()
            )));
        }
    }
    Ok(())
}

pub fn check_view(view: &View) -> Result<()> {
    check_floats(
        || "view".to_string(),
        &["eye", "x", "y", "z", "frustum", "depth"],
        &[view.eye, view.x, view.y, view.z, view.frustum, view.depth],
    )?;
    let [w, h, ..] = view.size;
    if w == 0 || h == 0 {
        return Err(Error::InvalidArgument(format!(
            "view size is {w}x{h}; width and height must be positive"
        )));
    }
    Ok(())
}

pub fn check_pixels(view: &View, pixels: &[[u32; 2]]) -> Result<()> {
    let [w, h, ..] = view.size;
    match pixels.iter().position(|&[x, y]| x >= w || y >= h) {
        Some(i) => Err(Error::InvalidArgument(format!(
            "pixel {i} is ({}, {}), outside the {w}x{h} view",
            pixels[i][0], pixels[i][1]
        ))),
        None => Ok(()),
    }
}

pub fn check_frame(view: &View, first: u32, count: usize) -> Result<()> {
    let [w, h, ..] = view.size;
    let pixels = u64::from(w) * u64::from(h);
    let end = u64::from(first) + count as u64;
    if end > pixels {
        return Err(Error::InvalidArgument(format!(
            "frame pixels {first}..{end} reach beyond the {w}x{h} view ({pixels} pixels)"
        )));
    }
    // The shader indexes frame pixels with a 32-bit uint.
    if end > 1 << 32 {
        return Err(Error::InvalidArgument(format!(
            "frame pixels {first}..{end} go past pixel index 2^32 - 1"
        )));
    }
    Ok(())
}

pub fn check_rays(rays: &[Ray]) -> Result<()> {
    check_rays_from(0, rays)
}

/// `check_rays` of rays `first ..` of a cast (the error names the ray by its index there).
pub fn check_rays_from(first: usize, rays: &[Ray]) -> Result<()> {
    for (i, r) in rays.iter().enumerate() {
        check_floats(
            || format!("ray {}", first + i),
            &["origin", "direction"],
            &[r.origin, r.direction],
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(w: u32, h: u32) -> View {
        View {
            size: [w, h, 0, 0],
            ..View::default()
        }
    }

    #[test]
    fn argument_checks_name_the_bad_value() {
        let mut v = view(4, 3);
        v.frustum[2] = f32::NAN;
        let e = check_view(&v).unwrap_err();
        assert_eq!(e, Error::InvalidArgument("view.frustum[2] is NaN".into()));
        let e = check_view(&view(0, 3)).unwrap_err();
        assert!(e.to_string().contains("0x3"), "{e}");
        let e = check_pixels(&view(4, 3), &[[0, 0], [3, 2], [1, 3]]).unwrap_err();
        assert!(
            e.to_string()
                .contains("pixel 2 is (1, 3), outside the 4x3 view"),
            "{e}"
        );
        assert!(check_frame(&view(4, 3), 10, 2).is_ok());
        let e = check_frame(&view(4, 3), 10, 3).unwrap_err();
        assert!(e.to_string().contains("10..13"), "{e}");
        let mut r = Ray::default();
        r.direction[3] = f32::NAN;
        let e = check_rays(&[Ray::default(), r]).unwrap_err();
        assert!(e.to_string().contains("ray 1.direction[3] is NaN"), "{e}");
        assert!(check_frame(&view(u32::MAX, u32::MAX), u32::MAX, 2).is_err());
    }
}
