//! The plots' tests: ranges, ticks, clipping, GIF frames, and every figure on degenerate data.

use super::anim::*;
use super::layout::*;
use super::*;
use std::f64::consts::PI;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brace-plot-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn assert_png_svg(stem: &Path) {
    let png = std::fs::read(with_suffix(stem, "png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{} is not a PNG", stem.display());
    let svg = std::fs::read_to_string(with_suffix(stem, "svg")).unwrap();
    assert!(svg.contains("<svg"), "{} is not an SVG", stem.display());
    assert!(svg.len() > 200);
}

/// The composed RGB frames of a GIF, read by the `gif` crate's decoder (frames are drawn over the
/// previous one; transparent pixels leave it showing).
fn decode_gif(bytes: &[u8]) -> Vec<Vec<[u8; 3]>> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(bytes).unwrap();
    let (w, h) = (dec.width() as usize, dec.height() as usize);
    let pal: Vec<[u8; 3]> = dec.global_palette().unwrap().chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let mut canvas = vec![[0u8; 3]; w * h];
    let mut frames = vec![];
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert_eq!(f.dispose, gif::DisposalMethod::Keep);
        let (x0, y0, fw) = (f.left as usize, f.top as usize, f.width as usize);
        for (k, &i) in f.buffer.iter().enumerate() {
            if Some(i) != f.transparent {
                canvas[(y0 + k / fw) * w + x0 + k % fw] = pal[i as usize];
            }
        }
        frames.push(canvas.clone());
    }
    frames
}

#[test]
fn plot_gif_frames_round_trip_through_the_palette() {
    // Frames that change in a moving rectangle, in one pixel, and not at all: decoded, each is
    // the input mapped to its palette colour, pixel for pixel.
    let (w, h) = (64usize, 48usize);
    let mut seed = 12345u64;
    let mut rand = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let mut rgb = vec![255u8; w * h * 3];
    let mut inputs = vec![];
    for k in 0..6 {
        match k {
            0 => rgb.iter_mut().for_each(|v| *v = (rand() % 256) as u8),
            1..=3 => {
                for y in 5 + k..20 + k {
                    for x in 3 * k..30 + 3 * k {
                        let c = PALETTE[(x + y) % 8];
                        rgb[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&[c.0, c.1, c.2]);
                    }
                }
            }
            4 => rgb[3 * (47 * w + 63)] ^= 0xff,
            _ => {}
        }
        inputs.push(rgb.clone());
    }
    let mut bytes = vec![];
    let mut g = anim::GifFrames::new(&mut bytes, w, h).unwrap();
    for f in &inputs {
        g.frame(f, 5).unwrap();
    }
    g.finish().unwrap();
    let frames = decode_gif(&bytes);
    assert_eq!(frames.len(), inputs.len());
    let pal = anim::gif_palette();
    for (k, (f, inp)) in frames.iter().zip(&inputs).enumerate() {
        for (p, c) in f.iter().zip(inp.chunks_exact(3)) {
            let i = pal.lut[(c[0] as usize >> 3) << 10 | (c[1] as usize >> 3) << 5 | c[2] as usize >> 3];
            assert_eq!(*p, pal.colours[i as usize], "frame {k}");
        }
    }
}

#[test]
fn plot_glyph_metrics() {
    text::ensure_fonts().unwrap();
    for bold in [false, true] {
        let m = text::metrics(bold).unwrap();
        // Glyphs start right of the pen by their bearing; a space has no outline.
        assert!(m.x_min('H').unwrap() > 0.0);
        assert_eq!(m.x_min(' '), None);
        assert!(m.x_min('η').is_some());
        assert_eq!(m.units_per_px_size, 2384.0);
    }
    // DejaVu Sans 'M': xMin 201 font units (= its hmtx left side bearing).
    assert_eq!(text::metrics(false).unwrap().x_min('M'), Some(201.0));
    // ab_glyph's advance for "MMMMMMMMMM" at 1000 px, against the hhea scale used for bearings.
    let w = text::text_size("MMMMMMMMMM", 1000).0 as f64;
    let advance_m = 1767.0; // DejaVu Sans 'M' advance in font units
    assert!((w - 10.0 * advance_m * 1000.0 / 2384.0).abs() < 10.0, "{w}");
}

