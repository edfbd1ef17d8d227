//! Errors of the material module: a parameter out of range, named with its value.

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MaterialError {
    #[error("material parameter {name} = {value}: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: String,
        reason: String,
    },
}

pub type MaterialResult<T> = Result<T, MaterialError>;

pub(crate) fn check_unit_rgb(name: &'static str, v: [f64; 3]) -> MaterialResult<()> {
    if v.iter().all(|x| x.is_finite() && (0.0..=1.0).contains(x)) {
        Ok(())
    } else {
        Err(MaterialError::InvalidParameter {
            name,
            value: format!("{v:?}"),
            reason: "every channel must be finite and in [0, 1]".into(),
        })
    }
}
