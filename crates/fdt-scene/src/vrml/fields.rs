//! The field tables of the built-in nodes: the 54 VRML97 nodes and the MPEG-4 face nodes.
//!
//! The tables are written below in the syntax of a PROTO interface (`Name [ exposedField SFVec3f
//! translation 0 0 0 … ]`) and read once, on first use, by the VRML parser itself, so defaults
//! are real typed values. The MPEG-4 field lists follow GPAC's node templates (declaration
//! order); the 66 low-level fields of `FAP` are generated from [`FAP_FIELD_NAMES`].

use super::ast::{Access, FieldDecl, FieldType};
use std::sync::OnceLock;

/// The declared fields and events of one built-in node type.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeSpec {
    /// The node type name.
    pub name: String,
    /// Its interface, in the order the standard lists it.
    pub fields: Vec<FieldDecl>,
}

impl NodeSpec {
    /// The declaration named `name`.
    pub fn decl(&self, name: &str) -> Option<&FieldDecl> {
        self.fields.iter().find(|d| d.name == name)
    }
}

/// The BIFS field names of the low-level FAPs 3–68 in the MPEG-4 `FAP` node, in FAP order.
///
/// They follow the 14496-2 FAP names except FAPs 6, 7, 10, 11, 53 and 54 (GPAC templates).
pub const FAP_FIELD_NAMES: [&str; 66] = [
    "open_jaw",
    "lower_t_midlip",
    "raise_b_midlip",
    "stretch_l_corner",
    "stretch_r_corner",
    "lower_t_lip_lm",
    "lower_t_lip_rm",
    "lower_b_lip_lm",
    "lower_b_lip_rm",
    "raise_l_cornerlip",
    "raise_r_cornerlip",
    "thrust_jaw",
    "shift_jaw",
    "push_b_lip",
    "push_t_lip",
    "depress_chin",
    "close_t_l_eyelid",
    "close_t_r_eyelid",
    "close_b_l_eyelid",
    "close_b_r_eyelid",
    "yaw_l_eyeball",
    "yaw_r_eyeball",
    "pitch_l_eyeball",
    "pitch_r_eyeball",
    "thrust_l_eyeball",
    "thrust_r_eyeball",
    "dilate_l_pupil",
    "dilate_r_pupil",
    "raise_l_i_eyebrow",
    "raise_r_i_eyebrow",
    "raise_l_m_eyebrow",
    "raise_r_m_eyebrow",
    "raise_l_o_eyebrow",
    "raise_r_o_eyebrow",
    "squeeze_l_eyebrow",
    "squeeze_r_eyebrow",
    "puff_l_cheek",
    "puff_r_cheek",
    "lift_l_cheek",
    "lift_r_cheek",
    "shift_tongue_tip",
    "raise_tongue_tip",
    "thrust_tongue_tip",
    "raise_tongue",
    "tongue_roll",
    "head_pitch",
    "head_yaw",
    "head_roll",
    "lower_t_midlip_o",
    "raise_b_midlip_o",
    "stretch_l_cornerlip",
    "stretch_r_cornerlip",
    "lower_t_lip_lm_o",
    "lower_t_lip_rm_o",
    "raise_b_lip_lm_o",
    "raise_b_lip_rm_o",
    "raise_l_cornerlip_o",
    "raise_r_cornerlip_o",
    "stretch_l_nose",
    "stretch_r_nose",
    "raise_nose",
    "bend_nose",
    "raise_l_ear",
    "raise_r_ear",
    "pull_l_ear",
    "pull_r_ear",
];

/// The default of every low-level FAP field: BIFS writes `+I` ("not set"); the largest
/// `SFInt32` stands for it here.
pub const FAP_NOT_SET: i32 = i32::MAX;

/// Names of the MPEG-4 face nodes this table knows.
pub const MPEG4_FACE_NODES: [&str; 9] = [
    "Face",
    "FDP",
    "FaceDefTables",
    "FaceDefMesh",
    "FaceDefTransform",
    "FIT",
    "FAP",
    "Viseme",
    "Expression",
];

const GROUPING: &str = "eventIn MFNode addChildren eventIn MFNode removeChildren \
    exposedField MFNode children [] field SFVec3f bboxCenter 0 0 0 field SFVec3f bboxSize -1 -1 -1";

