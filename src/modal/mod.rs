//! Modal analysis.
