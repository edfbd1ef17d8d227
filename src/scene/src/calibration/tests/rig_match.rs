//! A calibration is checked against the rig that names it: its name, its cameras, their
//! image sizes and the projector's resolution.

use super::fixture::full_set;
use crate::rig::RigFile;

/// The plain simulated rig, resized to the fixture's cameras (4 × 3) and projector (8 × 6),
/// with a second camera.
fn rig() -> RigFile {
    let text = include_str!("../../../../../calibration/sim/rig.toml");
    let mut rig = RigFile::parse(text, "rig.toml").unwrap();
    rig.projector.width_px = 8;
    rig.projector.height_px = 6;
    rig.cameras[0].width_px = 4;
    rig.cameras[0].height_px = 3;
    let mut second = rig.cameras[0].clone();
    second.name = "cam1".into();
    rig.cameras.push(second);
    rig
}

#[test]
fn a_calibration_made_for_the_rig_matches() {
    full_set().check_matches_rig(&rig()).unwrap();
}

#[test]
fn each_mismatch_names_its_field() {
    let cases: [(&str, Box<dyn Fn(&mut RigFile)>, &str); 5] = [
        ("rig", Box::new(|r| r.name = "other".into()), "calibration is for rig `sim`"),
        ("cameras[1].name", Box::new(|r| r.cameras.truncate(1)), "camera `cam1` is not in the rig"),
        ("cameras[0].intrinsics.image_width_px", Box::new(|r| r.cameras[0].width_px = 1024), "intrinsics are for 4 x 3 px"),
        ("screen.projector_width_px", Box::new(|r| r.projector.width_px = 1024), "screen is for a 8 x 6 px projector"),
        ("screen.projector_width_px", Box::new(|r| r.projector.height_px = 768), "the rig's is 8 x 768 px"),
    ];
    for (field, change, reason) in cases {
        let mut r = rig();
        change(&mut r);
        let fault = full_set().check_matches_rig(&r).unwrap_err();
        assert_eq!(fault.field(), field, "{fault}");
        assert!(fault.reason.contains(reason), "{fault}");
    }
}
