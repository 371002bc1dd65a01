//! Tangent policy (placeholder).
