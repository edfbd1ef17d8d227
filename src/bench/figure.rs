//! A figure an issue names: measured when the command runs, printed on its own line as
//! `name: value unit (bound …, pass|fail)` or `(reported)`.

use std::fmt;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Judged everywhere, CI included.
    Accuracy,
    /// Judged only where the machine is quiet (`--timing`); CI does not run them.
    Timing,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    AtMost(f64),
    AtLeast(f64),
    /// Printed, not judged.
    Reported,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub name: String,
    pub value: f64,
    pub unit: String,
    pub bound: Bound,
    pub kind: Kind,
}

impl Figure {
    pub fn new(name: &str, value: f64, unit: &str, bound: Bound, kind: Kind) -> Self {
        Figure { name: name.into(), value, unit: unit.into(), bound, kind }
    }
    pub fn passes(&self) -> bool {
        match self.bound {
            Bound::AtMost(b) => self.value <= b,
            Bound::AtLeast(b) => self.value >= b,
            Bound::Reported => true,
        }
    }
}

fn num(v: f64) -> String {
    if v == 0.0 || (v.abs() >= 1e-3 && v.abs() < 1e6) {
        format!("{}", (v * 1e6).round() / 1e6)
    } else {
        format!("{v:.3e}")
    }
}

impl fmt::Display for Figure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {} {} ", self.name, num(self.value), self.unit)?;
        let verdict = if self.passes() { "pass" } else { "fail" };
        match self.bound {
            Bound::AtMost(b) => write!(f, "(bound ≤ {} {}, {verdict})", num(b), self.unit),
            Bound::AtLeast(b) => write!(f, "(bound ≥ {} {}, {verdict})", num(b), self.unit),
            Bound::Reported => write!(f, "(reported)"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_print_on_one_line_with_their_verdict() {
        let f = Figure::new("x_secs", 0.5, "s", Bound::AtMost(1.0), Kind::Timing);
        assert_eq!(f.to_string(), "x_secs: 0.5 s (bound ≤ 1 s, pass)");
        let g = Figure::new("n_count", 3.0, "count", Bound::AtMost(0.0), Kind::Accuracy);
        assert!(!g.passes());
        assert_eq!(g.to_string(), "n_count: 3 count (bound ≤ 0 count, fail)");
        assert_eq!(Figure::new("r", 2.0, "s", Bound::Reported, Kind::Timing).to_string(), "r: 2 s (reported)");
    }
}
