//! What every writer takes: the scene, its tables and the facts the output repeats.

use fdt_scene::{NodeId, Scene};
use fdt_table::FaceDefTables;

/// A Transform that the output inserts around some nodes so a FaceDefTransform has a pivot.
///
/// Modelers add one where the input has no suitable Transform (an eyeball mesh placed directly
/// in a Group, the head without a neck pivot): the writers wrap the nodes `wraps` in
/// `DEF name Transform { center … children [ … ] }` at the place of the first of them.
#[derive(Debug, Clone, PartialEq)]
pub struct AddedPivot {
    /// DEF name of the new Transform; FaceDefTransform targets refer to it by this name.
    pub name: String,
    /// The Transform's `center`, in the coordinates of the wrapped nodes' parent (world
    /// coordinates when they are roots).
    pub center: [f64; 3],
    /// The nodes wrapped, all children of the same parent (or all roots), in the order they are
    /// to appear inside the new Transform.
    pub wraps: Vec<NodeId>,
}

/// A compiled model as the writers see it.
///
/// ```
/// use fdt_formats::OutputModel;
/// let scene = fdt_scene::Scene::default();
/// let tables = fdt_table::FaceDefTables::default();
/// let mut model = OutputModel::new("head", &scene, &tables);
/// model.feature_points.push(("2.10".into(), [0.0, -1.0, 0.5]));
/// model.feature_points.push(("2.1".into(), [0.0, -2.0, 0.5]));
/// let ordered: Vec<&str> = model.feature_points_in_label_order().iter().map(|(l, _)| *l).collect();
/// assert_eq!(ordered, ["2.1", "2.10"]);
/// ```
#[derive(Debug, Clone)]
pub struct OutputModel<'a> {
    /// The model's name (from `semantics.toml`).
    pub name: String,
    /// The scene as read, in its local coordinates.
    pub scene: &'a Scene,
    /// The compiled tables; mesh targets are mesh labels ([`Scene::mesh_label`]), transform
    /// targets are Transform node names or [`AddedPivot::name`]s.
    pub tables: &'a FaceDefTables,
    /// Feature points: label (`"2.1"`) and world position, in any order.
    pub feature_points: Vec<(String, [f64; 3])>,
    /// Transforms the modelers ask the output to insert.
    pub pivots: Vec<AddedPivot>,
}

impl<'a> OutputModel<'a> {
    /// A model with no feature points and no added pivots.
    pub fn new(name: impl Into<String>, scene: &'a Scene, tables: &'a FaceDefTables) -> Self {
        OutputModel {
            name: name.into(),
            scene,
            tables,
            feature_points: Vec::new(),
            pivots: Vec::new(),
        }
    }

    /// The feature points sorted by label: group, then index, numerically (`3.14` before `4.1`,
    /// `2.2` before `2.10`); labels that are not `G.I` numbers come last, by text.
    pub fn feature_points_in_label_order(&self) -> Vec<(&str, [f64; 3])> {
        let mut v: Vec<(&str, [f64; 3])> = self
            .feature_points
            .iter()
            .map(|(l, p)| (l.as_str(), *p))
            .collect();
        v.sort_by_key(|a| label_key(a.0));
        v
    }
}

/// Sort key of a feature point label.
pub(crate) fn label_key(label: &str) -> (u8, u32, u32, String) {
    let parsed = label
        .split_once('.')
        .and_then(|(g, i)| Some((g.parse::<u32>().ok()?, i.parse::<u32>().ok()?)));
    match parsed {
        Some((g, i)) => (0, g, i, String::new()),
        None => (1, 0, 0, label.to_string()),
    }
}