const INTERP: &str = "eventIn SFFloat set_fraction exposedField MFFloat key []";

/// The tables in PROTO-interface syntax. `@GROUPING` and `@INTERP` expand to the shared parts.
const TABLE: &str = r#"
Anchor [ @GROUPING exposedField SFString description "" exposedField MFString parameter []
  exposedField MFString url [] ]
Appearance [ exposedField SFNode material NULL exposedField SFNode texture NULL
  exposedField SFNode textureTransform NULL ]
AudioClip [ exposedField SFString description "" exposedField SFBool loop FALSE
  exposedField SFFloat pitch 1.0 exposedField SFTime startTime 0 exposedField SFTime stopTime 0
  exposedField MFString url [] eventOut SFTime duration_changed eventOut SFBool isActive ]
Background [ eventIn SFBool set_bind exposedField MFFloat groundAngle []
  exposedField MFColor groundColor [] exposedField MFString backUrl []
  exposedField MFString bottomUrl [] exposedField MFString frontUrl [] exposedField MFString leftUrl []
  exposedField MFString rightUrl [] exposedField MFString topUrl [] exposedField MFFloat skyAngle []
  exposedField MFColor skyColor [ 0 0 0 ] eventOut SFBool isBound ]
Billboard [ @GROUPING exposedField SFVec3f axisOfRotation 0 1 0 ]
Box [ field SFVec3f size 2 2 2 ]
Collision [ @GROUPING exposedField SFBool collide TRUE field SFNode proxy NULL
  eventOut SFTime collideTime ]
Color [ exposedField MFColor color [] ]
ColorInterpolator [ @INTERP exposedField MFColor keyValue [] eventOut SFColor value_changed ]
Cone [ field SFFloat bottomRadius 1 field SFFloat height 2 field SFBool side TRUE
  field SFBool bottom TRUE ]
Coordinate [ exposedField MFVec3f point [] ]
CoordinateInterpolator [ @INTERP exposedField MFVec3f keyValue [] eventOut MFVec3f value_changed ]
Cylinder [ field SFBool bottom TRUE field SFFloat height 2 field SFFloat radius 1
  field SFBool side TRUE field SFBool top TRUE ]
CylinderSensor [ exposedField SFBool autoOffset TRUE exposedField SFFloat diskAngle 0.262
  exposedField SFBool enabled TRUE exposedField SFFloat maxAngle -1 exposedField SFFloat minAngle 0
  exposedField SFFloat offset 0 eventOut SFBool isActive eventOut SFRotation rotation_changed
  eventOut SFVec3f trackPoint_changed ]
DirectionalLight [ exposedField SFFloat ambientIntensity 0 exposedField SFColor color 1 1 1
  exposedField SFVec3f direction 0 0 -1 exposedField SFFloat intensity 1 exposedField SFBool on TRUE ]
ElevationGrid [ eventIn MFFloat set_height exposedField SFNode color NULL
  exposedField SFNode normal NULL exposedField SFNode texCoord NULL field MFFloat height []
  field SFBool ccw TRUE field SFBool colorPerVertex TRUE field SFFloat creaseAngle 0
  field SFBool normalPerVertex TRUE field SFBool solid TRUE field SFInt32 xDimension 0
  field SFFloat xSpacing 1.0 field SFInt32 zDimension 0 field SFFloat zSpacing 1.0 ]
Extrusion [ eventIn MFVec2f set_crossSection eventIn MFRotation set_orientation
  eventIn MFVec2f set_scale eventIn MFVec3f set_spine field SFBool beginCap TRUE
  field SFBool ccw TRUE field SFBool convex TRUE field SFFloat creaseAngle 0
  field MFVec2f crossSection [ 1 1, 1 -1, -1 -1, -1 1, 1 1 ] field SFBool endCap TRUE
  field MFRotation orientation [ 0 0 1 0 ] field MFVec2f scale [ 1 1 ] field SFBool solid TRUE
  field MFVec3f spine [ 0 0 0, 0 1 0 ] ]
Fog [ exposedField SFColor color 1 1 1 exposedField SFString fogType "LINEAR"
  exposedField SFFloat visibilityRange 0 eventIn SFBool set_bind eventOut SFBool isBound ]
