//! `slidegrasp study`, `study-merge` and `plot`: the rows a study file asks for, figures that
//! are valid PNG and SVG, shards that merge into exactly the whole study's rows, and bad input
//! refused with exit 2 and one line naming what and the limit.
use std::path::{Path, PathBuf};

mod common;
use common::run_cli as run;
use slidegrasp::study::{Study, StudyOutput, merge, run_study};

/// Two factors at two levels, at most two iterations per trial; `--trials` sets the trials.
const STUDY: &str = r#"
[grasp]
initial = [-0.011, -0.022, 164.0]
goal = [0.0, 0.0, 180.0]
[friction]
mu_plan = 0.16
mu_true = 0.16
[loop]
max_iterations = 2
[study]
trials = 5
[[study.factor]]
name = "mu_ratio"
levels = [0.9, 1.1]
[[study.factor]]
name = "friction_map"
levels = [0.0, 0.3]
"#;

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("slidegrasp-study-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write_study(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// A PNG: signature, and an image of `size` that is not blank.
fn check_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert!(info.width >= 300 && info.height >= 200, "{info:?}");
    let dark = buf.iter().filter(|&&b| b < 128).count();
    assert!(dark > 1000, "{}: {dark} dark bytes: blank?", path.display());
}

/// An SVG: one `<svg>` root with a width and height holding balanced elements and text.
fn check_svg(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.trim();
    assert!(
        text.starts_with("<svg ") && text.ends_with("</svg>"),
        "{}",
        path.display()
    );
    let root = &text[..text.find('>').unwrap()];
    assert!(root.contains("width=\"") && root.contains("height=\"") && root.contains("xmlns="));
    let mut stack: Vec<&str> = Vec::new();
    for tag in text.split('<').skip(1) {
        let tag = &tag[..tag.find('>').expect("every tag closes")];
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop(), Some(name.trim()), "{}", path.display());
        } else if !tag.ends_with('/') {
            stack.push(tag.split_whitespace().next().unwrap());
        }
    }
    assert!(stack.is_empty(), "unclosed {stack:?}");
    assert!(
        text.matches("<text").count() >= 8,
        "axis labels and captions"
    );
}

