//! `vilcap sim pan-tilt --protocol flir|dynamixel`: a protocol simulator on its own.

use crate::cli::args::{PanTiltProtocol, SimArgs, SimDevice};
use anyhow::{Context, Result};
use std::process::ExitCode;

pub fn run(args: &SimArgs) -> Result<ExitCode> {
    match &args.device {
        SimDevice::PanTilt(a) => match a.protocol {
            PanTiltProtocol::Flir => {
                let mut config = vilcap_ptu_flir::SimConfig::default();
                if let Some(baud) = a.baud {
                    config.baud = baud;
                }
                vilcap_ptu_flir::serve_forever(config).context("FLIR PTU simulator")?;
            }
            PanTiltProtocol::Dynamixel => {
                let mut config = vilcap_dynamixel::SimConfig::default();
                if let Some(baud) = a.baud {
                    config.baud = baud;
                }
                vilcap_dynamixel::serve_forever(config).context("Dynamixel simulator")?;
            }
        },
    }
    Ok(ExitCode::SUCCESS)
}