FontStyle [ field MFString family [ "SERIF" ] field SFBool horizontal TRUE
  field MFString justify [ "BEGIN" ] field SFString language "" field SFBool leftToRight TRUE
  field SFFloat size 1.0 field SFFloat spacing 1.0 field SFString style "PLAIN"
  field SFBool topToBottom TRUE ]
Group [ @GROUPING ]
ImageTexture [ exposedField MFString url [] field SFBool repeatS TRUE field SFBool repeatT TRUE ]
IndexedFaceSet [ eventIn MFInt32 set_colorIndex eventIn MFInt32 set_coordIndex
  eventIn MFInt32 set_normalIndex eventIn MFInt32 set_texCoordIndex
  exposedField SFNode color NULL exposedField SFNode coord NULL exposedField SFNode normal NULL
  exposedField SFNode texCoord NULL field SFBool ccw TRUE field MFInt32 colorIndex []
  field SFBool colorPerVertex TRUE field SFBool convex TRUE field MFInt32 coordIndex []
  field SFFloat creaseAngle 0 field MFInt32 normalIndex [] field SFBool normalPerVertex TRUE
  field SFBool solid TRUE field MFInt32 texCoordIndex [] ]
IndexedLineSet [ eventIn MFInt32 set_colorIndex eventIn MFInt32 set_coordIndex
  exposedField SFNode color NULL exposedField SFNode coord NULL field MFInt32 colorIndex []
  field SFBool colorPerVertex TRUE field MFInt32 coordIndex [] ]
Inline [ exposedField MFString url [] field SFVec3f bboxCenter 0 0 0
  field SFVec3f bboxSize -1 -1 -1 ]
LOD [ exposedField MFNode level [] field SFVec3f center 0 0 0 field MFFloat range [] ]
Material [ exposedField SFFloat ambientIntensity 0.2 exposedField SFColor diffuseColor 0.8 0.8 0.8
  exposedField SFColor emissiveColor 0 0 0 exposedField SFFloat shininess 0.2
  exposedField SFColor specularColor 0 0 0 exposedField SFFloat transparency 0 ]
MovieTexture [ exposedField SFBool loop FALSE exposedField SFFloat speed 1.0
  exposedField SFTime startTime 0 exposedField SFTime stopTime 0 exposedField MFString url []
  field SFBool repeatS TRUE field SFBool repeatT TRUE eventOut SFTime duration_changed
  eventOut SFBool isActive ]
NavigationInfo [ eventIn SFBool set_bind exposedField MFFloat avatarSize [ 0.25, 1.6, 0.75 ]
  exposedField SFBool headlight TRUE exposedField SFFloat speed 1.0
  exposedField MFString type [ "WALK", "ANY" ] exposedField SFFloat visibilityLimit 0.0
  eventOut SFBool isBound ]
Normal [ exposedField MFVec3f vector [] ]
NormalInterpolator [ @INTERP exposedField MFVec3f keyValue [] eventOut MFVec3f value_changed ]
OrientationInterpolator [ @INTERP exposedField MFRotation keyValue []
  eventOut SFRotation value_changed ]
PixelTexture [ exposedField SFImage image 0 0 0 field SFBool repeatS TRUE field SFBool repeatT TRUE ]
PlaneSensor [ exposedField SFBool autoOffset TRUE exposedField SFBool enabled TRUE
  exposedField SFVec2f maxPosition -1 -1 exposedField SFVec2f minPosition 0 0
  exposedField SFVec3f offset 0 0 0 eventOut SFBool isActive eventOut SFVec3f trackPoint_changed
  eventOut SFVec3f translation_changed ]
PointLight [ exposedField SFFloat ambientIntensity 0 exposedField SFVec3f attenuation 1 0 0
  exposedField SFColor color 1 1 1 exposedField SFFloat intensity 1
  exposedField SFVec3f location 0 0 0 exposedField SFBool on TRUE exposedField SFFloat radius 100 ]
PointSet [ exposedField SFNode color NULL exposedField SFNode coord NULL ]
PositionInterpolator [ @INTERP exposedField MFVec3f keyValue [] eventOut SFVec3f value_changed ]
ProximitySensor [ exposedField SFVec3f center 0 0 0 exposedField SFVec3f size 0 0 0
  exposedField SFBool enabled TRUE eventOut SFBool isActive eventOut SFVec3f position_changed
  eventOut SFRotation orientation_changed eventOut SFTime enterTime eventOut SFTime exitTime ]
