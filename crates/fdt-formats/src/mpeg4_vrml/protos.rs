//! PROTO declarations of the MPEG-4 face nodes for the VRML97 flavour.
//!
//! Field names, kinds and defaults are GPAC's node tables (see `docs/output-formats.md`); the
//! MPEG-4 node data types (`SFFDPNode`, `MF3DNode`, …) become `SFNode`/`MFNode`, so a VRML97
//! browser parses the file without unknown-node warnings.
//!
//! One deliberate difference makes the model visible in a VRML97 browser: `Face.fdp` is
//! declared `MFNode` (the file still writes the single `fdp FDP { … }`, which is valid MFNode
//! syntax), so the Face's body `Group { children IS fdp }` shows the FDP, whose body
//! `Group { children IS faceSceneGraph }` shows the model. An `SFNode` field could not be
//! routed into any rendered grouping field. The other bodies are empty Groups: tables render
//! nothing.

/// The declarations, written after the header of the VRML97 flavour.
pub const VRML97_PROTOS: &str = "\
PROTO Face [
  exposedField SFNode fap NULL
  exposedField MFNode fdp []
  exposedField SFNode fit NULL
  exposedField SFNode ttsSource NULL
  exposedField MFNode renderedFace []
] { Group { children IS fdp } }
PROTO FDP [
  exposedField SFNode featurePointsCoord NULL
  exposedField SFNode textureCoord NULL
  exposedField MFNode faceDefTables []
  exposedField MFNode faceSceneGraph []
  field SFBool useOrthoTexture FALSE
] { Group { children IS faceSceneGraph } }
PROTO FaceDefTables [
  field SFInt32 fapID 1
  field SFInt32 highLevelSelect 1
  exposedField MFNode faceDefMesh []
  exposedField MFNode faceDefTransform []
] { Group { } }
PROTO FaceDefMesh [
  field SFNode faceSceneGraphNode NULL
  field MFInt32 intervalBorders []
  field MFInt32 coordIndex []
  field MFVec3f displacements []
] { Group { } }
PROTO FaceDefTransform [
  field SFNode faceSceneGraphNode NULL
  field SFInt32 fieldId 1
  field SFRotation rotationDef 0 0 1 0
  field SFVec3f scaleDef 1 1 1
  field SFVec3f translationDef 0 0 0
] { Group { } }
";