#[test]
fn plot_tick_formatter_is_uniform_and_clean() {
    let f = tick_formatter(0.0, 1.0, 10);
    assert_eq!(f(&0.5), "0.5");
    assert_eq!(f(&1.0), "1.0");
    assert_eq!(f(&-1e-18), "0.0");
    let f = tick_formatter(0.0, 2e-4, 8);
    assert_eq!(f(&1e-4), "1.0e-4");
    let f = tick_formatter(-3.0, 7.0, 8);
    assert_eq!(f(&2.0), "2");
}

#[test]
fn plot_ranges_survive_degenerate_data() {
    assert_eq!(padded_range(None, 0.05).unwrap(), (0.0, 1.0));
    let (lo, hi) = padded_range(Some((2.0, 2.0)), 0.05).unwrap();
    assert!(lo < 2.0 && hi > 2.0);
    let (lo, hi) = padded_range(Some((0.0, 0.0)), 0.05).unwrap();
    assert!(lo < 0.0 && hi > 0.0);
    assert!(padded_range(Some((-f64::MAX, f64::MAX)), 0.05).is_err());
    assert_eq!(finite_runs(&[0.0, 1.0, f64::NAN, 3.0], &[0.0, 1.0, 2.0, 3.0]).len(), 2);
}

#[test]
fn plot_clipping() {
    let v = View { x: (0.0, 1.0), y: (0.0, 1.0) };
    let runs = clip_polyline(&[(-1.0, 0.5), (0.5, 0.5), (2.0, 0.5), (2.0, 2.0)], &v);
    assert_eq!(runs, vec![vec![(0.0, 0.5), (0.5, 0.5), (1.0, 0.5)]]);
    assert!(clip_polyline(&[(2.0, 2.0), (3.0, 3.0)], &v).is_empty());
}

