//! Collection: measures a compiled model against the bar with [`fdt_model::metrics`] and
//! fills a [`Report`].
//!
//! Every measurement evaluates the tables as a player would (the MPEG-4 decode rule of
//! [`fdt_table::Evaluator`]) and compares with the neutral face. FAPs are measured in parallel
//! and collected in FAP order, so the report does not depend on the thread count.

use crate::gate::{self, Gate};
use crate::model::*;
use fdt_model::metrics;
use fdt_model::region;
use fdt_model::{Compiled, Context, FapProvenance, Why};
use fdt_scene::MeshId;
use fdt_semantics::fap_impl::{FapImpl, MoveKind, Side, WeightFn};
use fdt_semantics::{FaceModel, FpId, FpSource};
use fdt_table::{Evaluator, ExpressionBlend, FapValues, HIGH_LEVEL_FULL, VisemeBlend};
use glam::DVec3;
use rayon::prelude::*;
use std::collections::{BTreeMap, BTreeSet};

/// Vertices named in a check's examples.
const EXAMPLES: usize = 10;

/// Measures `compiled` (the tables of `model`) and judges the result by `gate`.
pub fn collect(model: &FaceModel, compiled: &Compiled, gate: &Gate) -> Report {
    let ctx = Context::new(model);
    let eval = Evaluator::new(&compiled.tables);
    let skin = ctx.role_meshes("skin");
    let skip = metrics::skin_openings(&ctx);
    let neutral = metrics::neutral(&ctx);
    let openings = Openings::new(&ctx, &skin);
    let mirror_map = skin
        .first()
        .and_then(|&m| metrics::mirror_map(&ctx, m, ctx.face_scale() * 1e-4).map(|map| (m, map)));
    let env = Env {
        ctx: &ctx,
        eval: &eval,
        compiled,
        skip: &skip,
        neutral: &neutral,
        openings: &openings,
        mirror: mirror_map.as_ref(),
        limit: gate.thresholds.surface_departure,
    };

    let low: Vec<&fdt_model::FapCoverage> = compiled
        .coverage
        .iter()
        .filter(|c| (3..=68).contains(&c.fap))
        .collect();
    let measured: Vec<(FapReport, BTreeSet<(MeshId, u32)>)> =
        low.par_iter().map(|c| measure_fap(&env, c)).collect();

    let high_level: Vec<HighLevelReport> = compiled
        .coverage
        .iter()
        .filter(|c| c.fap <= 2)
        .collect::<Vec<_>>()
        .par_iter()
        .map(|c| measure_high_level(&env, c))
        .collect();

    let mut overlaps = Vec::new();
    for (i, (a, ma)) in measured.iter().enumerate() {
        for (b, mb) in &measured[i + 1..] {
            let shared = ma.intersection(mb).count();
            if shared > 0 {
                overlaps.push(Overlap {
                    a: a.fap,
                    b: b.fap,
                    shared,
                });
            }
        }
    }

    let moved_skin: BTreeSet<(MeshId, u32)> = measured
        .iter()
        .flat_map(|(_, m)| m.iter().copied())
        .filter(|(m, _)| skin.contains(m))
        .collect();
    let skin_vertices: usize = skin
        .iter()
        .filter_map(|&m| ctx.mesh(m))
        .map(|g| g.world.len())
        .sum();

    let mut report = Report {
        schema: SCHEMA.to_string(),
        model: ModelInfo {
            name: model.name.clone(),
            frame: Frame {
                origin: model.frame.origin.to_array(),
                x: model.frame.x.to_array(),
                y: model.frame.y.to_array(),
                z: model.frame.z.to_array(),
            },
            fapu: fapu_values(model),
            objects: objects(model),
            feature_points: feature_points(model),
            unmoved: Unmoved {
                skin_vertices,
                count: skin_vertices.saturating_sub(moved_skin.len()),
            },
        },
        thresholds: gate.thresholds,
        faps: measured.into_iter().map(|(r, _)| r).collect(),
        high_level,
        overlaps,
        streams: Vec::new(),
        findings: Vec::new(),
        summary: Summary {
            implemented: 0,
            low_level: 0,
            high_level_implemented: 0,
            high_level: 0,
            errors: 0,
            warnings: 0,
            notes: 0,
        },
    };
    regrade(&mut report, gate);
    report
}

