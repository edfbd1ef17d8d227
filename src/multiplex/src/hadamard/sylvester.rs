//! Sylvester's doubling: already normalised.

use super::SignMatrix;

pub(crate) fn sylvester(log2_order: u32) -> SignMatrix {
    let order = 1usize << log2_order;
    // Entry (i, j) of the k-fold doubling is (−1)^{popcount(i & j)}.
    SignMatrix::from_fn(order, order, |i, j| {
        if (i & j).count_ones() % 2 == 0 {
            1
        } else {
            -1
        }
    })
}