#[test]
fn plot_line_and_xy_charts_write_png_and_svg() {
    let d = scratch("lines");
    let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.01).collect();
    let a: Vec<f64> = t.iter().map(|t| (2.0 * PI * t).sin()).collect();
    let b: Vec<f64> = t.iter().map(|t| 0.5 * (2.0 * PI * t).cos()).collect();
    let s = [Series::new("sin", &t, &a), Series::new("cos", &t, &b).style(Style::Dashed)];
    line_chart(&d.join("line"), "Line", "t (s)", "q (rad)", &s).unwrap();
    assert_png_svg(&d.join("line"));
    let m = [Marker { label: "P1", x: 0.0, y: 0.0 }];
    xy_chart(&d.join("xy"), "XY", "x (m)", "y (m)", &s, &m).unwrap();
    assert_png_svg(&d.join("xy"));
    // A stem with a dot keeps it: "r0.25" must not become "r0.png".
    line_chart(&d.join("fig.r0.25"), "dots", "", "", &s).unwrap();
    assert_png_svg(&d.join("fig.r0.25"));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn plot_degenerate_data_does_not_panic() {
    let d = scratch("degenerate");
    let nan = [f64::NAN, f64::NAN];
    let inf = [f64::INFINITY, 1.0, f64::NEG_INFINITY];
    let one = [1.0];
    let constant = [3.0, 3.0, 3.0];
    let x3 = [0.0, 1.0, 2.0];
    let empty: [f64; 0] = [];
    let cases: Vec<Vec<Series>> = vec![
        vec![],
        vec![Series::new("empty", &empty, &empty)],
        vec![Series::new("nan", &nan, &nan), Series::new("inf", &inf, &inf).style(Style::Points)],
        vec![Series::new("one", &one, &one).style(Style::Dotted)],
        vec![Series::new("constant", &x3, &constant), Series::new("x", &x3, &x3).style(Style::Dashed)],
    ];
    for (i, s) in cases.iter().enumerate() {
        let stem = d.join(format!("case{i}"));
        line_chart(&stem, "", "", "", s).unwrap();
        assert_png_svg(&stem);
        xy_chart(&stem, "t", "x", "y", s, &[Marker { label: "nan", x: f64::NAN, y: 0.0 }]).unwrap();
        assert_png_svg(&stem);
    }
    // Mismatched lengths are an error, not a panic.
    assert!(line_chart(&d.join("bad"), "", "", "", &[Series::new("bad", &x3, &one)]).is_err());
    multi_panel(&d.join("panels0"), "none", &[]).unwrap();
    assert_png_svg(&d.join("panels0"));
    bar_chart(&d.join("bars0"), "none", "", &[], &[]).unwrap();
    assert_png_svg(&d.join("bars0"));
    bar_chart(&d.join("bars1"), "nan", "", &["a", "b"], &[("g", &[f64::NAN, -1.0]), ("h", &[2.0, 1.0])]).unwrap();
    assert_png_svg(&d.join("bars1"));
    assert!(bar_chart(&d.join("bars2"), "", "", &["a"], &[("g", &[1.0, 2.0])]).is_err());
    heat_map(&d.join("heat0"), "", "", "", "", &[], &[], &[]).unwrap();
    assert_png_svg(&d.join("heat0"));
    let z = vec![vec![f64::NAN, 1.0], vec![1.0, 1.0]];
    heat_map(&d.join("heat1"), "", "", "", "", &[0.0, 1.0], &[0.0, 1.0], &z).unwrap();
    assert_png_svg(&d.join("heat1"));
    assert!(heat_map(&d.join("heat2"), "", "", "", "", &[1.0, 0.0], &[0.0, 1.0], &z).is_err());
    assert!(heat_map(&d.join("heat3"), "", "", "", "", &[0.0], &[0.0, 1.0], &z).is_err());
    let g = d.join("anim0.gif");
    arm_animation(&g, "", &Scene::default(), &[], ([0.0, 0.0], [f64::NAN, 1.0]), 50).unwrap();
    assert_eq!(decode_gif(&std::fs::read(&g).unwrap()).len(), 1);
    let frames = vec![Frame {
        t: f64::NAN,
        arms: vec![
            ArmPose { label: "a".into(), joints: vec![], colour: 0 },
            ArmPose { label: "b".into(), joints: vec![(f64::NAN, 0.0), (5.0, 5.0), (50.0, 0.0)], colour: 1 },
        ],
        marks: vec![],
    }];
    arm_animation(&g, "x", &Scene::default(), &frames, ([0.0, 1.0], [0.0, 1.0]), 50).unwrap();
    assert_eq!(decode_gif(&std::fs::read(&g).unwrap()).len(), 1);
    std::fs::remove_dir_all(&d).ok();
}

fn circle(n: usize, r: f64) -> (Vec<f64>, Vec<f64>) {
    let th: Vec<f64> = (0..=n).map(|i| 2.0 * PI * i as f64 / n as f64).collect();
    (th.iter().map(|a| 0.5 + r * a.cos()).collect(), th.iter().map(|a| 0.3 + r * a.sin()).collect())
}

fn example_frames(n: usize) -> Vec<Frame> {
    (0..n)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / n as f64;
            let hand = (0.5 + 0.25 * a.cos(), 0.3 + 0.25 * a.sin());
            let elbow = (0.35, 0.45 + 0.05 * a.sin());
            let wrist = (0.5 * (elbow.0 + hand.0) + 0.05, 0.5 * (elbow.1 + hand.1) + 0.05);
            let braced = vec![(1.0, 0.0), (0.8, 0.0), (0.7 + 0.05 * a.cos(), 0.25), hand];
            Frame {
                t: k as f64 * 0.05,
                arms: vec![
                    ArmPose { label: "arm".into(), joints: vec![(0.0, 0.0), elbow, wrist, hand], colour: 0 },
                    ArmPose { label: "bracing arm".into(), joints: braced, colour: 1 },
                ],
                marks: vec![],
            }
        })
        .collect()
}