/// Judges a report's measurements again by `gate` (new thresholds or levels), replacing its
/// findings and summary.
pub fn regrade(report: &mut Report, gate: &Gate) {
    report.thresholds = gate.thresholds;
    report.findings = gate::findings(report, gate);
    let count = |s: Severity| report.findings.iter().filter(|f| f.severity == s).count();
    report.summary = Summary {
        implemented: report.faps.iter().filter(|f| f.implemented).count(),
        low_level: report.faps.len(),
        high_level_implemented: report.high_level.iter().filter(|h| h.implemented).count(),
        high_level: report.high_level.len(),
        errors: count(Severity::Error),
        warnings: count(Severity::Warning),
        notes: count(Severity::Note),
    };
}

/// What every FAP's measurement shares.
struct Env<'a> {
    ctx: &'a Context<'a>,
    eval: &'a Evaluator,
    compiled: &'a Compiled,
    skip: &'a BTreeSet<(MeshId, u32)>,
    neutral: &'a [Vec<DVec3>],
    openings: &'a Openings,
    mirror: Option<&'a (MeshId, Vec<u32>)>,
    /// The surface-departure threshold, which [`Departed`] counts against.
    limit: f64,
}

fn fapu_values(model: &FaceModel) -> Vec<FapuValue> {
    let f = &model.fapu;
    let mut v: Vec<FapuValue> = [
        ("IRISD0", f.irisd),
        ("ES0", f.es),
        ("ENS0", f.ens),
        ("MNS0", f.mns),
        ("MW0", f.mw),
    ]
    .into_iter()
    .map(|(name, unit)| FapuValue {
        name: name.to_string(),
        distance: unit * 1024.0,
        unit,
    })
    .collect();
    v.push(FapuValue {
        name: "AU".to_string(),
        distance: f.au,
        unit: f.au,
    });
    v
}

fn objects(model: &FaceModel) -> Vec<ObjectInfo> {
    model
        .roles
        .iter()
        .map(|(role, o)| ObjectInfo {
            role: role.key().to_string(),
            name: o.name.clone(),
            meshes: o
                .meshes
                .iter()
                .map(|&m| model.scene.mesh_label(m))
                .collect(),
            vertices: o
                .meshes
                .iter()
                .map(|&m| model.scene.mesh(m).positions.len())
                .sum(),
        })
        .collect()
}

fn feature_points(model: &FaceModel) -> FeaturePoints {
    let std = fdt_semantics::standard::standard();
    let found = model
        .feature_points
        .values()
        .map(|fp| {
            let (source, mesh, vertex) = match &fp.source {
                FpSource::Vertex { mesh, vertex } => {
                    ("vertex", Some(model.scene.mesh_label(*mesh)), Some(*vertex))
                }
                FpSource::Centroid { mesh, .. } => {
                    ("centroid", Some(model.scene.mesh_label(*mesh)), None)
                }
                FpSource::Point => ("point", None, None),
            };
            FpPlacement {
                fp: fp.id.to_string(),
                source: source.to_string(),
                mesh,
                vertex,
                position: fp.position.to_array(),
            }
        })
        .collect();
    let absent = model
        .absent_feature_points
        .iter()
        .map(|(id, reason)| AbsentFp {
            fp: id.to_string(),
            reason: reason.clone(),
        })
        .collect();
    let missing = std
        .feature_points
        .keys()
        .filter(|id| {
            !model.feature_points.contains_key(id) && !model.absent_feature_points.contains_key(id)
        })
        .map(|id| id.to_string())
        .collect();
    FeaturePoints {
        found,
        absent,
        missing,
    }
}

/// The weight function in words, with its parameters.
pub fn describe_weight(w: &WeightFn) -> String {
    let att = |a: &fdt_semantics::fap_impl::Attenuation| {
        if a.left == 1.0 && a.right == 1.0 && a.up == 1.0 && a.down == 1.0 {
            String::new()
        } else {
            format!(
                ", a = left {} right {} up {} down {}",
                a.left, a.right, a.up, a.down
            )
        }
    };
    match w {
        WeightFn::Quadratic { a } => format!("quadratic{}", att(a)),
        WeightFn::Exponential { k, a } => format!("exponential k = {k}{}", att(a)),
        WeightFn::Eyebrow { a, half_thickness } => {
            format!("eyebrow, half thickness {half_thickness} ENS{}", att(a))
        }
        WeightFn::Radial { radius } => format!("radial, radius {radius} FAPU"),
        WeightFn::Constant => "constant".to_string(),
    }
}

