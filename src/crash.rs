//! Test-only crash hook: with the `test-hooks` feature, `VILCAP_CRASH_AT=<point>:<k>`
//! kills the process (no unwinding, no cleanup, like a power cut) the k-th time
//! (1-based) execution passes `point`. Without the feature this compiles to nothing.

#[cfg(feature = "test-hooks")]
mod imp {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};

    fn target() -> &'static Option<(String, u64)> {
        static TARGET: OnceLock<Option<(String, u64)>> = OnceLock::new();
        TARGET.get_or_init(|| {
            let spec = std::env::var("VILCAP_CRASH_AT").ok()?;
            let (point, k) = spec.rsplit_once(':')?;
            Some((point.to_string(), k.parse().ok()?))
        })
    }

    pub fn point(name: &str) {
        let Some((want, k)) = target() else { return };
        if want != name {
            return;
        }
        static COUNTS: OnceLock<Mutex<HashMap<String, u64>>> = OnceLock::new();
        let mut counts = COUNTS.get_or_init(Default::default).lock().unwrap_or_else(|p| p.into_inner());
        let n = counts.entry(name.to_string()).or_insert(0);
        *n += 1;
        if *n == *k {
            eprintln!("vilcap: test crash hook fired at {name}:{k}");
            std::process::abort();
        }
    }
}

/// Mark a point where a test may crash the process. Names are listed in
/// docs/crash-points.md.
#[inline]
pub fn point(_name: &str) {
    #[cfg(feature = "test-hooks")]
    imp::point(_name);
}