/// Writes one example of every figure into `dir`.
fn write_examples(dir: &Path) -> Result<()> {
    let t: Vec<f64> = (0..=400).map(|i| i as f64 * 0.005).collect();
    let ex: Vec<f64> = t.iter().map(|t| 2e-3 * (-2.0 * t).exp() * (9.0 * t).sin()).collect();
    let ey: Vec<f64> = t.iter().map(|t| -1.5e-3 * (-1.5 * t).exp() * (7.0 * t).cos()).collect();
    let q: Vec<Vec<f64>> =
        (0..4).map(|j| t.iter().map(|t| (j as f64 + 1.0) * 0.3 * (PI * t + j as f64).sin()).collect()).collect();
    let t_sparse: Vec<f64> = t.iter().step_by(10).copied().collect();
    let q3_sparse: Vec<f64> = q[3].iter().step_by(10).copied().collect();
    let series = [
        Series::new("joint 1", &t, &q[0]),
        Series::new("joint 2", &t, &q[1]).style(Style::Dashed),
        Series::new("joint 3", &t, &q[2]).style(Style::Dotted),
        Series::new("joint 4 (samples)", &t_sparse, &q3_sparse).style(Style::Points),
    ];
    line_chart(&dir.join("line"), "Joint angles (all four styles)", "time t (s)", "joint angle q (rad)", &series)?;

    let (cx, cy) = circle(300, 0.25);
    let th: Vec<f64> = (0..=300).map(|i| 2.0 * PI * i as f64 / 300.0).collect();
    let hx: Vec<f64> = th.iter().map(|a| 0.5 + (0.25 + 0.01 * (3.0 * a).sin()) * a.cos()).collect();
    let hy: Vec<f64> = th.iter().map(|a| 0.3 + (0.25 + 0.01 * (3.0 * a).sin()) * a.sin()).collect();
    let markers = [Marker { label: "bracing point A", x: 0.2, y: 0.0 }, Marker { label: "bracing point B", x: 0.8, y: 0.0 }];
    let desired = Series::new("desired", &cx, &cy).style(Style::Dashed).colour(RGBColor(60, 60, 60));
    xy_chart(
        &dir.join("xy"),
        "Hand path against the desired circle (r = 0.25 m)",
        "x (m)",
        "y (m)",
        &[desired, Series::new("hand", &hx, &hy)],
        &markers,
    )?;

    multi_panel(
        &dir.join("panels"),
        "Tracking error",
        &[
            Panel { title: "e_x", x_label: "t (s)", y_label: "e_x (m)", series: vec![Series::new("e_x", &t, &ex)] },
            Panel {
                title: "e_y",
                x_label: "t (s)",
                y_label: "e_y (m)",
                series: vec![Series::new("braced", &t, &ey), Series::new("unbraced", &t, &ex).style(Style::Dashed)],
            },
        ],
    )?;

    let cats = ["shoulder", "upper arm 1/3", "upper arm 2/3", "elbow", "forearm 1/2"];
    let r1 = [0.62, 0.71, 0.78, 0.74, 0.55];
    let r2 = [0.58, 0.69, 0.80, 0.77, 0.60];
    let r3 = [0.50, 0.66, 0.76, 0.79, 0.64];
    bar_chart(
        &dir.join("bars"),
        "Efficiency per bracing position",
        "efficiency η",
        &cats,
        &[("r = 0.20 m", &r1), ("r = 0.25 m", &r2), ("r = 0.30 m", &r3)],
    )?;

    let xs: Vec<f64> = (0..30).map(|i| 0.2 + i as f64 * 0.02).collect();
    let ys: Vec<f64> = (0..20).map(|j| 0.1 + j as f64 * 0.02).collect();
    let z: Vec<Vec<f64>> =
        ys.iter().map(|y| xs.iter().map(|x| 40.0 * ((x - 0.5f64).powi(2) + (y - 0.3f64).powi(2)) + 1.0).collect()).collect();
    heat_map(
        &dir.join("heat"),
        "Peak current over bracing point",
        "bracing x (m)",
        "bracing y (m)",
        "peak current (A)",
        &xs,
        &ys,
        &z,
    )?;

    // Awkward data: a constant with a gap, huge and tiny magnitudes, negative bars, 4 panels.
    let c: Vec<f64> = t.iter().enumerate().map(|(i, _)| if (100..150).contains(&i) { f64::NAN } else { 2.5 }).collect();
    line_chart(&dir.join("edge-constant"), "A constant with a gap", "t (s)", "u (V)", &[Series::new("u", &t, &c)])?;
    let big: Vec<f64> = t.iter().map(|t| 3.2e6 * (1.0 + t)).collect();
    let tiny: Vec<f64> = t.iter().map(|t| 4e-6 * (3.0 * t).sin()).collect();
    multi_panel(
        &dir.join("edge-magnitudes"),
        "Huge and tiny magnitudes",
        &[
            Panel { title: "big", x_label: "t (s)", y_label: "stiffness (N/m)", series: vec![Series::new("k", &t, &big)] },
            Panel { title: "tiny", x_label: "t (s)", y_label: "slip (m)", series: vec![Series::new("s", &t, &tiny)] },
        ],
    )?;
    let neg_a = [0.3, -0.2, 0.1];
    let neg_b = [-0.4, f64::NAN, 0.25];
    bar_chart(
        &dir.join("edge-bars"),
        "Signed bars with a missing value",
        "Δ energy (J)",
        &["a", "b", "c"],
        &[("x", &neg_a), ("y", &neg_b)],
    )?;
    let currents: Vec<Vec<f64>> =
        (0..4).map(|j| t.iter().map(|t| (j as f64 + 1.0) * (2.0 * PI * t * (j as f64 + 1.0)).sin()).collect()).collect();
    let limits: Vec<f64> = t.iter().map(|_| 3.0).collect();
    let panels: Vec<Panel> = (0..4)
        .map(|j| Panel {
            title: ["joint 1", "joint 2", "joint 3", "joint 4"][j],
            x_label: "t (s)",
            y_label: "i (A)",
            series: vec![
                Series::new("current", &t, &currents[j]),
                Series::new("limit", &t, &limits).style(Style::Dashed).colour(RGBColor(120, 120, 120)),
            ],
        })
        .collect();
    multi_panel(&dir.join("panels4"), "Motor currents", &panels)?;

    let frames = example_frames(80);
    let path: Vec<(f64, f64)> = cx.iter().copied().zip(cy.iter().copied()).collect();
    let scene = Scene { desired: &path, table_y: Some(0.0), markers: &markers, ..Scene::default() };
    let t0 = std::time::Instant::now();
    arm_animation(&dir.join("arm.gif"), "Circle tracking", &scene, &frames, ([-0.1, 1.1], [-0.1, 0.7]), 50)?;
    eprintln!("arm_animation: 80 frames in {:.3} s", t0.elapsed().as_secs_f64());
    Ok(())
}

