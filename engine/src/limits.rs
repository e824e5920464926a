//! How casting splits its work ([`Limits`]): rays per batch, triangles per brute-force
//! chunk, tests per submission, triangles per descriptor window, and the fence timeout.
//!
//! llvmpipe silently ends a shader invocation's loops after 65,535 iterations in total, so
//! a brute-force dispatch tests at most `chunk_triangles` (16,384) triangles per ray; the
//! best hit so far stays in the hit buffer between the chunks of a batch. Submissions are
//! kept to about `tests_per_submission` ray-triangle tests so none runs for long on a CPU
//! device, and every fence wait is bounded.

use std::time::Duration;

use crate::error::{Error, Result};

/// How casting splits its work. The defaults suit every device; tests lower them to reach
/// the multi-batch and multi-window paths with small inputs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Limits {
    /// Rays per batch (further capped by the device's binding and dispatch limits).
    pub batch_rays: u32,
    /// Triangles one dispatch tests per ray (at most 16,384, see above).
    pub chunk_triangles: u32,
    /// Ray-triangle tests one submission aims not to exceed.
    pub tests_per_submission: u64,
    /// Triangles per brute-force descriptor window (further capped by
    /// maxTexelBufferElements).
    pub window_triangles: u32,
    /// How long to wait for one submission (a cast's or an upload's) before giving up
    /// with `Error::Timeout`.
    pub fence_timeout: Duration,
}

/// The most triangles one dispatch may test per ray (see the module comment).
pub const MAX_CHUNK_TRIANGLES: u32 = 16_384;

impl Default for Limits {
    fn default() -> Self {
        Limits {
            batch_rays: 256 * 1024,
            chunk_triangles: MAX_CHUNK_TRIANGLES,
            tests_per_submission: 1 << 26,
            window_triangles: u32::MAX,
            fence_timeout: Duration::from_secs(30),
        }
    }
}

impl Limits {
    pub fn check(&self) -> Result<()> {
        if self.batch_rays == 0 || self.tests_per_submission == 0 || self.window_triangles == 0 {
            return Err(Error::InvalidArgument(format!(
                "casting limits must be positive: {self:?}"
            )));
        }
        if self.chunk_triangles == 0 || self.chunk_triangles > MAX_CHUNK_TRIANGLES {
            return Err(Error::InvalidArgument(format!(
                "chunk_triangles must be 1..={MAX_CHUNK_TRIANGLES}, not {}",
                self.chunk_triangles
            )));
        }
        Ok(())
    }
}
