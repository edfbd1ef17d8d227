//! The descriptors of the journal's streams: every field with its type and units.

use super::*;

pub(super) fn field(name: &str, dtype: &str, units: &str) -> FieldDescriptor {
    FieldDescriptor { name: name.into(), dtype: dtype.into(), units: units.into() }
}

pub(super) fn descriptor_frames() -> Document {
    Document::Descriptor(DescriptorDoc {
        stream: "frames".into(),
        fields: vec![
            field("camera", "string", "none"),
            field("pattern", "integer", "none"),
            field("frame_code", "integer", "none"),
            field("exposure_secs", "number", "secs"),
            field("gain_db", "number", "db"),
            field("bit_depth", "integer", "bits"),
            field("pedestal_counts", "number", "counts"),
            field("exposure_start", "integer", "nanos"),
            field("pan_rad", "number", "rad"),
            field("tilt_rad", "number", "rad"),
            field("file", "file", "counts"),
            field("samples_sha256", "string", "none"),
            field("saturated_pixels", "integer", "pixels"),
            field("weight", "number", "none"),
        ],
    })
}

pub(super) fn descriptor_poses() -> Document {
    Document::Descriptor(DescriptorDoc {
        stream: "poses".into(),
        fields: vec![
            field("camera", "string", "none"),
            field("file", "file", "counts_per_sec"),
            field("width", "integer", "px"),
            field("height", "integer", "px"),
            field("valid_pixels", "integer", "pixels"),
            field("mean_value", "number", "counts_per_sec"),
            field("pixels_sha256", "string", "none"),
            field("skipped_patterns", "array", "none"),
        ],
    })
}

pub(super) fn descriptor_rejected_frames() -> Document {
    Document::Descriptor(DescriptorDoc {
        stream: "rejected-frames".into(),
        fields: vec![
            field("camera", "string", "none"),
            field("pattern", "integer", "none"),
            field("frame_code", "integer", "none"),
            field("expected_code", "integer", "none"),
            field("seen_code", "integer", "none"),
            field("min_contrast", "number", "none"),
            field("verdict", "string", "none"),
            field("exposure_start", "integer", "nanos"),
            field("file", "file", "counts"),
            field("samples_sha256", "string", "none"),
            field("exposure_secs", "number", "secs"),
        ],
    })
}
