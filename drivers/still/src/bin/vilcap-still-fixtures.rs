//! Writes the still-camera fixture set (TIFF/DNG with real EXIF, JPEG, EXIF-less and
//! half-written files, a short bracketed sequence) into the folder given.
//! Usage: vilcap-still-fixtures <outdir>   (scripts/make-still-fixtures.sh runs it)

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args_os().skip(1);
    let (Some(dir), None) = (args.next(), args.next()) else {
        eprintln!("usage: vilcap-still-fixtures <outdir>");
        return ExitCode::from(2);
    };
    match vilcap_still::fixtures::write_fixture_set(&PathBuf::from(dir)) {
        Ok(written) => {
            for path in written {
                println!("{}", path.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("vilcap-still-fixtures: {e}");
            ExitCode::FAILURE
        }
    }
}
