use thiserror::Error;

#[derive(Debug, Error, PartialEq)]
pub enum WlsError {
    #[error("view direction {0:?} is not a finite unit vector in the upper hemisphere")]
    Direction([f64; 3]),
    #[error("sample value {0:?} is not finite")]
    Value([f64; 3]),
    #[error("support radius {0} must be positive and finite")]
    Support(f64),
    #[error("layout needs at least one centre; asked for {0}")]
    Layout(usize),
}