fn vertex_check(ctx: &Context, set: &BTreeSet<(MeshId, u32)>) -> VertexCheck {
    VertexCheck {
        count: set.len(),
        examples: set
            .iter()
            .take(EXAMPLES)
            .map(|(m, v)| {
                let name = ctx.mesh(*m).map_or("?", |g| g.target.as_str());
                format!("{name}:{v}")
            })
            .collect(),
    }
}

/// The vertices of `departed` over `limit`, counted, and the worst ten named (ties in vertex
/// order).
fn departed_vertices(
    ctx: &Context,
    departed: &BTreeMap<(MeshId, u32), f64>,
    limit: f64,
    prov: Option<&FapProvenance>,
) -> Departed {
    let mut over: Vec<(&(MeshId, u32), &f64)> =
        departed.iter().filter(|(_, d)| **d > limit).collect();
    over.sort_by(|a, b| b.1.total_cmp(a.1).then(a.0.cmp(b.0)));
    Departed {
        limit,
        over: over.len(),
        worst: over
            .iter()
            .take(EXAMPLES)
            .map(|((m, v), d)| {
                let g = ctx.mesh(*m);
                let target = g.map_or("?", |g| g.target.as_str());
                let why = prov.and_then(|p| p.why(target, *v));
                DepartedVertex {
                    vertex: format!("{target}:{v}"),
                    departure: **d,
                    on_border: g.is_some_and(|g| metrics::on_open_border(g, *v)),
                    off_skin: match why {
                        Some(Why::Weighted { off_skin, .. }) => *off_skin,
                        _ => None,
                    },
                    feature_point: matches!(why, Some(Why::FeaturePoint { .. })),
                }
            })
            .collect(),
    }
}

/// The range ends that are not 0.
fn ends(range: [i32; 2]) -> Vec<f64> {
    range
        .into_iter()
        .filter(|&e| e != 0)
        .map(f64::from)
        .collect()
}

fn peak(before: &[Vec<DVec3>], after: &[Vec<DVec3>]) -> f64 {
    before
        .iter()
        .zip(after)
        .flat_map(|(b, a)| b.iter().zip(a).map(|(p, q)| p.distance(*q)))
        .fold(0.0, f64::max)
}