#[test]
fn plot_every_figure_writes_its_files() {
    let d = scratch("examples");
    write_examples(&d).unwrap();
    for stem in ["line", "xy", "panels", "bars", "heat"] {
        assert_png_svg(&d.join(stem));
    }
    let frames = decode_gif(&std::fs::read(d.join("arm.gif")).unwrap());
    assert_eq!(frames.len(), 80);
    // Frames differ (the arm moves) and the background stays white in a corner.
    assert_ne!(frames[0], frames[40]);
    assert_eq!(frames[40][0], [255, 255, 255]);
    std::fs::remove_dir_all(&d).ok();
}

/// `cargo test -p brace-report plot_examples -- --ignored` writes the examples to
/// $BRACE_PLOT_EXAMPLES or /tmp/plot-examples for a person to look at, with a few animation
/// frames as PNG.
#[test]
#[ignore]
fn plot_examples() {
    let d = std::env::var_os("BRACE_PLOT_EXAMPLES").map(PathBuf::from).unwrap_or_else(|| "/tmp/plot-examples".into());
    std::fs::create_dir_all(&d).unwrap();
    write_examples(&d).unwrap();
    let frames = decode_gif(&std::fs::read(d.join("arm.gif")).unwrap());
    for k in [0, 30] {
        let rgb: Vec<u8> = frames[k].iter().flatten().copied().collect();
        let mut buf = rgb.clone();
        let path = d.join(format!("arm-frame{k}.png"));
        let root = BitMapBackend::new(&path, GIF_SIZE).into_drawing_area();
        root.draw(&plotters::element::BitMapElement::with_owned_buffer((0, 0), GIF_SIZE, std::mem::take(&mut buf)).unwrap())
            .unwrap();
        root.present().unwrap();
    }
}

