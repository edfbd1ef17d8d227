//! A construction for an order, in a fixed preference: Sylvester, then Paley I and II
//! over primes, then Paley I and II over prime powers, then Kronecker products with the
//! smallest left factor. So 28 is Paley II q = 13 (not Paley I over GF(27)), 36 Paley II
//! q = 17 and 40 the Kronecker product of 2 and Paley I q = 19.

use super::{build_hadamard, galois::as_prime_power, Construction, SignMatrix, MAX_HADAMARD_ORDER};

/// A normalised Hadamard matrix of `order` and the construction that made it, or `None`
/// when none of the constructions here reaches that order (every order that is not 1, 2
/// or a multiple of 4, and multiples of 4 such as 92 that need other constructions).
pub fn hadamard(order: usize) -> Option<(SignMatrix, Construction)> {
    let construction = find_construction(order)?;
    let matrix = build_hadamard(&construction).ok()?;
    Some((matrix, construction))
}

/// The construction `hadamard(order)` would use.
pub fn find_construction(order: usize) -> Option<Construction> {
    if order == 0 || order > MAX_HADAMARD_ORDER || (order > 2 && !order.is_multiple_of(4)) {
        return None;
    }
    if order.is_power_of_two() {
        return Some(Construction::Sylvester {
            log2_order: order.trailing_zeros(),
        });
    }
    let paley_one_q = ((order - 1) % 4 == 3)
        .then(|| as_prime_power(order - 1))
        .flatten();
    let paley_two_q = (order.is_multiple_of(2)
        && (order / 2).checked_sub(1).is_some_and(|q| q % 4 == 1))
    .then(|| as_prime_power(order / 2 - 1))
    .flatten();
    let prime = |q: &Option<super::PrimePower>| q.is_some_and(|q| q.exponent == 1);
    if prime(&paley_one_q) {
        return paley_one_q.map(|q| Construction::PaleyI { q });
    }
    if prime(&paley_two_q) {
        return paley_two_q.map(|q| Construction::PaleyII { q });
    }
    if let Some(q) = paley_one_q {
        return Some(Construction::PaleyI { q });
    }
    if let Some(q) = paley_two_q {
        return Some(Construction::PaleyII { q });
    }
    // Factors of a Hadamard order are themselves 1, 2 or multiples of 4.
    (2..order)
        .filter(|left| order.is_multiple_of(*left))
        .find_map(|left| {
            let left_construction = find_construction(left)?;
            let right_construction = find_construction(order / left)?;
            Some(Construction::Kronecker {
                left: Box::new(left_construction),
                right: Box::new(right_construction),
            })
        })
}

#[cfg(test)]
mod tests {
    use super::super::{is_hadamard, is_normalised, PrimePower};
    use super::*;

    #[test]
    fn every_order_up_to_64_is_built_and_checked() {
        for order in 1..=64 {
            let expected = order == 1 || order == 2 || order % 4 == 0;
            match hadamard(order) {
                Some((matrix, construction)) => {
                    assert!(expected, "order {order} should have no Hadamard matrix");
                    assert_eq!(construction.order(), Some(order));
                    assert_eq!(matrix.nrows(), order);
                    assert!(is_hadamard(&matrix), "order {order} by {construction}");
                    assert!(is_normalised(&matrix), "order {order} by {construction}");
                }
                None => assert!(!expected, "order {order} should be constructible"),
            }
        }
    }

    #[test]
    fn preferred_constructions_are_the_documented_ones() {
        let named = |order| find_construction(order).unwrap().to_string();
        assert_eq!(named(32), "Sylvester 2^5");
        assert_eq!(named(20), "Paley I q=19");
        assert_eq!(named(28), "Paley II q=13");
        assert_eq!(named(36), "Paley II q=17");
        assert_eq!(named(40), "Kronecker (Sylvester 2^1) ⊗ (Paley I q=19)");
        assert_eq!(named(52), "Paley II q=25 = 5^2");
        assert_eq!(named(56), "Kronecker (Sylvester 2^1) ⊗ (Paley II q=13)");
        assert!(
            find_construction(92).is_none(),
            "92 needs Williamson's construction"
        );
        assert!(hadamard(1 << 20).is_none(), "beyond MAX_HADAMARD_ORDER");
    }

    #[test]
    fn prime_power_fields_give_hadamard_matrices() {
        for (construction, order) in [
            (
                Construction::PaleyI {
                    q: PrimePower {
                        prime: 3,
                        exponent: 3,
                    },
                },
                28,
            ),
            (
                Construction::PaleyII {
                    q: PrimePower {
                        prime: 3,
                        exponent: 2,
                    },
                },
                20,
            ),
            (
                Construction::PaleyII {
                    q: PrimePower {
                        prime: 5,
                        exponent: 2,
                    },
                },
                52,
            ),
            (
                Construction::PaleyI {
                    q: PrimePower {
                        prime: 7,
                        exponent: 3,
                    },
                },
                344,
            ),
        ] {
            let matrix = build_hadamard(&construction).unwrap();
            assert_eq!(matrix.nrows(), order);
            assert!(is_hadamard(&matrix), "{construction}");
        }
    }

    #[test]
    fn wrong_residues_and_non_prime_powers_are_refused() {
        let q = PrimePower {
            prime: 13,
            exponent: 1,
        };
        assert!(build_hadamard(&Construction::PaleyI { q }).is_err());
        let q = PrimePower {
            prime: 19,
            exponent: 1,
        };
        assert!(build_hadamard(&Construction::PaleyII { q }).is_err());
        let q = PrimePower {
            prime: 15,
            exponent: 1,
        };
        assert!(build_hadamard(&Construction::PaleyI { q }).is_err());
    }

    #[test]
    fn a_corrupted_matrix_fails_the_check() {
        let (mut matrix, _) = hadamard(12).unwrap();
        matrix[(3, 5)] *= -1;
        assert!(!is_hadamard(&matrix));
        matrix[(3, 5)] = 0;
        assert!(!is_hadamard(&matrix));
    }
}
