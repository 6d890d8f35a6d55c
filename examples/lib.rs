//! Holds nothing: this package exists for its examples (`examples/*.rs`, listed in
//! `examples/Cargo.toml`), kept apart from the library so that running one compiles only what
//! the examples need.
