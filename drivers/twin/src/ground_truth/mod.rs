//! ground_truth
