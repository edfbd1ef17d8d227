//! The local polynomial bases, in coordinates relative to the centre (so the normal
//! equations stay well conditioned for small supports).

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Basis {
    /// `1, x, y`
    Linear,
    /// `1, x, y, x², xy, y²`
    Quadratic,
}

impl Basis {
    pub fn len(self) -> usize {
        match self {
            Basis::Linear => 3,
            Basis::Quadratic => 6,
        }
    }
    pub fn is_empty(self) -> bool {
        false
    }
    /// The basis at `(dx, dy)` from the centre, scaled by the support so entries are O(1).
    pub fn eval(self, dx: f64, dy: f64, out: &mut [f64; 6]) {
        out[0] = 1.0;
        out[1] = dx;
        out[2] = dy;
        if self == Basis::Quadratic {
            out[3] = dx * dx;
            out[4] = dx * dy;
            out[5] = dy * dy;
        }
    }
}