fn measure_fap(env: &Env, cov: &fdt_model::FapCoverage) -> (FapReport, BTreeSet<(MeshId, u32)>) {
    let ctx = env.ctx;
    let n = cov.fap;
    let std = fdt_semantics::standard::standard();
    let entry = ctx.model.fap_table.get(n);
    let table = env
        .compiled
        .tables
        .tables
        .iter()
        .find(|t| t.fap_id == n && t.high_level_select == 1);
    let prov = env
        .compiled
        .provenance
        .faps
        .iter()
        .find(|p| p.fap == n && p.high_level_select == 1);
    let mut r = FapReport {
        fap: n,
        name: std.fap(n).map_or_else(String::new, |d| d.name.clone()),
        implemented: cov.implemented && table.is_some(),
        reason: cov.reason.clone(),
        kind: cov.kind.map(|k| k.name().to_string()),
        fp: entry.and_then(|e| e.fp).map(|f| f.to_string()),
        fapu: entry.map(|e| fdt_semantics::standard::fapu_name(e.fapu).to_string()),
        range: entry.map(|e| e.range),
        objects: table.map_or_else(Vec::new, |t| {
            t.meshes
                .iter()
                .map(|m| m.target.clone())
                .chain(t.transforms.iter().map(|t| t.target.clone()))
                .collect()
        }),
        region: prov.map_or_else(String::new, |p| p.region.clone()),
        weight: entry.map(|e| describe_weight(&e.weight)),
        region_vertices: table.map_or(0, |t| t.meshes.iter().map(|m| m.indices.len()).sum()),
        intervals: table.map_or(0, |t| {
            t.meshes
                .iter()
                .map(|m| m.borders.len().saturating_sub(1))
                .max()
                .unwrap_or(0)
        }),
        peak_displacement: 0.0,
        checks: Checks::default(),
    };
    let Some(entry) = entry.filter(|_| r.implemented) else {
        return (r, BTreeSet::new());
    };
    if entry.kind == MoveKind::Transform {
        r.peak_displacement = transform_peak(env, n, entry);
        return (r, BTreeSet::new());
    }
    let amplitudes = metrics::test_amplitudes(entry.range);
    let moved = metrics::moved(ctx, env.eval, n, &amplitudes);
    let unit = ctx.unit(entry);

    let mut flips = Flips {
        low: 0,
        high: 0,
        least_orientation: None,
    };
    // Per vertex, its worst departure over the range ends.
    let mut departed: BTreeMap<(MeshId, u32), f64> = BTreeMap::new();
    for f in ends(entry.range) {
        let after = metrics::deform(ctx, env.eval, &metrics::single(n, f));
        r.peak_displacement = r.peak_displacement.max(peak(env.neutral, &after));
        let k = metrics::normal_flips(ctx, env.neutral, &after, env.skip).len();
        if let Some(o) = metrics::least_orientation(ctx, env.neutral, &after, env.skip) {
            flips.least_orientation = Some(flips.least_orientation.map_or(o, |l| l.min(o)));
        }
        if f < 0.0 {
            flips.low = k;
        } else {
            flips.high = k;
        }
        if entry.kind == MoveKind::Slide {
            for (m, v, d) in metrics::surface_departures(ctx, &after, f * unit) {
                let worst = departed.entry((m, v)).or_insert(d);
                *worst = worst.max(d);
            }
        }
    }
    r.checks.flips = Some(flips);
    if entry.kind == MoveKind::Slide {
        r.checks.surface_departure = Some(departed.values().copied().fold(0.0, f64::max));
        r.checks.departed = Some(departed_vertices(ctx, &departed, env.limit, prov));
    }
    // A rotated FP moves along an arc: only its driven coordinate is judged, not the chord's
    // movement across the axis; only a sliding FP must stay on the surface.
    r.checks.reach = prov.and_then(|p| p.reach);
    let measured = r.checks.reach.unwrap_or(entry.range);
    r.checks.fp_accuracy =
        metrics::fp_accuracy_over(ctx, env.eval, n, entry, measured).map(|a| FpAccuracy {
            driven_error: a.driven_error,
            off_axis: if entry.kind == MoveKind::Rotate {
                0.0
            } else {
                a.off_axis
            },
            off_surface: if entry.kind == MoveKind::Slide {
                a.off_surface
            } else {
                0.0
            },
        });
    r.checks.locality = locality(ctx, n, entry, &moved);
    r.checks.leakage = env.openings.leakage(ctx, entry, &moved);
    r.checks.mirror = mirror(env, n, entry);
    (r, moved)
}

/// The largest vertex displacement of an object-transform FAP at its range ends: the scene
/// with the compiler's pivots, posed as a player would.
fn transform_peak(env: &Env, n: u8, entry: &FapImpl) -> f64 {
    let mut scene = env.ctx.model.scene.clone();
    if fdt_model::pivot::insert_pivots(&mut scene, &env.compiled.added_pivots).is_err() {
        return 0.0;
    }
    let before = fdt_render::pose::world_positions(&scene);
    ends(entry.range)
        .into_iter()
        .map(|f| {
            let posed = fdt_render::pose::posed_scene(&scene, env.eval, &metrics::single(n, f));
            peak(&before, &fdt_render::pose::world_positions(&posed))
        })
        .fold(0.0, f64::max)
}

/// Moved vertices outside the FAP's region: on the region's own objects, those the region does
/// not contain, other than the inner vertices of a sheet that closes an opening (they follow
/// the contours around them, `fdt_model::opening`); on any other mesh, all of them unless the
/// entry moves that object rigidly or by its lower part.
fn locality(
    ctx: &Context,
    n: u8,
    entry: &FapImpl,
    moved: &BTreeSet<(MeshId, u32)>,
) -> Option<VertexCheck> {
    let own = region::object_meshes(ctx, entry).ok()?;
    let reg = if entry.region.is_some() {
        Some(region::build(ctx, n, entry).ok()?)
    } else {
        None
    };
    let mut allowed: BTreeSet<MeshId> = BTreeSet::new();
    let extra_roles = entry
        .rotate
        .iter()
        .flat_map(|r| r.rigid.iter().chain(&r.lower_part))
        .chain(
            entry
                .translate
                .iter()
                .flat_map(|t| t.rigid.iter().chain(&t.lower_part)),
        );
    for role in extra_roles {
        allowed.extend(ctx.role_meshes(role));
    }
    let outside: BTreeSet<(MeshId, u32)> = moved
        .iter()
        .copied()
        .filter(|&(m, v)| {
            if own.contains(&m) {
                reg.as_ref().is_some_and(|r| !r.contains(m, v)) && !ctx.openings_of(m).follows(v)
            } else {
                !allowed.contains(&m)
            }
        })
        .collect();
    Some(vertex_check(ctx, &outside))
}

