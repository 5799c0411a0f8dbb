//! The FAP modelers.
