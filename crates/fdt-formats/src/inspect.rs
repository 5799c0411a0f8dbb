//! `fdt-build inspect FILE`: a summary of any output file.