fn mirror(env: &Env, n: u8, entry: &FapImpl) -> Option<Mirror> {
    let partner = mirror_partner(n)?;
    let (mesh, map) = match env.mirror {
        Some((m, map)) => (*m, map),
        None => {
            return Some(Mirror {
                partner,
                error: None,
            });
        }
    };
    let implemented = env
        .compiled
        .tables
        .tables
        .iter()
        .any(|t| t.fap_id == partner && t.high_level_select == 1);
    if !implemented {
        return None;
    }
    let (l, r) = if n < partner {
        (n, partner)
    } else {
        (partner, n)
    };
    let unit = env.ctx.unit(entry);
    let err = ends(entry.range)
        .into_iter()
        .map(|f| metrics::mirror_error(env.ctx, env.eval, mesh, map, (l, r), f, f * unit))
        .fold(0.0, f64::max);
    Some(Mirror {
        partner,
        error: Some(err),
    })
}

/// The FAP of the other side: the standard's name with `l`/`r` (`lm`/`rm`) swapped.
///
/// ```
/// assert_eq!(fdt_report::collect::mirror_partner(6), Some(7));
/// assert_eq!(fdt_report::collect::mirror_partner(9), Some(8));
/// assert_eq!(fdt_report::collect::mirror_partner(3), None);
/// ```
pub fn mirror_partner(n: u8) -> Option<u8> {
    let std = fdt_semantics::standard::standard();
    let name = &std.fap(n)?.name;
    fn swap(t: &str) -> &str {
        match t {
            "l" => "r",
            "r" => "l",
            "lm" => "rm",
            "rm" => "lm",
            other => other,
        }
    }
    let other: Vec<&str> = name.split('_').map(swap).collect();
    let other = other.join("_");
    if &other == name {
        return None;
    }
    std.fap_by_name(&other).map(|d| d.number)
}

/// One side of an opening that FAPs on the other side must leave still.
struct OpeningSide {
    /// The opening and the side, in words.
    name: String,
    /// The FPs of the FAPs that act on the other side.
    faps: Vec<FpId>,
    /// The side's contour vertices (corners left out).
    still: BTreeSet<(MeshId, u32)>,
}

/// The contours on either side of the face's openings, and which FAPs must keep to one side.
struct Openings {
    sides: Vec<OpeningSide>,
}

