//! The report as one self-contained HTML page: inline CSS, pictures as `data:` URIs, inline
//! SVG for the feature-point markers, no script and no external reference of any kind, so it
//! opens the same from a CI artifact, an e-mail or a file system.

use crate::gate::{CHECKS, percent};
use crate::model::*;
use crate::pictures::{Pictures, Png, heat};
use base64::Engine as _;
use std::collections::BTreeMap;
use std::fmt::Write;

/// Escapes text for HTML element content and attribute values.
pub fn escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            c => o.push(c),
        }
    }
    o
}

fn img(p: &Png, alt: &str, class: &str) -> String {
    format!(
        r#"<img class="{class}" width="{}" height="{}" alt="{}" src="data:image/png;base64,{}">"#,
        p.width,
        p.height,
        escape(alt),
        base64::engine::general_purpose::STANDARD.encode(&p.bytes)
    )
}

/// A number with about three significant digits.
fn num(x: f64) -> String {
    if !x.is_finite() {
        return "∞".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if a >= 100.0 {
        format!("{x:.0}")
    } else if a >= 1.0 {
        format!("{x:.2}")
    } else if a >= 0.001 {
        format!("{x:.4}")
    } else {
        format!("{x:.2e}")
    }
}

const STYLE: &str = r#"
:root { --bg:#f6f5f2; --card:#fff; --ink:#1f2328; --mute:#6b7280; --line:#e3e1dc;
  --err:#c62828; --warn:#c77800; --ok:#2e7d32; --note:#546e7a; }
* { box-sizing: border-box; }
body { margin:0; background:var(--bg); color:var(--ink);
  font:14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; }
header { background:#22272e; color:#f0f0f0; padding:20px 28px 16px; }
header h1 { margin:0 0 4px; font-size:24px; font-weight:600; }
header .sub { color:#b8c0cc; }
.badges { display:flex; flex-wrap:wrap; gap:10px; margin-top:12px; }
.badge { border-radius:999px; padding:3px 12px; font-weight:600; background:#3a4250; }
.badge.pass { background:var(--ok); } .badge.fail { background:var(--err); }
.badge.e { background:#8e1c1c; } .badge.w { background:#8a5a00; }
nav { position:sticky; top:0; z-index:2; background:#2d333b; padding:6px 28px; }
nav a { color:#dfe6ee; margin-right:18px; text-decoration:none; font-weight:500; }
nav a:hover { text-decoration:underline; }
main { padding:8px 28px 40px; max-width:1500px; }
section { margin-top:26px; }
h2 { font-size:19px; margin:0 0 10px; border-bottom:2px solid var(--line); padding-bottom:4px; }
p.lead { color:var(--mute); margin:0 0 12px; max-width:900px; }
.grid { display:flex; flex-wrap:wrap; gap:10px; }
figure { margin:0; background:var(--card); border:1px solid var(--line); border-radius:8px;
  padding:6px; border-top:4px solid var(--ok); }
figure.e { border-top-color:var(--err); } figure.w { border-top-color:var(--warn); }
figure.na { border-top-color:#b0b0b0; opacity:.75; }
figure .pair { display:flex; gap:2px; }
figure img { display:block; border-radius:4px; background:#fafafa; }
figcaption { font-size:12px; margin-top:4px; max-width:260px; }
figcaption b { font-size:13px; }
figcaption .k { color:var(--mute); }
figcaption .bad { color:var(--err); font-weight:600; }
figure.w figcaption .bad { color:var(--warn); }
figure.na .why { width:200px; height:110px; color:var(--mute); font-size:12px; padding:8px;
  display:flex; align-items:center; }
.legend { display:flex; align-items:center; gap:8px; margin:0 0 12px; color:var(--mute); }
.ramp { width:220px; height:12px; border-radius:6px; border:1px solid var(--line); }
ul.findings { list-style:none; padding:0; margin:0; }
ul.findings li { background:var(--card); border:1px solid var(--line); border-left:5px solid var(--note);
  border-radius:6px; padding:6px 10px; margin-bottom:6px; }
ul.findings li.error { border-left-color:var(--err); }
ul.findings li.warning { border-left-color:var(--warn); }
.sev { font-weight:700; text-transform:uppercase; font-size:11px; margin-right:6px; }
li.error .sev { color:var(--err); } li.warning .sev { color:var(--warn); } li.note .sev { color:var(--note); }
.check { font-family:ui-monospace, "DejaVu Sans Mono", monospace; font-size:12px; color:var(--mute); margin-right:6px; }
details { margin-top:8px; } summary { cursor:pointer; color:var(--mute); }
table { border-collapse:collapse; background:var(--card); font-size:12.5px; }
th, td { border:1px solid var(--line); padding:3px 7px; text-align:right; vertical-align:top; white-space:nowrap; }
td.wrap { white-space:normal; min-width:420px; font-size:11.5px; color:#444; }
th { background:#eceae5; }
td.l, th.l { text-align:left; }
td.bad { background:#fde4e4; color:#8e1c1c; font-weight:600; }
td.warn { background:#fff1d6; color:#7a4a00; font-weight:600; }
td.good { color:var(--ok); }
td.na { color:#aaa; }
tr.ni td { color:#999; }
.scroll { overflow-x:auto; }
.fps { display:flex; flex-wrap:wrap; gap:14px; }
.stage { position:relative; background:var(--card); border:1px solid var(--line); border-radius:8px; }
.stage img { display:block; }
.stage svg { position:absolute; left:0; top:0; }
.stage circle { fill:#e53935; stroke:#fff; stroke-width:1.2; }
.stage circle.hid { fill:none; stroke:#e53935; stroke-dasharray:2 2; }
.stage text { font:10px system-ui, sans-serif; fill:#111; paint-order:stroke; stroke:#fff; stroke-width:2.5px; }
.cols { display:flex; flex-wrap:wrap; gap:24px; }
.cols > div { min-width:280px; }
code { font-family:ui-monospace, "DejaVu Sans Mono", monospace; font-size:12px; }
footer { color:var(--mute); padding:20px 28px; font-size:12px; }
"#;

/// Worst severity of the findings per (fap, select); select 1 for low-level FAPs.
fn worst(report: &Report) -> BTreeMap<(u8, u8), Severity> {
    let mut m: BTreeMap<(u8, u8), Severity> = BTreeMap::new();
    for f in &report.findings {
        if let Some(n) = f.fap {
            let k = (n, f.select.unwrap_or(1));
            let e = m.entry(k).or_insert(Severity::Note);
            *e = (*e).max(f.severity);
        }
    }
    m
}

fn class_of(s: Option<&Severity>) -> &'static str {
    match s {
        Some(Severity::Error) => "e",
        Some(Severity::Warning) => "w",
        _ => "",
    }
}

/// Renders the page.
pub fn render(report: &Report, pics: &Pictures) -> String {
    let mut h = String::with_capacity(1 << 20);
    let worst = worst(report);
    let s = &report.summary;
    let failed = s.errors > 0;
    let title = format!("{}: FAP region coverage and validation", report.model.name);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        escape(&title)
    );
    let _ = write!(
        h,
        "<header><h1>{}</h1><div class=\"sub\">Region coverage and validation report · \
         measured against the bar of the fdt-build design (FP accuracy, locality, fold-overs, \
         surface departure, leakage across openings, mirroring)</div><div class=\"badges\">\
         <span class=\"badge {}\">{}</span>\
         <span class=\"badge\">{} / {} FAPs implemented</span>\
         <span class=\"badge\">{} / {} visemes and expressions</span>\
         <span class=\"badge e\">{} errors</span><span class=\"badge w\">{} warnings</span>\
         <span class=\"badge\">{} notes</span></div></header>",
        escape(&report.model.name),
        if failed { "fail" } else { "pass" },
        if failed {
            "FAILS ITS CHECKS"
        } else if s.warnings > 0 {
            "PASSES (with warnings)"
        } else {
            "PASSES"
        },
        s.implemented,
        s.low_level,
        s.high_level_implemented,
        s.high_level,
        s.errors,
        s.warnings,
        s.notes
    );
    let _ = write!(
        h,
        "\n<nav><a href=\"#regions\">Regions</a><a href=\"#findings\">Findings</a>\
         <a href=\"#expressions\">Expressions &amp; visemes</a>{}<a href=\"#fps\">Feature points</a>\
         <a href=\"#table\">Per-FAP table</a><a href=\"#model\">Model</a></nav>\n<main>\n",
        if report.streams.is_empty() {
            ""
        } else {
            "<a href=\"#streams\">Streams</a>"
        }
    );

    regions(&mut h, report, pics, &worst);
    findings(&mut h, report);
    expressions(&mut h, report, pics, &worst);
    streams(&mut h, report);
    feature_points(&mut h, report, pics);
    fap_table(&mut h, report);
    model_section(&mut h, report, pics);

    let _ = write!(
        h,
        "</main>\n<footer>Schema <code>{}</code> · generated by fdt-build report · every picture \
         is drawn by fdt-build's own software renderer and embedded in this page</footer>\n\
         </body>\n</html>\n",
        escape(&report.schema)
    );
    h
}

fn regions(h: &mut String, report: &Report, pics: &Pictures, worst: &BTreeMap<(u8, u8), Severity>) {
    let stops: Vec<String> = (0..=10)
        .map(|i| {
            let c = heat(f64::from(i) / 10.0).map(|v| (v * 255.0).round() as u8);
            format!("rgb({},{},{}) {}%", c[0], c[1], c[2], i * 10)
        })
        .collect();
    let _ = write!(
        h,
        "<section id=\"regions\"><h2>Where each FAP acts</h2>\
         <p class=\"lead\">Each tile shows the face from the front and from the side the FAP acts \
         on; the colour is the weight with which a vertex follows the FAP's feature point (grey: it does not \
         move). The bar above a tile is green when every check passes, amber with a warning, red \
         with an error; greyed tiles are FAPs this model does not implement, with the reason.</p>\
         <div class=\"legend\">weight 0 <span class=\"ramp\" style=\"background:linear-gradient(90deg,{})\"></span> 1</div>\
         <div class=\"grid\">",
        stops.join(",")
    );
    for f in &report.faps {
        let w = worst.get(&(f.fap, 1));
        if !f.implemented {
            let _ = write!(
                h,
                "<figure class=\"na\" id=\"fap-{}\"><div class=\"why\">{}</div>\
                 <figcaption><b>{} {}</b></figcaption></figure>",
                f.fap,
                escape(&f.reason),
                f.fap,
                escape(&f.name)
            );
            continue;
        }
        let _ = write!(h, "<figure class=\"{}\" id=\"fap-{}\">", class_of(w), f.fap);
        if let Some((a, b)) = pics.faps.get(&f.fap) {
            let alt = format!("FAP {} {} weights", f.fap, f.name);
            let _ = write!(
                h,
                "<div class=\"pair\">{}{}</div>",
                img(a, &format!("{alt}, front"), ""),
                img(b, &format!("{alt}, side"), "")
            );
        }
        let bad: Vec<&str> = report
            .findings
            .iter()
            .filter(|x| x.fap == Some(f.fap) && x.severity >= Severity::Warning)
            .map(|x| x.check.as_str())
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let _ = write!(
            h,
            "<figcaption><b>{} {}</b> <span class=\"k\">{} · {} vertices · {} intervals</span>{}</figcaption></figure>",
            f.fap,
            escape(&f.name),
            escape(f.kind.as_deref().unwrap_or("")),
            f.region_vertices,
            f.intervals,
            if bad.is_empty() {
                String::new()
            } else {
                format!("<br><span class=\"bad\">{}</span>", escape(&bad.join(", ")))
            }
        );
    }
    h.push_str("</div></section>\n");
}

fn findings(h: &mut String, report: &Report) {
    h.push_str("<section id=\"findings\"><h2>Findings</h2>");
    let shown: Vec<&Finding> = report
        .findings
        .iter()
        .filter(|f| f.severity >= Severity::Warning)
        .collect();
    if shown.is_empty() {
        h.push_str("<p class=\"lead\">Every check passes.</p>");
    } else {
        let _ = write!(
            h,
            "<p class=\"lead\">{} errors fail the build; {} warnings fail it under \
             <code>--deny warnings</code>. Each check's level can be changed with \
             <code>--allow</code>, <code>--warn</code>, <code>--deny</code>.</p><ul class=\"findings\">",
            report.summary.errors, report.summary.warnings
        );
        for f in &shown {
            finding_item(h, f);
        }
        h.push_str("</ul>");
    }
    let notes: Vec<&Finding> = report
        .findings
        .iter()
        .filter(|f| f.severity == Severity::Note)
        .collect();
    if !notes.is_empty() {
        let _ = write!(
            h,
            "<details><summary>{} notes (FAPs not implemented and why, allowed checks)</summary><ul class=\"findings\">",
            notes.len()
        );
        for f in notes {
            finding_item(h, f);
        }
        h.push_str("</ul></details>");
    }
    h.push_str("<details><summary>The checks and their default levels</summary><table><tr><th class=\"l\">check</th><th class=\"l\">default</th><th class=\"l\">what it measures</th></tr>");
    for (name, sev, what) in CHECKS {
        let _ = write!(
            h,
            "<tr><td class=\"l\"><code>{name}</code></td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
            sev.name(),
            escape(what)
        );
    }
    h.push_str("</table></details></section>\n");
}

fn finding_item(h: &mut String, f: &Finding) {
    let link = match (f.fap, f.select) {
        (Some(n), None) => format!(" <a href=\"#fap-{n}\">see FAP {n}</a>"),
        (Some(n), Some(s)) => format!(" <a href=\"#hl-{n}-{s}\">see picture</a>"),
        _ => String::new(),
    };
    let _ = write!(
        h,
        "<li class=\"{}\"><span class=\"sev\">{}</span><span class=\"check\">{}</span>{}{}</li>",
        f.severity.name(),
        f.severity.name(),
        escape(&f.check),
        escape(&f.message),
        link
    );
}

fn expressions(
    h: &mut String,
    report: &Report,
    pics: &Pictures,
    worst: &BTreeMap<(u8, u8), Severity>,
) {
    h.push_str(
        "<section id=\"expressions\"><h2>Expressions and visemes at full intensity</h2>\
         <p class=\"lead\">Each picture is the face posed by the compiled table as a player \
         decodes it; triangles that fold over are red.</p>",
    );
    for (fap, title) in [(2u8, "Expressions (FAP 2)"), (1u8, "Visemes (FAP 1)")] {
        let _ = write!(h, "<h3>{title}</h3><div class=\"grid\">");
        for r in report.high_level.iter().filter(|r| r.fap == fap) {
            let cls = if r.implemented {
                class_of(worst.get(&(r.fap, r.select)))
            } else {
                "na"
            };
            let _ = write!(
                h,
                "<figure class=\"{cls}\" id=\"hl-{}-{}\">",
                r.fap, r.select
            );
            match pics.high_level.get(&(r.fap, r.select)) {
                Some(p) => h.push_str(&img(p, &r.name, "")),
                None => {
                    let _ = write!(h, "<div class=\"why\">not implemented</div>");
                }
            }
            let flips = if r.flips > 0 {
                format!("<span class=\"bad\">{} flips</span>", r.flips)
            } else if r.implemented {
                "no flips".to_string()
            } else {
                String::new()
            };
            let _ = write!(
                h,
                "<figcaption><b>{} {}</b><br><span class=\"k\">{} vertices · peak {}</span> {}</figcaption></figure>",
                r.select,
                escape(&r.name),
                r.moved_vertices,
                num(r.peak_displacement),
                flips
            );
        }
        h.push_str("</div>");
    }
    h.push_str("</section>\n");
}

/// The streams played (`--fap`): one row each, and its most folded frames taken apart.
fn streams(h: &mut String, report: &Report) {
    if report.streams.is_empty() {
        return;
    }
    h.push_str(
        "<section id=\"streams\"><h2>FAP streams</h2><p class=\"lead\">Each stream played on \
         the tables frame by frame; skin triangles turned over, summed over the frames. A FAP \
         is <i>needed</i> by a frame that turns fewer triangles over without it, <i>countering</i> \
         where it turns more over without it.</p><table><tr><th class=\"l\">stream</th>\
         <th>frames</th><th>triangle-frames</th><th>folding frames</th>\
         <th class=\"l\">needed most often (frames)</th></tr>",
    );
    let faps = |v: &[(u8, usize)]| -> String {
        v.iter()
            .map(|(f, n)| format!("{f} ({n})"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for st in &report.streams {
        let needed: Vec<String> = st
            .needed
            .iter()
            .map(|p| format!("{} {} ({})", p.fap, escape(&p.name), p.frames))
            .collect();
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td>{}</td><td{}>{}</td><td>{}</td><td class=\"l\">{}</td></tr>",
            escape(&st.name),
            st.frames,
            if st.turned > report.thresholds.flips {
                " class=\"bad\""
            } else {
                ""
            },
            st.turned,
            st.folding_frames,
            needed.join(", ")
        );
    }
    h.push_str("</table>");
    for st in report.streams.iter().filter(|s| !s.worst.is_empty()) {
        let _ = write!(
            h,
            "<h3>{}: the most folded frames</h3><table><tr><th>frame</th><th>triangles</th>\
             <th class=\"l\">alone (triangles)</th><th class=\"l\">needed (triangles without it)</th>\
             <th>together</th><th class=\"l\">countering (without it)</th><th class=\"l\">around</th></tr>",
            escape(&st.name)
        );
        for f in &st.worst {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td>\
                 <td>{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
                f.frame,
                f.turned,
                faps(&f.alone),
                faps(&f.needed),
                f.together,
                faps(&f.countering),
                f.around.as_deref().map(escape).unwrap_or_default()
            );
        }
        h.push_str("</table>");
    }
    h.push_str("</section>\n");
}

fn feature_points(h: &mut String, report: &Report, pics: &Pictures) {
    let fp = &report.model.feature_points;
    let _ = write!(
        h,
        "<section id=\"fps\"><h2>Feature points</h2><p class=\"lead\">{} feature points placed, \
         {} declared absent, {} missing. Hollow markers in the side view lie on the far side.</p><div class=\"fps\">",
        fp.found.len(),
        fp.absent.len(),
        fp.missing.len()
    );
    if let Some((front, side)) = &pics.neutral {
        for (p, is_front) in [(front, true), (side, false)] {
            let _ = write!(
                h,
                "<div class=\"stage\">{}<svg width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\">",
                img(
                    p,
                    if is_front {
                        "feature points, front"
                    } else {
                        "feature points, side"
                    },
                    ""
                ),
                p.width,
                p.height,
                p.width,
                p.height
            );
            for m in &pics.markers {
                let ((x, y), vis) = if is_front {
                    (m.front, true)
                } else {
                    (m.side, m.side_visible)
                };
                if !(x.is_finite() && y.is_finite()) {
                    continue;
                }
                let _ = write!(
                    h,
                    "<g><title>FP {}</title><circle{} cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"3\"/>",
                    escape(&m.fp),
                    if vis { "" } else { " class=\"hid\"" }
                );
                if vis {
                    let _ = write!(
                        h,
                        "<text x=\"{:.1}\" y=\"{:.1}\">{}</text>",
                        x + 4.0,
                        y - 3.0,
                        escape(&m.fp)
                    );
                }
                h.push_str("</g>");
            }
            h.push_str("</svg></div>");
        }
    }
    h.push_str("</div><div class=\"cols\">");
    h.push_str("<div><h3>Missing</h3>");
    if fp.missing.is_empty() {
        h.push_str("<p>none</p>");
    } else {
        let _ = write!(
            h,
            "<p class=\"bad\">{}</p><p class=\"lead\">Give them in <code>[feature_points]</code>, \
             or say why the model lacks them in <code>[absent]</code>.</p>",
            escape(&fp.missing.join(", "))
        );
    }
    h.push_str("</div><div><h3>Declared absent</h3>");
    if fp.absent.is_empty() {
        h.push_str("<p>none</p>");
    } else {
        h.push_str("<table><tr><th class=\"l\">FP</th><th class=\"l\">reason</th></tr>");
        for a in &fp.absent {
            let _ = write!(
                h,
                "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
                escape(&a.fp),
                escape(&a.reason)
            );
        }
        h.push_str("</table>");
    }
    h.push_str("</div></div><details><summary>Every placed feature point</summary><table><tr><th class=\"l\">FP</th><th class=\"l\">given as</th><th class=\"l\">mesh</th><th>vertex</th><th>x</th><th>y</th><th>z</th></tr>");
    for p in &fp.found {
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            escape(&p.fp),
            escape(&p.source),
            escape(p.mesh.as_deref().unwrap_or("")),
            p.vertex.map_or_else(String::new, |v| v.to_string()),
            num(p.position[0]),
            num(p.position[1]),
            num(p.position[2])
        );
    }
    h.push_str("</table></details></section>\n");
}

/// A table cell for a fraction judged against `limit`.
fn frac_cell(x: Option<f64>, limit: f64, fail: &str) -> String {
    frac_cell_with(x, limit, fail, "", "")
}

/// [`frac_cell`] with `attrs` added to the cell (a leading space) and `suffix` after the value.
fn frac_cell_with(x: Option<f64>, limit: f64, fail: &str, attrs: &str, suffix: &str) -> String {
    match x {
        None => "<td class=\"na\">–</td>".into(),
        Some(v) if v > limit => format!("<td class=\"{fail}\"{attrs}>{}{suffix}</td>", percent(v)),
        Some(v) => format!("<td class=\"good\"{attrs}>{}{suffix}</td>", percent(v)),
    }
}

/// The worst surface departure, with how many vertices are over the limit and the worst of
/// them in its tooltip.
fn departure_cell(c: &Checks, limit: f64, fail: &str) -> String {
    match &c.departed {
        Some(d) if d.over > 0 && c.surface_departure.is_some_and(|v| v > limit) => {
            let names: Vec<String> = d
                .worst
                .iter()
                .map(|w| {
                    format!(
                        "{} {}{}{}{}",
                        w.vertex,
                        percent(w.departure),
                        if w.feature_point { " (the FP)" } else { "" },
                        if w.on_border { " (border)" } else { "" },
                        w.off_skin
                            .map_or(String::new(), |o| format!(" ({})", o.short()))
                    )
                })
                .collect();
            let title = escape(&format!(
                "{} vertices over {}: {}",
                d.over,
                percent(d.limit),
                names.join(", ")
            ));
            frac_cell_with(
                c.surface_departure,
                limit,
                fail,
                &format!(" title=\"{title}\""),
                &format!(" · {}", d.over),
            )
        }
        _ => frac_cell(c.surface_departure, limit, fail),
    }
}

fn count_cell(x: Option<usize>, limit: usize, fail: &str) -> String {
    match x {
        None => "<td class=\"na\">–</td>".into(),
        Some(v) if v > limit => format!("<td class=\"{fail}\">{v}</td>"),
        Some(v) => format!("<td class=\"good\">{v}</td>"),
    }
}

fn fap_table(h: &mut String, report: &Report) {
    let t = &report.thresholds;
    let _ = write!(
        h,
        "<section id=\"table\"><h2>Per-FAP measurements</h2><p class=\"lead\">Fractions are of the \
         FAP's displacement amplitude × FAPU; FP error and off-axis limit {}, FP off surface {}, surface \
         departure {}, mirror {}; flips, outside and leaked vertices limit {}, {}, {}. Red: an \
         error-level check fails; amber: a warning.</p><div class=\"scroll\"><table>\
         <tr><th>FAP</th><th class=\"l\">name</th><th class=\"l\">kind</th><th class=\"l\">FP</th>\
         <th class=\"l\">objects</th><th>range</th><th>vertices</th><th>intervals</th><th>peak</th>\
         <th>FP error</th><th>off axis</th><th>FP off surface</th><th>outside region</th>\
         <th>flips low / high</th><th>surface departure</th><th>leaked</th><th>mirror</th>\
         <th class=\"l\">region and weight</th></tr>",
        percent(t.fp_error),
        percent(t.fp_surface),
        percent(t.surface_departure),
        percent(t.mirror_error),
        t.flips,
        t.outside_vertices,
        t.leaked_vertices
    );
    let sev = |name: &str| {
        if CHECKS
            .iter()
            .find(|c| c.0 == name)
            .is_some_and(|c| c.1 == Severity::Error)
        {
            "bad"
        } else {
            "warn"
        }
    };
    for f in &report.faps {
        if !f.implemented {
            let _ = write!(
                h,
                "<tr class=\"ni\"><td>{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\" colspan=\"14\">not implemented: {}</td></tr>",
                f.fap,
                escape(&f.name),
                escape(f.kind.as_deref().unwrap_or("")),
                escape(f.fp.as_deref().unwrap_or("")),
                escape(&f.reason)
            );
            continue;
        }
        let c = &f.checks;
        let a = c.fp_accuracy.as_ref();
        let flips = match &c.flips {
            None => "<td class=\"na\">–</td>".to_string(),
            Some(fl) => {
                let cls = if fl.low > t.flips || fl.high > t.flips {
                    sev("flips")
                } else {
                    "good"
                };
                let title = fl.least_orientation.map_or_else(String::new, |o| {
                    format!(
                        " title=\"least orientation {} (1: as in the neutral face, 0: squashed flat, below 0: turned over)\"",
                        num(o)
                    )
                });
                format!("<td class=\"{cls}\"{title}>{} / {}</td>", fl.low, fl.high)
            }
        };
        let mirror = match &c.mirror {
            None => "<td class=\"na\">–</td>".to_string(),
            Some(m) => match m.error {
                None => format!("<td class=\"na\">{} (not symmetric)</td>", m.partner),
                Some(e) => {
                    let cls = if e > t.mirror_error {
                        sev("mirror")
                    } else {
                        "good"
                    };
                    format!("<td class=\"{cls}\">{} vs {}</td>", percent(e), m.partner)
                }
            },
        };
        let _ = write!(
            h,
            "<tr id=\"row-{}\"><td><a href=\"#fap-{}\">{}</a></td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>{}{}{}{}{}{}{}{}<td class=\"l wrap\">{}{}</td></tr>",
            f.fap,
            f.fap,
            f.fap,
            escape(&f.name),
            escape(f.kind.as_deref().unwrap_or("")),
            escape(f.fp.as_deref().unwrap_or("")),
            escape(&f.objects.join(", ")),
            f.range.map_or_else(String::new, |r| match c.reach {
                Some(q) => format!("{} … {} (FP follows {} … {})", r[0], r[1], q[0], q[1]),
                None => format!("{} … {}", r[0], r[1]),
            }),
            f.region_vertices,
            f.intervals,
            num(f.peak_displacement),
            frac_cell(a.map(|a| a.driven_error), t.fp_error, sev("fp-accuracy")),
            frac_cell(a.map(|a| a.off_axis), t.fp_error, sev("fp-accuracy")),
            frac_cell(
                a.filter(|_| f.kind.as_deref() == Some("slide"))
                    .map(|a| a.off_surface),
                t.fp_surface,
                sev("fp-surface")
            ),
            count_cell(
                c.locality.as_ref().map(|l| l.count),
                t.outside_vertices,
                sev("locality")
            ),
            flips,
            departure_cell(c, t.surface_departure, sev("surface-departure")),
            match &c.leakage {
                None => "<td class=\"na\">–</td>".to_string(),
                Some(l) => {
                    let cls = if l.vertices.count > t.leaked_vertices {
                        sev("leakage")
                    } else {
                        "good"
                    };
                    format!(
                        "<td class=\"{cls}\" title=\"{}\">{}</td>",
                        escape(&l.opening),
                        l.vertices.count
                    )
                }
            },
            mirror,
            escape(&f.region),
            f.weight
                .as_ref()
                .map_or_else(String::new, |w| format!("; weight {}", escape(w)))
        );
    }
    h.push_str("</table></div></section>\n");
}

fn model_section(h: &mut String, report: &Report, pics: &Pictures) {
    let m = &report.model;
    h.push_str("<section id=\"model\"><h2>Model</h2><div class=\"cols\"><div><h3>FAPU</h3><table><tr><th class=\"l\">unit</th><th>neutral distance</th><th>one unit</th></tr>");
    for f in &m.fapu {
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td></tr>",
            escape(&f.name),
            num(f.distance),
            num(f.unit)
        );
    }
    h.push_str("</table></div><div><h3>Face frame</h3><table><tr><th class=\"l\"></th><th>x</th><th>y</th><th>z</th></tr>");
    for (name, v) in [
        ("origin", m.frame.origin),
        ("x (left)", m.frame.x),
        ("y (up)", m.frame.y),
        ("z (out)", m.frame.z),
    ] {
        let _ = write!(
            h,
            "<tr><td class=\"l\">{name}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            num(v[0]),
            num(v[1]),
            num(v[2])
        );
    }
    h.push_str("</table></div><div><h3>Objects</h3><table><tr><th class=\"l\">role</th><th class=\"l\">object</th><th>vertices</th></tr>");
    for o in &m.objects {
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td></tr>",
            escape(&o.role),
            escape(&o.name),
            o.vertices
        );
    }
    let _ = write!(
        h,
        "</table></div></div><h3>Skin no FAP moves</h3><p class=\"lead\">{} of {} skin vertices \
         are in no low-level FAP's table (purple): the parts of the face nothing animates.</p>",
        m.unmoved.count, m.unmoved.skin_vertices
    );
    if let Some((a, b)) = &pics.unmoved {
        let _ = write!(
            h,
            "<div class=\"grid\"><figure><div class=\"pair\">{}{}</div></figure></div>",
            img(a, "unmoved skin, front", ""),
            img(b, "unmoved skin, side", "")
        );
    }
    let mut top: Vec<&Overlap> = report.overlaps.iter().collect();
    top.sort_by(|a, b| b.shared.cmp(&a.shared).then((a.a, a.b).cmp(&(b.a, b.b))));
    let _ = write!(
        h,
        "<h3>Overlapping regions</h3><p class=\"lead\">{} pairs of FAPs share vertices (expected \
         where FAPs combine, such as a lip's inner and outer FAPs); the largest overlaps:</p><table><tr><th>FAP</th><th>FAP</th><th>shared vertices</th></tr>",
        report.overlaps.len()
    );
    for o in top.iter().take(25) {
        let _ = write!(
            h,
            "<tr><td><a href=\"#fap-{}\">{}</a></td><td><a href=\"#fap-{}\">{}</a></td><td>{}</td></tr>",
            o.a, o.a, o.b, o.b, o.shared
        );
    }
    h.push_str("</table></section>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_covers_markup_and_quotes() {
        assert_eq!(
            escape("<a href=\"x\">&'"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }

    #[test]
    fn numbers_keep_three_digits() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1234.4), "1234");
        assert_eq!(num(1.23456), "1.23");
        assert_eq!(num(0.012345), "0.0123");
        assert_eq!(num(f64::INFINITY), "∞");
    }
}