ScalarInterpolator [ @INTERP exposedField MFFloat keyValue [] eventOut SFFloat value_changed ]
Script [ exposedField MFString url [] field SFBool directOutput FALSE
  field SFBool mustEvaluate FALSE ]
Shape [ exposedField SFNode appearance NULL exposedField SFNode geometry NULL ]
Sound [ exposedField SFVec3f direction 0 0 1 exposedField SFFloat intensity 1
  exposedField SFVec3f location 0 0 0 exposedField SFFloat maxBack 10
  exposedField SFFloat maxFront 10 exposedField SFFloat minBack 1 exposedField SFFloat minFront 1
  exposedField SFFloat priority 0 exposedField SFNode source NULL field SFBool spatialize TRUE ]
Sphere [ field SFFloat radius 1 ]
SphereSensor [ exposedField SFBool autoOffset TRUE exposedField SFBool enabled TRUE
  exposedField SFRotation offset 0 1 0 0 eventOut SFBool isActive
  eventOut SFRotation rotation_changed eventOut SFVec3f trackPoint_changed ]
SpotLight [ exposedField SFFloat ambientIntensity 0 exposedField SFVec3f attenuation 1 0 0
  exposedField SFFloat beamWidth 1.570796 exposedField SFColor color 1 1 1
  exposedField SFFloat cutOffAngle 0.785398 exposedField SFVec3f direction 0 0 -1
  exposedField SFFloat intensity 1 exposedField SFVec3f location 0 0 0
  exposedField SFBool on TRUE exposedField SFFloat radius 100 ]
Switch [ exposedField MFNode choice [] exposedField SFInt32 whichChoice -1 ]
Text [ exposedField MFString string [] exposedField SFNode fontStyle NULL
  exposedField MFFloat length [] exposedField SFFloat maxExtent 0.0 ]
TextureCoordinate [ exposedField MFVec2f point [] ]
TextureTransform [ exposedField SFVec2f center 0 0 exposedField SFFloat rotation 0
  exposedField SFVec2f scale 1 1 exposedField SFVec2f translation 0 0 ]
TimeSensor [ exposedField SFTime cycleInterval 1 exposedField SFBool enabled TRUE
  exposedField SFBool loop FALSE exposedField SFTime startTime 0 exposedField SFTime stopTime 0
  eventOut SFTime cycleTime eventOut SFFloat fraction_changed eventOut SFBool isActive
  eventOut SFTime time ]
TouchSensor [ exposedField SFBool enabled TRUE eventOut SFVec3f hitNormal_changed
  eventOut SFVec3f hitPoint_changed eventOut SFVec2f hitTexCoord_changed eventOut SFBool isActive
  eventOut SFBool isOver eventOut SFTime touchTime ]
Transform [ @GROUPING exposedField SFVec3f center 0 0 0 exposedField SFRotation rotation 0 0 1 0
  exposedField SFVec3f scale 1 1 1 exposedField SFRotation scaleOrientation 0 0 1 0
  exposedField SFVec3f translation 0 0 0 ]
Viewpoint [ eventIn SFBool set_bind exposedField SFFloat fieldOfView 0.785398
  exposedField SFBool jump TRUE exposedField SFRotation orientation 0 0 1 0
  exposedField SFVec3f position 0 0 10 field SFString description "" eventOut SFTime bindTime
  eventOut SFBool isBound ]
VisibilitySensor [ exposedField SFVec3f center 0 0 0 exposedField SFBool enabled TRUE
  exposedField SFVec3f size 0 0 0 eventOut SFTime enterTime eventOut SFTime exitTime
  eventOut SFBool isActive ]
WorldInfo [ field MFString info [] field SFString title "" ]

Face [ exposedField SFNode fap NULL exposedField SFNode fdp NULL exposedField SFNode fit NULL
  exposedField SFNode ttsSource NULL exposedField MFNode renderedFace [] ]
FDP [ exposedField SFNode featurePointsCoord NULL exposedField SFNode textureCoord NULL
  exposedField MFNode faceDefTables [] exposedField MFNode faceSceneGraph []
  field SFBool useOrthoTexture FALSE ]
FaceDefTables [ field SFInt32 fapID 1 field SFInt32 highLevelSelect 1
  exposedField MFNode faceDefMesh [] exposedField MFNode faceDefTransform [] ]
