//! Writers and readers of MPEG-4 BIFS-text/VRML, JSON and glTF.
