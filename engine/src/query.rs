//! What a cast answers per ray (docs/conventions.md, "Queries"): the nearest hit, the
//! first K accepted hits in (t, prim) order, or whether any triangle is accepted. Every
//! acceleration answers every query through the same shader (pc.query, shared/types.h),
//! exactly as brute force does.

use crate::error::{Error, Result};
use crate::gpu_types::{QUERY_ANY, QUERY_HITS, QUERY_MAX_SLOTS, QUERY_NEAREST};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Query {
    /// The nearest accepted hit (ties: the lowest triangle index); one Hit per ray.
    #[default]
    Nearest,
    /// The first `k` accepted hits in (t, prim) order, `k` Hits per ray; slots past the
    /// last accepted hit are misses.
    Hits(u32),
    /// Whether any triangle is accepted: one Hit per ray, some accepted hit (which one is
    /// unspecified) or a miss. Traversal stops at the first.
    Any,
}

impl Query {
    /// The shader's QUERY_* value.
    pub fn kind(self) -> u32 {
        match self {
            Query::Nearest => QUERY_NEAREST,
            Query::Hits(_) => QUERY_HITS,
            Query::Any => QUERY_ANY,
        }
    }

    /// Hit slots per ray.
    pub fn slots(self) -> u32 {
        match self {
            Query::Hits(k) => k,
            Query::Nearest | Query::Any => 1,
        }
    }

    /// The query of a QUERY_* value and a slot count (the C ABI's VkpQuery).
    pub fn from_raw(kind: u32, slots: u32) -> Result<Query> {
        let q = match kind {
            QUERY_NEAREST => Query::Nearest,
            QUERY_HITS => Query::Hits(slots),
            QUERY_ANY => Query::Any,
            _ => {
                return Err(Error::InvalidArgument(format!(
                    "query kind {kind} is none of QUERY_NEAREST ({QUERY_NEAREST}), QUERY_HITS \
                     ({QUERY_HITS}) and QUERY_ANY ({QUERY_ANY})"
                )))
            }
        };
        if kind != QUERY_HITS && slots != 1 {
            return Err(Error::InvalidArgument(format!(
                "a nearest or any query has 1 hit slot per ray, not {slots}"
            )));
        }
        q.check()?;
        Ok(q)
    }

    pub fn check(self) -> Result<()> {
        if let Query::Hits(k) = self {
            if k == 0 || k > QUERY_MAX_SLOTS {
                return Err(Error::InvalidArgument(format!(
                    "a hits query keeps 1 to {QUERY_MAX_SLOTS} hits per ray, not {k}"
                )));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_queries_are_checked() {
        assert_eq!(Query::from_raw(QUERY_NEAREST, 1), Ok(Query::Nearest));
        assert_eq!(Query::from_raw(QUERY_HITS, 7), Ok(Query::Hits(7)));
        assert_eq!(Query::from_raw(QUERY_ANY, 1), Ok(Query::Any));
        for (kind, slots, says) in [
            (QUERY_HITS, 0, "1 to 1024 hits per ray, not 0"),
            (QUERY_HITS, QUERY_MAX_SLOTS + 1, "not 1025"),
            (QUERY_ANY, 2, "1 hit slot per ray, not 2"),
            (9, 1, "query kind 9 is none of"),
        ] {
            let e = Query::from_raw(kind, slots).unwrap_err();
            assert!(e.to_string().contains(says), "{e}");
        }
    }
}