#[test]
fn plot_animation_panels_sit_side_by_side_and_write_a_still() {
    // Two panels: each frame is 1280x480, its left half is the one-panel animation of the first
    // panel pixel for pixel, and the still is the last frame.
    let d = scratch("panels-anim");
    let frames = example_frames(6);
    let (path, _) = circle(40, 0.25);
    let desired: Vec<(f64, f64)> = path.iter().map(|&x| (x, 0.3)).collect();
    let outline = [(0.0, 0.0), (1.0, 0.0), (1.0, 0.2), (0.0, 0.2)];
    let scene = Scene { desired: &desired, outline: &outline, ..Scene::default() };
    let mut marked = frames.clone();
    for (k, f) in marked.iter_mut().enumerate() {
        f.marks.push((format!("mark {k}"), 0.2, 0.1));
    }
    let bounds = ([-0.1, 1.1], [-0.1, 0.7]);
    arm_animation(&d.join("one.gif"), "one", &scene, &frames, bounds, 50).unwrap();
    let panels = [AnimPanel { title: "one", scene, frames: &frames, bounds }, AnimPanel { title: "two", scene, frames: &marked, bounds }];
    animation_panels(&d.join("two.gif"), &panels, 50, Some(&d.join("two.png"))).unwrap();
    let one = decode_gif(&std::fs::read(d.join("one.gif")).unwrap());
    let two = decode_gif(&std::fs::read(d.join("two.gif")).unwrap());
    assert_eq!((one.len(), two.len()), (6, 6));
    let (w, h) = (GIF_SIZE.0 as usize, GIF_SIZE.1 as usize);
    assert_eq!(two[0].len(), 2 * w * h);
    for (a, b) in one.iter().zip(&two) {
        for y in 0..h {
            assert_eq!(a[y * w..(y + 1) * w], b[y * 2 * w..y * 2 * w + w], "row {y} of the left panel");
        }
    }
    // The right panel differs (its title and marks), and the filled outline shows in both.
    assert!((0..h).any(|y| two[5][y * 2 * w + w..(y + 1) * 2 * w] != two[5][y * 2 * w..y * 2 * w + w]));
    assert!(two[5].contains(&[228, 228, 228]) || two[5].iter().any(|p| p.iter().all(|&c| (220..=235).contains(&c))));
    assert!(std::fs::metadata(d.join("two.png")).map(|m| m.len() > 1000).unwrap_or(false));
    std::fs::remove_dir_all(&d).ok();
}
