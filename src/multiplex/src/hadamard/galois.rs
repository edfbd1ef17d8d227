//! Finite fields GF(p^k) for the Paley constructions.
//!
//! Paley needs only the quadratic character χ of the field, so elements are plain
//! indices `0..q`: the base-p digits of an index are its polynomial's coefficients
//! (lowest first). The modulus is the first monic degree-k polynomial (in a fixed
//! order) for which the quotient ring has no zero divisors — a finite commutative ring
//! without zero divisors is a field, so the choice is checked, not assumed.

use super::PrimePower;

/// GF(q), q = p^k, with its quadratic character tabulated.
#[derive(Debug, Clone)]
pub(crate) struct GaloisField {
    prime: usize,
    exponent: usize,
    /// `x^k ≡ −Σ reduction[i] x^i`: the low coefficients of the monic modulus.
    modulus_low: Vec<usize>,
    /// χ(a): 0 for a = 0, +1 for non-zero squares, −1 otherwise.
    quadratic_character: Vec<i32>,
}

impl GaloisField {
    /// Builds GF(p^k); `None` if `p` is not prime or no modulus makes a field
    /// (which cannot happen for a prime `p`, but is checked rather than trusted).
    pub(crate) fn new(q: PrimePower) -> Option<Self> {
        let prime = q.prime as usize;
        let exponent = q.exponent as usize;
        if !is_prime(q.prime) || exponent == 0 {
            return None;
        }
        let size = q.value()?;
        let mut field = GaloisField {
            prime,
            exponent,
            modulus_low: vec![0; exponent],
            quadratic_character: Vec::new(),
        };
        if exponent > 1 {
            let candidates = prime.checked_pow(exponent as u32)?;
            let found = (0..candidates).find(|&code| {
                field.modulus_low = field.digits(code);
                field.has_no_zero_divisors(size)
            });
            found?;
        }
        let mut character = vec![-1; size];
        character[0] = 0;
        for x in 1..size {
            character[field.mul(x, x)] = 1;
        }
        field.quadratic_character = character;
        Some(field)
    }

    pub(crate) fn size(&self) -> usize {
        self.quadratic_character.len()
    }

    pub(crate) fn character(&self, a: usize) -> i32 {
        self.quadratic_character[a]
    }

    pub(crate) fn sub(&self, a: usize, b: usize) -> usize {
        let (da, db) = (self.digits(a), self.digits(b));
        let diff: Vec<usize> = da
            .iter()
            .zip(&db)
            .map(|(x, y)| (x + self.prime - y) % self.prime)
            .collect();
        self.compose_digits(&diff)
    }

    fn mul(&self, a: usize, b: usize) -> usize {
        let (da, db) = (self.digits(a), self.digits(b));
        let k = self.exponent;
        let mut product = vec![0usize; 2 * k];
        for (i, x) in da.iter().enumerate() {
            for (j, y) in db.iter().enumerate() {
                product[i + j] = (product[i + j] + x * y) % self.prime;
            }
        }
        // Reduce from the top: x^d = x^(d−k) · x^k ≡ −x^(d−k) Σ low[i] x^i.
        for degree in (k..2 * k).rev() {
            let top = product[degree];
            if top == 0 {
                continue;
            }
            product[degree] = 0;
            for (i, low) in self.modulus_low.iter().enumerate() {
                let idx = degree - k + i;
                product[idx] = (product[idx] + self.prime * self.prime - top * low) % self.prime;
            }
        }
        self.compose_digits(&product[..k])
    }

    fn has_no_zero_divisors(&self, size: usize) -> bool {
        (1..size).all(|a| (a..size).all(|b| self.mul(a, b) != 0))
    }

    fn digits(&self, mut value: usize) -> Vec<usize> {
        let mut digits = vec![0; self.exponent];
        for digit in digits.iter_mut() {
            *digit = value % self.prime;
            value /= self.prime;
        }
        digits
    }

    fn compose_digits(&self, digits: &[usize]) -> usize {
        digits.iter().rev().fold(0, |acc, d| acc * self.prime + d)
    }
}

pub(crate) fn is_prime(n: u32) -> bool {
    n >= 2
        && (2..)
            .take_while(|d: &u32| d * d <= n)
            .all(|d| !n.is_multiple_of(d))
}

/// `n = p^k` with `p` prime and `k ≥ 1`, if it is one.
pub(crate) fn as_prime_power(n: usize) -> Option<PrimePower> {
    let n32 = u32::try_from(n).ok()?;
    let prime = (2..=n32).find(|d| n32 % d == 0)?;
    let mut rest = n32;
    let mut exponent = 0;
    while rest % prime == 0 {
        rest /= prime;
        exponent += 1;
    }
    (rest == 1).then_some(PrimePower { prime, exponent })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: the field axioms that Paley relies on, for every field it uses up
    /// to order 64 (and a few more).
    #[test]
    fn fields_are_fields_and_half_the_nonzero_elements_are_squares() {
        for q in [3usize, 5, 7, 9, 11, 13, 25, 27, 49, 81, 125] {
            let field = GaloisField::new(as_prime_power(q).unwrap()).unwrap();
            assert_eq!(field.size(), q);
            let squares = (1..q).filter(|&a| field.character(a) == 1).count();
            assert_eq!(squares, (q - 1) / 2, "q = {q}");
            for a in 1..q {
                let inverses = (1..q).filter(|&b| field.mul(a, b) == 1).count();
                assert_eq!(inverses, 1, "q = {q}, a = {a}");
                assert_eq!(field.sub(a, a), 0);
            }
            // χ is multiplicative.
            for a in 1..q {
                for b in 1..q {
                    let ab = field.mul(a, b);
                    assert_eq!(field.character(ab), field.character(a) * field.character(b));
                }
            }
        }
    }

    #[test]
    fn prime_powers_are_recognised() {
        assert_eq!(
            as_prime_power(27),
            Some(PrimePower {
                prime: 3,
                exponent: 3
            })
        );
        assert_eq!(
            as_prime_power(25),
            Some(PrimePower {
                prime: 5,
                exponent: 2
            })
        );
        assert_eq!(
            as_prime_power(19),
            Some(PrimePower {
                prime: 19,
                exponent: 1
            })
        );
        assert_eq!(as_prime_power(15), None);
        assert_eq!(as_prime_power(1), None);
        assert!(GaloisField::new(PrimePower {
            prime: 4,
            exponent: 1
        })
        .is_none());
    }
}
