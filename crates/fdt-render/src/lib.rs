//! Software previews of faces (in progress).

pub mod pose;