#[test]
fn study_and_plot_write_the_rows_and_valid_figures() {
    let dir = scratch("figures");
    let file = write_study(&dir, "mini", STUDY);
    let out = dir.join("out");
    let (code, stdout, err) = run(&[
        "study",
        &file,
        "--trials",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: StudyOutput = serde_json::from_str(&stdout).unwrap();
    let cells: Vec<(String, String)> = v
        .rows
        .iter()
        .map(|r| (r.factor.clone(), r.level.to_string()))
        .collect();
    let expected = [
        ("mu_ratio", "0.9"),
        ("mu_ratio", "1.1"),
        ("friction_map", "0"),
        ("friction_map", "0.3"),
    ];
    assert_eq!(cells, expected.map(|(f, l)| (f.to_string(), l.to_string())));
    for r in &v.rows {
        assert_eq!((r.trials, r.error_mm.len(), r.error_deg.len()), (2, 2, 2));
        assert!(r.failed.is_none(), "{r:?}");
        // the loop does not make the error worse from one iteration to the next
        assert!(r.error_mm[1].median <= r.error_mm[0].median + 1e-9, "{r:?}");
    }
    assert_eq!(v.budget.len(), 2);
    // the rows as the cells ended, one JSON object a line: the same rows
    let log = std::fs::read_to_string(out.join("rows.jsonl")).unwrap();
    let mut logged: Vec<slidegrasp::study::Row> = log
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    logged.sort_by_key(|r| r.cell);
    assert_eq!(logged, v.rows);
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5);
    let width = lines[0].split(',').count();
    assert!(lines.iter().all(|l| l.split(',').count() == width), "{csv}");
    assert!(lines[3].starts_with("2,friction_map,0,2,"), "{}", lines[3]);
    let figures = dir.join("figures");
    let (code, _, err) = run(&[
        "plot",
        out.join("study.json").to_str().unwrap(),
        "--out",
        figures.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    for d in [&out, &figures] {
        for stem in ["ultimate_mm", "ultimate_deg", "iterations"] {
            check_png(&d.join(format!("{stem}.png")));
            check_svg(&d.join(format!("{stem}.svg")));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The figures of one loop: the regrasp's (Fig. 11-14/16) and the limit surfaces' (Fig. 22).
const SCENARIO_FIGURES: [&str; 4] = ["paths", "joints", "relative_pose", "limit_surface"];

#[test]
fn plot_and_scenario_plot_draw_a_loops_figures() {
    let dir = scratch("regrasp");
    let out = dir.join("figs");
    let (code, stdout, err) = run(&[
        "plot",
        "scenarios/repos.toml",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["files"].as_array().unwrap().len(), 8);
    let by_scenario = dir.join("scenario-figs");
    let plot_dir = by_scenario.to_str().unwrap();
    let args = [
        "scenario",
        "scenarios/repos.toml",
        "--no-record",
        "--plot",
        plot_dir,
    ];
    let (code, _, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    for d in [&out, &by_scenario] {
        for stem in SCENARIO_FIGURES {
            check_png(&d.join(format!("{stem}.png")));
            check_svg(&d.join(format!("{stem}.svg")));
        }
    }
    let svg = std::fs::read_to_string(out.join("relative_pose.svg")).unwrap();
    // a planned and a simulated curve for each iteration run
    assert!(svg.contains("iteration 1 planned") && svg.contains("iteration 1 simulated"));
    // Fig. 22: pad 2 at the goal's (0), the initial grasp's and the largest pad distance,
    // then both pads against the simulated ones, each in three planes
    let svg = std::fs::read_to_string(out.join("limit_surface.svg")).unwrap();
    for row in [
        "pad 2, gamma 0.0 mm",
        "pad 2, gamma 24.6 mm",
        "both pads, gamma 24.6 mm",
    ] {
        for plane in ["m_z = 0", "f_y = 0", "f_x = 0"] {
            assert!(svg.contains(&format!("{row}: {plane}")), "{row}: {plane}");
        }
    }
    for source in [
        "A(gamma), eq. 44-52",
        "integrated, eq. 39-43",
        "(identify-ls)",
    ] {
        assert!(svg.contains(source), "{source}");
    }
    // 48 integrated points per section (12 panels), and some simulated ones near the planes
    let dots = svg.matches("<circle").count();
    assert!(dots > 12 * 48, "{dots} dots");
    // an existing directory is refused without --force, and written with it
    refused(&args, &[plot_dir, "--force"]);
    let (code, _, err) = run(&[&args[..], &["--force"]].concat());
    assert_eq!(code, 0, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn merged_shards_give_exactly_the_whole_studys_rows() {
    let study = Study::from_toml(STUDY, "mini", Some(2)).unwrap();
    let whole = run_study(&study, (1, 1), false).unwrap();
    let shards: Vec<(String, StudyOutput)> = (1..=3)
        .map(|k| {
            let rows = run_study(&study, (k, 3), false).unwrap();
            (
                format!("{k}/3"),
                StudyOutput::new(&study, (k, 3), rows, 0.0),
            )
        })
        .collect();
    // cells 0 and 3 in shard 1, 1 in shard 2, 2 in shard 3
    let counts: Vec<usize> = shards.iter().map(|(_, s)| s.rows.len()).collect();
    assert_eq!(counts, [2, 1, 1]);
    let merged = merge(&shards).unwrap();
    let strip = |rows: &[slidegrasp::study::Row]| -> Vec<_> {
        rows.iter().map(|r| r.without_timings()).collect()
    };
    assert_eq!(strip(&merged.rows), strip(&whole));
    let whole_out = StudyOutput::new(&study, (1, 1), whole, 0.0);
    assert_eq!(merged.budget, whole_out.budget);
    assert_eq!(merged.shard, [1, 1]);
}

/// A one-line error on stderr with exit 2 that names each of `needles`.
fn refused(args: &[&str], needles: &[&str]) {
    let (code, out, err) = run(args);
    assert_eq!(code, 2, "{args:?}: {out} {err}");
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} lacks {n:?}");
    }
}

#[test]
fn bad_studies_shards_and_merges_are_refused_naming_the_limit() {
    let dir = scratch("refused");
    let bad_factor = write_study(&dir, "f", &STUDY.replace("friction_map", "humidity"));
    refused(
        &["study", &bad_factor],
        &["humidity", "mu_ratio", "feedback_mode"],
    );
    let bad_level = write_study(&dir, "l", &STUDY.replace("[0.9, 1.1]", "[0.9, 7.0]"));
    refused(&["study", &bad_level], &["mu_ratio", "7", "[0.25, 4]"]);
    let bad_pad = STUDY.replace(
        "name = \"mu_ratio\"\nlevels = [0.9, 1.1]",
        "name = \"pad_model\"\nlevels = [\"jelly\"]",
    );
    let bad_pad = write_study(&dir, "p", &bad_pad);
    refused(&["study", &bad_pad], &["pad_model", "jelly", "soft-sphere"]);
    let good = write_study(&dir, "good", STUDY);
    for shard in ["0/2", "3/2", "1/0", "x"] {
        refused(
            &["study", &good, "--shard", shard],
            &["--shard", shard, "K"],
        );
    }
    let existing = dir.join("exists");
    std::fs::create_dir_all(&existing).unwrap();
    let ex = existing.to_str().unwrap();
    refused(&["study", &good, "--out", ex], &[ex, "--force"]);
    // shard outputs of two studies, and of one study twice
    let study = Study::from_toml(STUDY, "good", Some(1)).unwrap();
    let other = Study::from_toml(STUDY, "good", Some(2)).unwrap();
    let write = |s: &Study, shard: (usize, usize), name: &str| {
        let d = dir.join(name);
        let rows = run_study(s, shard, false).unwrap();
        StudyOutput::new(s, shard, rows, 0.0).write(&d).unwrap();
        d.display().to_string()
    };
    let (a, b) = (write(&study, (1, 2), "a"), write(&other, (2, 2), "b"));
    let merged = dir.join("merged").display().to_string();
    refused(
        &["study-merge", &merged, &a, &b],
        &["shard", "shards of one study"],
    );
    let a2 = write(&study, (1, 2), "a2");
    refused(
        &["study-merge", &merged, &a, &a2],
        &["cell 0", "shards overlap"],
    );
    refused(
        &["study-merge", &merged, &a],
        &["cells 1, 3 missing", "all 4 cells"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_friction_map_stays_within_its_amplitude_and_averages_mu_true() {
    use slidegrasp::simulation::FrictionMap;
    for seed in 0..20 {
        let p = FrictionMap {
            amplitude: 0.3,
            seed,
        }
        .pattern();
        let grid: Vec<f64> = (0..=60)
            .flat_map(|i| (0..=60).map(move |j| (i, j)))
            .map(|(i, j)| p.factor(-0.06 + 0.002 * i as f64, -0.045 + 0.0015 * j as f64))
            .collect();
        let (lo, hi) = grid
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        assert!(lo >= 0.7 - 1e-12 && hi <= 1.3 + 1e-12, "{lo} {hi}");
        // it varies over the plate
        assert!(hi - lo > 0.15, "seed {seed}: {lo}..{hi}");
        let mean = grid.iter().sum::<f64>() / grid.len() as f64;
        assert!((mean - 1.0).abs() < 0.1, "seed {seed}: mean {mean}");
    }
}

#[test]
fn the_pad_model_factor_takes_every_pad_model() {
    use clap::ValueEnum;
    use slidegrasp::simulation::PadModel;
    use slidegrasp::study::{Level, factor};
    let f = factor("pad_model").unwrap();
    for m in PadModel::value_variants() {
        let name = m.to_possible_value().unwrap().get_name().to_string();
        f.check(&Level::Name(name.clone()))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}
