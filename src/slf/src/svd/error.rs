use thiserror::Error;

#[derive(Debug, Error, PartialEq)]
pub enum SvdError {
    #[error("column has {found} rows, the factorisation {expected}")]
    ColumnLength { expected: usize, found: usize },
    #[error("mask has {found} entries, the column {expected}")]
    MaskLength { expected: usize, found: usize },
    #[error("column entry {row} is {value}; entries must be finite")]
    NotFinite { row: usize, value: f32 },
    #[error("rank {rank}: must be at least 1 and the working rank ({working_rank}) at least the rank")]
    Rank { rank: usize, working_rank: usize },
    #[error("no column with id {0}")]
    UnknownColumn(usize),
}