impl Openings {
    fn new(ctx: &Context, skin: &[MeshId]) -> Openings {
        let f = FpId::new;
        let ids = |l: &[(u8, u8)]| l.iter().map(|&(g, i)| f(g, i)).collect::<Vec<_>>();
        let upper_lip = ids(&[(2, 5), (2, 7), (2, 2), (2, 6), (2, 4)]);
        let lower_lip = ids(&[(2, 5), (2, 9), (2, 3), (2, 8), (2, 4)]);
        let l_up = ids(&[(3, 11), (3, 1), (3, 7)]);
        let l_lo = ids(&[(3, 11), (3, 3), (3, 7)]);
        let r_up = ids(&[(3, 12), (3, 2), (3, 8)]);
        let r_lo = ids(&[(3, 12), (3, 4), (3, 8)]);
        // FAPs driven by these FPs act on one side of an opening only.
        let lower_side = ids(&[
            (2, 1),
            (2, 3),
            (2, 8),
            (2, 9),
            (2, 10),
            (2, 11),
            (2, 12),
            (8, 2),
            (8, 7),
            (8, 8),
        ]);
        let upper_side = ids(&[
            (2, 2),
            (2, 6),
            (2, 7),
            (8, 1),
            (8, 5),
            (8, 6),
            (9, 1),
            (9, 2),
            (9, 3),
        ]);
        // The lids only: the brows and cheeks act near the eye corners, where both lids meet.
        let l_upper_side = ids(&[(3, 1)]);
        let l_lower_side = ids(&[(3, 3)]);
        let r_upper_side = ids(&[(3, 2)]);
        let r_lower_side = ids(&[(3, 4)]);
        let mut sides = Vec::new();
        for (name, still, other_chain, far, faps) in [
            (
                "mouth: upper inner lip",
                &upper_lip,
                &lower_lip,
                Side::Above,
                lower_side,
            ),
            (
                "mouth: lower inner lip",
                &lower_lip,
                &upper_lip,
                Side::Below,
                upper_side,
            ),
            (
                "left eye: lower lid",
                &l_lo,
                &l_up,
                Side::Below,
                l_upper_side,
            ),
            (
                "left eye: upper lid",
                &l_up,
                &l_lo,
                Side::Above,
                l_lower_side,
            ),
            (
                "right eye: lower lid",
                &r_lo,
                &r_up,
                Side::Below,
                r_upper_side,
            ),
            (
                "right eye: upper lid",
                &r_up,
                &r_lo,
                Side::Above,
                r_lower_side,
            ),
        ] {
            let mut set = BTreeSet::new();
            for &m in skin {
                let (Some(a), Some(b)) = (
                    region::chain(ctx, m, still),
                    region::chain(ctx, m, other_chain),
                ) else {
                    continue;
                };
                // The far side of the opening from `b`: the contour `a` and the lip or lid
                // beyond it; the corners belong to both sides.
                set.extend(region::across(ctx, &b, &a, far).into_iter().map(|v| (m, v)));
            }
            if !set.is_empty() {
                sides.push(OpeningSide {
                    name: name.to_string(),
                    faps,
                    still: set,
                });
            }
        }
        Openings { sides }
    }

    fn leakage(
        &self,
        ctx: &Context,
        entry: &FapImpl,
        moved: &BTreeSet<(MeshId, u32)>,
    ) -> Option<Leakage> {
        let fp = entry.fp?;
        let mut out: Option<Leakage> = None;
        for side in &self.sides {
            if !side.faps.contains(&fp) {
                continue;
            }
            let leak: BTreeSet<(MeshId, u32)> = moved.intersection(&side.still).copied().collect();
            let this = Leakage {
                opening: side.name.clone(),
                vertices: vertex_check(ctx, &leak),
            };
            // Keep the worst opening (the first on a tie).
            if out
                .as_ref()
                .is_none_or(|o| this.vertices.count > o.vertices.count)
            {
                out = Some(this);
            }
        }
        out
    }
}

/// The FAP values of a viseme (FAP 1) or expression (FAP 2) at full intensity.
pub fn high_level_values(fap: u8, select: u8) -> FapValues {
    let mut f = FapValues::new();
    if fap == 1 {
        f.viseme = Some(VisemeBlend {
            select1: select,
            select2: 0,
            blend: HIGH_LEVEL_FULL,
        });
    } else {
        f.expression = Some(ExpressionBlend {
            select1: select,
            intensity1: HIGH_LEVEL_FULL,
            select2: 0,
            intensity2: 0.0,
        });
    }
    f
}

fn measure_high_level(env: &Env, c: &fdt_model::FapCoverage) -> HighLevelReport {
    let std = fdt_semantics::standard::standard();
    let def = if c.fap == 1 {
        std.viseme(c.high_level_select)
    } else {
        std.expression(c.high_level_select)
    };
    let mut r = HighLevelReport {
        fap: c.fap,
        select: c.high_level_select,
        name: def.map_or_else(String::new, |d| d.name.clone()),
        implemented: c.implemented,
        combines: def.map_or_else(Vec::new, |d| d.faps.clone()),
        moved_vertices: 0,
        peak_displacement: 0.0,
        flips: 0,
    };
    if !c.implemented {
        return r;
    }
    let after = metrics::deform(
        env.ctx,
        env.eval,
        &high_level_values(c.fap, c.high_level_select),
    );
    r.moved_vertices = env
        .neutral
        .iter()
        .zip(&after)
        .flat_map(|(b, a)| b.iter().zip(a).filter(|(p, q)| p != q))
        .count();
    r.peak_displacement = peak(env.neutral, &after);
    r.flips = metrics::normal_flips(env.ctx, env.neutral, &after, env.skip).len();
    r
}