FaceDefMesh [ field SFNode faceSceneGraphNode NULL field MFInt32 intervalBorders []
  field MFInt32 coordIndex [] field MFVec3f displacements [] ]
FaceDefTransform [ field SFNode faceSceneGraphNode NULL field SFInt32 fieldId 1
  field SFRotation rotationDef 0 0 1 0 field SFVec3f scaleDef 1 1 1
  field SFVec3f translationDef 0 0 0 ]
FIT [ exposedField MFInt32 FAPs [] exposedField MFInt32 Graph [] exposedField MFInt32 numeratorExp []
  exposedField MFInt32 denominatorExp [] exposedField MFInt32 numeratorImpulse []
  exposedField MFInt32 numeratorTerms [] exposedField MFInt32 denominatorTerms []
  exposedField MFFloat numeratorCoefs [] exposedField MFFloat denominatorCoefs [] ]
Viseme [ exposedField SFInt32 viseme_select1 0 exposedField SFInt32 viseme_select2 0
  exposedField SFInt32 viseme_blend 0 exposedField SFBool viseme_def FALSE ]
Expression [ exposedField SFInt32 expression_select1 0 exposedField SFInt32 expression_intensity1 0
  exposedField SFInt32 expression_select2 0 exposedField SFInt32 expression_intensity2 0
  exposedField SFBool init_face FALSE exposedField SFBool expression_def FALSE ]
FAP [ exposedField SFNode viseme NULL exposedField SFNode expression NULL ]
"#;

fn table() -> &'static [NodeSpec] {
    static SPECS: OnceLock<Vec<NodeSpec>> = OnceLock::new();
    SPECS.get_or_init(|| {
        let text = TABLE
            .replace("@GROUPING", GROUPING)
            .replace("@INTERP", INTERP);
        let mut specs = super::parser::parse_interface_table(&text);
        if let Some(fap) = specs.iter_mut().find(|s| s.name == "FAP") {
            fap.fields
                .extend(FAP_FIELD_NAMES.iter().map(|name| FieldDecl {
                    access: Access::ExposedField,
                    ty: FieldType::SFInt32,
                    name: (*name).to_string(),
                    name_span: Default::default(),
                    default: Some(super::ast::FieldValue::SFInt32(FAP_NOT_SET)),
                }));
        }
        specs.sort_by(|a, b| a.name.cmp(&b.name));
        specs
    })
}

/// The field table of a built-in node type (VRML97 or MPEG-4 face node).
pub fn builtin(type_name: &str) -> Option<&'static NodeSpec> {
    let t = table();
    t.binary_search_by(|s| s.name.as_str().cmp(type_name))
        .ok()
        .map(|i| &t[i])
}

/// The names of all built-in node types, sorted.
pub fn builtin_names() -> impl Iterator<Item = &'static str> {
    table().iter().map(|s| s.name.as_str())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vrml::ast::FieldValue;

    #[test]
    fn table_has_all_vrml97_nodes_and_face_nodes() {
        // 54 VRML97 nodes + 9 MPEG-4 face nodes.
        assert_eq!(builtin_names().count(), 63);
        for n in MPEG4_FACE_NODES {
            assert!(builtin(n).is_some(), "{n}");
        }
    }

    #[test]
    fn defaults_are_typed() {
        let t = builtin("Transform").unwrap();
        assert_eq!(
            t.decl("rotation").unwrap().default,
            Some(FieldValue::SFRotation([0.0, 0.0, 1.0, 0.0]))
        );
        assert_eq!(t.decl("addChildren").unwrap().access, Access::EventIn);
        let e = builtin("Extrusion").unwrap();
        assert_eq!(
            e.decl("crossSection")
                .unwrap()
                .default
                .as_ref()
                .unwrap()
                .as_vec2s()
                .unwrap()
                .len(),
            5
        );
        let fdt = builtin("FaceDefTransform").unwrap();
        assert_eq!(
            fdt.decl("fieldId").unwrap().default,
            Some(FieldValue::SFInt32(1))
        );
        let fap = builtin("FAP").unwrap();
        assert_eq!(fap.fields.len(), 68);
        assert_eq!(fap.fields[2].name, "open_jaw");
        assert!(fap.decl("stretch_l_cornerlip").is_some());
    }
}
