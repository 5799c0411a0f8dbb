//! `fdt-build render` (the neutral face, the six expressions and the 14 visemes as PNG, and a
//! montage of them) and the PNG frames of `play --png`.

use std::path::{Path, PathBuf};

use fdt_build::{Failure, Session};
use fdt_render::image::{Image, contact_sheet};
use fdt_render::pose::{posed_scene, world_positions};
use fdt_render::raster::{View, render_scene};
use fdt_scene::Scene;
use fdt_table::{Evaluator, ExpressionBlend, FapValues, HIGH_LEVEL_FULL, VisemeBlend};

/// The MPEG-4 expressions, by `expression_select`.
const EXPRESSIONS: [&str; 6] = ["joy", "sadness", "anger", "fear", "disgust", "surprise"];

/// The MPEG-4 visemes, by `viseme_select`: file name and label (the phonemes).
const VISEMES: [(&str, &str); 14] = [
    ("pbm", "P B M"),
    ("fv", "F V"),
    ("th", "TH DH"),
    ("td", "T D"),
    ("kg", "K G"),
    ("ch", "CH JH SH"),
    ("sz", "S Z"),
    ("nl", "N L"),
    ("r", "R"),
    ("a", "A:"),
    ("e", "E"),
    ("i", "I"),
    ("q", "Q"),
    ("u", "U"),
];

/// Arguments of `fdt-build render`.
#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// The face model (with its semantics), a compiled scene, or a .fdt (with its scene).
    pub model: PathBuf,
    /// The semantics file of a model to compile; with a .fdt, the scene it animates; none
    /// with a compiled scene.
    #[arg(value_name = "SEMANTICS|SCENE")]
    pub second: Option<PathBuf>,
    /// Output directory for the pictures.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Picture height in pixels.
    #[arg(long, default_value_t = 256)]
    pub size: u32,
    /// Worker threads for modelling (default: all cores).
    #[arg(short = 'j', long)]
    pub threads: Option<usize>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
}

/// Runs `render`; returns the exit code.
pub fn run(a: &RenderArgs) -> i32 {
    let mut session = Session::new();
    let result = render(&mut session, a);
    for d in session.diagnostics.iter() {
        if !a.quiet || d.is_error() {
            eprint!("{}", session.sources.render(d));
        }
    }
    match result {
        Ok(n) => {
            if !a.quiet {
                eprintln!(
                    "wrote {n} pictures and montage.png to {}",
                    a.output.display()
                );
            }
            0
        }
        Err(f) => {
            match &f {
                Failure::Io(m) | Failure::Output(m) => eprintln!("error: {m}"),
                Failure::Invalid => eprintln!("error: the input has errors; nothing drawn"),
            }
            f.exit_code()
        }
    }
}

fn write_png(path: &Path, img: &Image) -> Result<(), Failure> {
    let bytes = img
        .to_png()
        .map_err(|e| Failure::Output(format!("cannot encode {}: {e}", path.display())))?;
    fdt_build::write_atomic(path, &bytes)
        .map_err(|e| Failure::Io(format!("cannot write {}: {e}", path.display())))
}

fn create_dir(dir: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::Io(format!("cannot create {}: {e}", dir.display())))
}

/// The front view that fits the neutral meshes the tables deform (the face, not the
/// shoulders), or the whole scene when no table deforms a mesh.
fn front_view(scene: &Scene, ev: &Evaluator, size: u32) -> View {
    let pos = world_positions(scene);
    let targets: Vec<&str> = ev.mesh_targets().collect();
    let faces: Vec<_> = pos
        .iter()
        .enumerate()
        .filter(|(i, _)| targets.contains(&scene.mesh_label(fdt_scene::MeshId(*i as u32)).as_str()))
        .flat_map(|(_, p)| p.iter())
        .collect();
    if faces.is_empty() {
        View::fit_front(pos.iter().flatten(), size)
    } else {
        View::fit_front(faces, size)
    }
}

fn render(session: &mut Session, a: &RenderArgs) -> Result<usize, Failure> {
    let model = crate::compiled::load_any(session, &a.model, a.second.as_deref(), a.threads)?;
    let scene = &model.scene;
    let ev = Evaluator::new(&model.tables);
    create_dir(&a.output)?;
    let view = front_view(scene, &ev, a.size);

    let mut shots: Vec<(String, String, FapValues)> =
        vec![("neutral".into(), "NEUTRAL".into(), FapValues::new())];
    for (i, name) in EXPRESSIONS.iter().enumerate() {
        let mut f = FapValues::new();
        f.expression = Some(ExpressionBlend {
            select1: i as u8 + 1,
            intensity1: HIGH_LEVEL_FULL,
            select2: 0,
            intensity2: 0.0,
        });
        shots.push((
            format!("expression-{}-{name}", i + 1),
            name.to_ascii_uppercase(),
            f,
        ));
    }
    for (i, (file, label)) in VISEMES.iter().enumerate() {
        let mut f = FapValues::new();
        f.viseme = Some(VisemeBlend {
            select1: i as u8 + 1,
            select2: 0,
            blend: HIGH_LEVEL_FULL,
        });
        shots.push((
            format!("viseme-{:02}-{file}", i + 1),
            format!("{} {label}", i + 1),
            f,
        ));
    }
    let mut tiles = Vec::new();
    for (file, label, faps) in &shots {
        let img = render_scene(&posed_scene(scene, &ev, faps), &view);
        write_png(&a.output.join(format!("{file}.png")), &img)?;
        tiles.push((img, label.clone()));
    }
    let title = format!("{}: NEUTRAL, EXPRESSIONS, VISEMES", model.name);
    let sheet = contact_sheet(&tiles, 7, Some(&title));
    write_png(&a.output.join("montage.png"), &sheet)?;
    Ok(shots.len())
}

/// Draws every frame as `frame_0000.png`, … into `dir`, and `contact-sheet.png` with at most
/// 24 frames evenly spread over the stream.
pub fn write_frame_pngs(
    scene: &Scene,
    ev: &Evaluator,
    frames: &[FapValues],
    title: &str,
    dir: &Path,
    size: u32,
) -> Result<(), Failure> {
    create_dir(dir)?;
    let view = front_view(scene, ev, size);
    let picks: Vec<usize> = if frames.len() <= 24 {
        (0..frames.len()).collect()
    } else {
        (0..24).map(|i| i * (frames.len() - 1) / 23).collect()
    };
    let mut tiles = Vec::new();
    for (i, f) in frames.iter().enumerate() {
        let img = render_scene(&posed_scene(scene, ev, f), &view);
        write_png(&dir.join(format!("frame_{i:04}.png")), &img)?;
        if picks.contains(&i) {
            tiles.push((img, format!("FRAME {i}")));
        }
    }
    let sheet = contact_sheet(&tiles, 6, Some(title));
    write_png(&dir.join("contact-sheet.png"), &sheet)
}
