//! Erhu model.
