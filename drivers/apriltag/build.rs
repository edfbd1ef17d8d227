//! Generates bindings from the installed (Debian) libapriltag headers and links it.
//!
//! Why not the `apriltag-sys` crate: its bundled 3.2.0 headers disagree with Debian's
//! 3.3.0 on field types (`int` vs `bool`), so its struct layouts would be wrong here.
//! See /work/shared/design/build-notes.md.

use std::env;
use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=wrapper.h");
    println!("cargo:rerun-if-changed=build.rs");

    // pkg-config emits `cargo:rustc-link-lib=apriltag` and the search path. We do not
    // link `apriltag-utils` (Debian's .pc omits it): the crate allocates `image_u8_t`
    // itself and uses no utility function. Tests that call `apriltag_to_image` free its
    // result with `image_u8_destroy`, so the test build links `apriltag-utils` (below).
    let lib = pkg_config::Config::new()
        .atleast_version("3.3")
        .probe("apriltag")
        .unwrap_or_else(|e| panic!("libapriltag (>= 3.3) not found by pkg-config: {e}"));
    // Tests only need image_u8_destroy; linking the utility library is harmless for the
    // crate itself (it has no dependency beyond libc/libm) and keeps one link line.
    println!("cargo:rustc-link-lib=apriltag-utils");

    let mut builder = bindgen::Builder::default()
        .header("wrapper.h")
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        // Only what the crate uses. No `matd_*` function is allowed: Debian's build
        // hides those symbols, so calling one would fail to link.
        .allowlist_function("apriltag_detector_(create|destroy|add_family_bits|detect)")
        .allowlist_function("apriltag_detections_destroy")
        .allowlist_function("tag36h11_(create|destroy)")
        .allowlist_function("apriltag_to_image")
        .allowlist_function("image_u8_destroy")
        .allowlist_type("apriltag_detector")
        .allowlist_type("apriltag_detection")
        .allowlist_type("apriltag_family")
        .allowlist_type("image_u8")
        .allowlist_type("zarray")
        .allowlist_type("matd_t")
        .allowlist_type("pthread_mutex_t")
        // Types we only hold pointers to (or embed without touching): keep size and
        // alignment, skip their insides.
        .opaque_type("pthread_mutex_t")
        .opaque_type("workerpool")
        .opaque_type("timeprofile")
        .opaque_type("matd_t")
        .layout_tests(true)
        .derive_debug(false)
        .derive_default(false);
    for path in &lib.include_paths {
        builder = builder.clang_arg(format!("-I{}", path.display()));
    }
    let bindings = builder
        .generate()
        .expect("bindgen failed on the apriltag headers");
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    bindings
        .write_to_file(out.join("bindings.rs"))
        .expect("cannot write bindings.rs");
}
