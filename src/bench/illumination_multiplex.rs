//! The multiplexing figures on the twin (var(H) against its prediction, the chooser).

use crate::bench::figure::Figure;

pub fn figures(_accuracy: bool) -> Result<Vec<Figure>, String> {
    Ok(Vec::new())
}
