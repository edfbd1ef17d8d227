//! Mesa (lavapipe, EGL) wants `XDG_RUNTIME_DIR` and prints an error for every device it
//! opens without one. A process that opens GPU devices calls this first, while it has
//! one thread (setting the environment is not safe once other threads read it).

/// Point `XDG_RUNTIME_DIR` at a private folder of this process when it is unset.
pub fn ensure_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    use std::os::unix::fs::DirBuilderExt;
    // One folder per user, reused by every run (not one per process left behind).
    let user = std::env::var("USER").unwrap_or_else(|_| "user".into());
    let dir = std::env::temp_dir().join(format!("vilcap-xdg-{user}"));
    if std::fs::DirBuilder::new().mode(0o700).create(&dir).is_ok() || dir.is_dir() {
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
    }
}
