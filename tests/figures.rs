//! Figures an engineer can read: heat maps small enough to mail with their
//! boundary still an exact vector line, legends that match their lines, the
//! design's marker inside the plot and on every trend, text that is neither
//! clipped nor smaller than 9 pt when the figure is printed at A4 text width,
//! and figures that differ only in a fixed value written to distinct files.
//! The SVGs are read as text by a small parser here, and positions are
//! checked against the axes' own tick labels (a second route to the
//! renderer's transform).

use crate::common;

use common::run::{run_on, stderr_of, SEED};
use common::{problem, stickslip};
use std::collections::BTreeMap;
use std::path::Path;
use stickslip::{Field, Problem};

/// One SVG element: its tag, attributes and (for `<text>`) its text.
#[derive(Debug, Clone)]
struct Element {
    tag: String,
    attrs: BTreeMap<String, String>,
    text: String,
}

impl Element {
    fn attr(&self, name: &str) -> &str {
        self.attrs.get(name).map_or("", |s| s.as_str())
    }
    fn num(&self, name: &str) -> f64 {
        self.attr(name).parse().unwrap_or(f64::NAN)
    }
    fn points(&self) -> Vec<(f64, f64)> {
        self.attr("points")
            .split_whitespace()
            .map(|p| {
                let (x, y) = p.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect()
    }
}

/// Every element of `svg` in document order (no nesting kept), read by the tests' HTML/SVG reader.
fn elements(svg: &str) -> Vec<Element> {
    let document = common::html::Element::parse(svg);
    document
        .all()
        .into_iter()
        .map(|e| Element {
            tag: e.tag.clone(),
            attrs: e.attributes.iter().cloned().collect(),
            text: if e.tag == "text" {
                e.text().trim().to_string()
            } else {
                String::new()
            },
        })
        .collect()
}

fn svg_size(all: &[Element]) -> (f64, f64) {
    let svg = all.iter().find(|e| e.tag == "svg").unwrap();
    (svg.num("width"), svg.num("height"))
}

/// The plotting frame (left, top, right, bottom) of the chart whose x axis
/// is the `panel`-th long horizontal axis line from the top: plotters draws
/// each axis as a one-pixel black polyline of two points.
fn frame(all: &[Element], panel: usize) -> (f64, f64, f64, f64) {
    let axes: Vec<Vec<(f64, f64)>> = all
        .iter()
        .filter(|e| e.tag == "polyline" && e.attr("stroke") == "#000000" && e.attr("stroke-width") == "1")
        .map(|e| e.points())
        .filter(|p| p.len() == 2)
        .collect();
    let mut x_axes: Vec<&Vec<(f64, f64)>> = axes
        .iter()
        .filter(|p| p[0].1 == p[1].1 && (p[1].0 - p[0].0).abs() > 200.0)
        .collect();
    x_axes.sort_by(|a, b| a[0].1.partial_cmp(&b[0].1).unwrap());
    let x_axis = x_axes[panel];
    let bottom = x_axis[0].1;
    let (left, right) = (x_axis[0].0.min(x_axis[1].0), x_axis[0].0.max(x_axis[1].0));
    // Its y axis: the long vertical line ending next to the x axis's left end.
    let y_axis = axes
        .iter()
        .find(|p| p[0].0 == p[1].0 && (p[0].0 - left).abs() <= 2.0 && p[0].1.max(p[1].1) >= bottom - 2.0)
        .expect("a y axis");
    let top = y_axis[0].1.min(y_axis[1].1);
    (left, top, right, bottom)
}

/// The linear map from values to pixels along x, fitted to the numeric tick
/// labels centred under the frame's bottom edge.
fn x_transform(all: &[Element], frame: (f64, f64, f64, f64)) -> impl Fn(f64) -> f64 {
    let ticks: Vec<(f64, f64)> = all
        .iter()
        .filter(|e| e.tag == "text" && e.attr("text-anchor") == "middle" && e.attr("transform").is_empty())
        .filter(|e| e.num("y") > frame.3 && e.num("y") < frame.3 + 25.0)
        .filter_map(|e| e.text.parse::<f64>().ok().map(|v| (v, e.num("x"))))
        .collect();
    fit(&ticks)
}

/// The same along y, from the labels right-aligned left of the frame.
fn y_transform(all: &[Element], frame: (f64, f64, f64, f64)) -> impl Fn(f64) -> f64 {
    let ticks: Vec<(f64, f64)> = all
        .iter()
        .filter(|e| e.tag == "text" && e.attr("text-anchor") == "end" && e.num("x") < frame.0)
        .filter(|e| e.num("y") >= frame.1 - 2.0 && e.num("y") <= frame.3 + 2.0)
        .filter_map(|e| e.text.parse::<f64>().ok().map(|v| (v, e.num("y"))))
        .collect();
    fit(&ticks)
}

/// Least squares `px = a + b v`.
fn fit(points: &[(f64, f64)]) -> impl Fn(f64) -> f64 + use<> {
    assert!(points.len() >= 3, "tick labels {points:?}");
    let n = points.len() as f64;
    let (mv, mp) = (
        points.iter().map(|p| p.0).sum::<f64>() / n,
        points.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let b = points.iter().map(|p| (p.0 - mv) * (p.1 - mp)).sum::<f64>()
        / points.iter().map(|p| (p.0 - mv).powi(2)).sum::<f64>();
    let a = mp - b * mv;
    move |v| a + b * v
}

fn run(args: &[&str], dir: &Path) {
    stickslip().arg("-q").args(args).assert().success();
    assert!(dir.exists());
}

/// Every figure of the commands the README shows, by file name.
fn all_figures(dir: &Path) -> Vec<(String, String)> {
    let p = |n: &str| problem(n).to_string_lossy().into_owned();
    let d = |n: &str| dir.join(n).to_string_lossy().into_owned();
    run(&["simulate", &p("seed-sample.toml"), "--plot", &d("response.svg")], dir);
    run(&["sweep", &p("seed-sweep.toml"), "--out", &d("sweep"), "--plot"], dir);
    run(&["safe-region", &p("safe-region.toml"), "--out", &d("chart")], dir);
    let region = ["--x", "friction.static_ratio", "--y", "system.damping_ratio"];
    run(
        &[
            &["safe-region", &p("safe-region.toml")][..],
            &region,
            &["--out", &d("region")],
        ]
        .concat(),
        dir,
    );
    let intervals = ["--x", "system.drive_velocity", "--out"];
    run(
        &[
            &["safe-region", &p("safe-region.toml")][..],
            &intervals,
            &[&d("intervals")],
        ]
        .concat(),
        dir,
    );
    run(&["report", &p("guideline-report.toml"), "--out", &d("report")], dir);
    run(&["report", &p("guideline-slideway.toml"), "--out", &d("slideway")], dir);
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "svg") {
                let name = path.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.push((name, std::fs::read_to_string(&path).unwrap()));
            }
        }
    }
    out.sort();
    assert_eq!(
        out.len(),
        1 + 6 + 1 + 1 + 1 + 9 + 9,
        "{:?}",
        out.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    out
}

fn figures() -> &'static Vec<(String, String)> {
    static FIGURES: std::sync::OnceLock<(common::TempDir, Vec<(String, String)>)> = std::sync::OnceLock::new();
    &FIGURES
        .get_or_init(|| {
            let dir = common::tempdir().unwrap();
            let figures = all_figures(dir.path());
            (dir, figures)
        })
        .1
}

fn figure(name: &str) -> &'static str {
    &figures()
        .iter()
        .find(|f| f.0 == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .1
}

#[test]
fn heat_maps_are_at_most_200_kb() {
    let maps: Vec<&(String, String)> = figures()
        .iter()
        .filter(|f| f.0.ends_with("-map.svg") || f.0.contains("/map-") || f.0.ends_with("safe-region.svg"))
        .collect();
    assert_eq!(maps.len(), 3 + 3 + 3 + 1);
    for (name, svg) in maps {
        assert!(svg.len() <= 200_000, "{name} is {} bytes", svg.len());
        // The cells are there: one path per colour, covering the frame.
        let all = elements(svg);
        let paths = all.iter().filter(|e| e.tag == "path").count();
        assert!(paths >= 2, "{name}: {paths} cell paths");
        assert!(!svg.contains("#010203"), "{name}: the cells' stand-in left behind");
    }
}

#[test]
fn the_boundary_is_the_csvs_polyline_point_for_point() {
    let svg = figure("region/safe-region.svg");
    let dir = common::tempdir().unwrap();
    let out = dir.path().join("r");
    run(
        &[
            "safe-region",
            &problem("safe-region.toml").to_string_lossy(),
            "--x",
            "friction.static_ratio",
            "--y",
            "system.damping_ratio",
            "--out",
            &out.to_string_lossy(),
        ],
        &out,
    );
    assert_eq!(
        std::fs::read_to_string(out.join("safe-region.svg")).unwrap(),
        svg,
        "the same run, the same figure"
    );
    let csv = std::fs::read_to_string(out.join("safe-region.csv")).unwrap();
    let mut branches: BTreeMap<usize, Vec<(f64, f64)>> = BTreeMap::new();
    for line in csv.lines().skip(1) {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        branches.entry(f[0] as usize).or_default().push((f[1], f[2]));
    }
    let all = elements(svg);
    let lines: Vec<Vec<(f64, f64)>> = all
        .iter()
        .filter(|e| e.tag == "polyline" && e.attr("stroke") == "#000000" && e.attr("stroke-width") == "3")
        .map(|e| e.points())
        .filter(|p| p.len() > 2)
        .collect();
    assert_eq!(lines.len(), branches.len());
    let fr = frame(&all, 0);
    let (tx, ty) = (x_transform(&all, fr), y_transform(&all, fr));
    for (line, branch) in lines.iter().zip(branches.values()) {
        assert_eq!(line.len(), branch.len(), "one vertex per boundary point");
        for (&(px, py), &(x, y)) in line.iter().zip(branch) {
            assert!(
                (px - tx(x)).abs() <= 1.5 && (py - ty(y)).abs() <= 1.5,
                "({x}, {y}) drawn at ({px}, {py})"
            );
        }
    }
}

/// The 2-point polyline just left of legend entry `label`.
fn legend_sample<'a>(all: &'a [Element], label: &str) -> &'a Element {
    let text = all
        .iter()
        .find(|e| e.tag == "text" && e.text == label)
        .unwrap_or_else(|| panic!("{label}"));
    let (tx, ty) = (text.num("x"), text.num("y") + 0.5 * text.num("font-size"));
    all.iter()
        .filter(|e| e.tag == "polyline" && e.points().len() == 2)
        .find(|e| {
            let p = e.points();
            (p[0].1 - ty).abs() <= 4.0 && p[1].0 < tx && p[1].0 > tx - 30.0
        })
        .unwrap_or_else(|| panic!("no sample for {label}"))
}

#[test]
fn dashed_lines_are_dashed_in_their_legends_too() {
    for name in ["response.svg", "report/response.svg"] {
        let all = elements(figure(name));
        for label in ["driver y = u t", "driver u"] {
            let sample = legend_sample(&all, label);
            let dashes = sample.attr("stroke-dasharray");
            assert!(!dashes.is_empty(), "{name}: the legend of {label} is solid");
            // The driver's own line: a long polyline in the same stroke.
            let lines = all
                .iter()
                .filter(|e| e.tag == "polyline" && e.points().len() > 10)
                .filter(|e| e.attr("stroke-dasharray") == dashes && e.attr("stroke") == sample.attr("stroke"))
                .count();
            assert_eq!(lines, 2, "{name}: the driver's two lines carry the legend's dashes");
        }
        // The block's lines are solid, in the legend as on the plot.
        assert!(legend_sample(&all, "block x").attr("stroke-dasharray").is_empty());
    }
    // The target line of the intervals: dashed across the plot and in the legend.
    let all = elements(figure("intervals/safe-intervals.svg"));
    let target = legend_sample(&all, "target");
    assert!(!target.attr("stroke-dasharray").is_empty());
    let dashed: Vec<Vec<(f64, f64)>> = all
        .iter()
        .filter(|e| e.tag == "polyline" && e.attr("stroke-dasharray") == target.attr("stroke-dasharray"))
        .map(|e| e.points())
        .collect();
    let fr = frame(&all, 0);
    assert!(
        dashed.iter().any(|p| p[0].0 <= fr.0 + 1.0 && p[1].0 >= fr.2 - 1.0),
        "the target line across the plot: {dashed:?}"
    );
}

#[test]
fn grid_points_look_the_same_on_the_map_and_in_the_legend() {
    for (name, svg) in figures().iter().filter(|f| f.0.ends_with("-map.svg")) {
        let all = elements(svg);
        let text = all
            .iter()
            .find(|e| e.tag == "text" && e.text == "sweep grid points")
            .unwrap();
        let ty = text.num("y") + 0.5 * text.num("font-size");
        let look = |e: &Element| {
            let mut a = e.attrs.clone();
            a.remove("cx");
            a.remove("cy");
            a
        };
        let circles: Vec<&Element> = all.iter().filter(|e| e.tag == "circle").collect();
        let (legend, map): (Vec<&Element>, Vec<&Element>) = circles.iter().partition(|c| {
            (c.num("cy") - ty).abs() <= 4.0 && c.num("cx") < text.num("x") && c.num("cx") > text.num("x") - 30.0
        });
        assert!(!legend.is_empty() && map.len() >= 4, "{name}");
        let legend_looks: Vec<_> = legend.iter().map(|c| look(c)).collect();
        let map_looks: std::collections::BTreeSet<_> = map.iter().map(|c| look(c)).collect();
        assert_eq!(
            legend_looks.iter().cloned().collect::<std::collections::BTreeSet<_>>(),
            map_looks,
            "{name}: legend dot {legend_looks:?} against map dots {map_looks:?}"
        );
    }
}

/// The centre and the extent of the design's blue cross.
fn cross(all: &[Element]) -> ((f64, f64), (f64, f64, f64, f64)) {
    let arms: Vec<&Element> = all
        .iter()
        .filter(|e| e.tag == "line" && e.attr("stroke") == "#0000FF" && e.attr("stroke-width") == "3")
        .collect();
    // The larger cross is on the plot, the smaller in the legend.
    let size = |e: &Element| (e.num("x2") - e.num("x1")).abs();
    let big = arms.iter().map(|e| size(e)).fold(0.0, f64::max);
    let arms: Vec<&&Element> = arms.iter().filter(|e| size(e) == big).collect();
    assert_eq!(arms.len(), 2);
    let xs: Vec<f64> = arms.iter().flat_map(|e| [e.num("x1"), e.num("x2")]).collect();
    let ys: Vec<f64> = arms.iter().flat_map(|e| [e.num("y1"), e.num("y2")]).collect();
    let lo_hi = |v: &[f64]| {
        (
            v.iter().copied().fold(f64::MAX, f64::min),
            v.iter().copied().fold(f64::MIN, f64::max),
        )
    };
    let ((x0, x1), (y0, y1)) = (lo_hi(&xs), lo_hi(&ys));
    ((0.5 * (x0 + x1), 0.5 * (y0 + y1)), (x0, y0, x1, y1))
}

#[test]
fn the_design_cross_lies_inside_a_map_whose_range_starts_at_the_design() {
    let design = Problem::load(&problem("guideline-report.toml"), &[]).unwrap();
    for (name, x_path) in [
        ("report/map-mu-damping_ratio.svg", "friction.mu"),
        ("report/map-drive_velocity-damping_ratio.svg", "system.drive_velocity"),
    ] {
        let all = elements(figure(name));
        let fr = frame(&all, 0);
        let ((cx, cy), (x0, y0, x1, y1)) = cross(&all);
        assert!(
            x0 > fr.0 && x1 < fr.2 && y0 > fr.1 && y1 < fr.3,
            "{name}: cross {:?} against frame {fr:?}",
            (x0, y0, x1, y1)
        );
        // And where the design is: its values through the axes' tick labels.
        let x = Field::from_path(x_path, "test").unwrap().value_in(design.design(), 0.0);
        let y = design.design().damping_ratio();
        let (tx, ty) = (x_transform(&all, fr), y_transform(&all, fr));
        assert!((cx - tx(x)).abs() <= 1.5 && (cy - ty(y)).abs() <= 1.5, "{name}");
        // The range starts at the design's value: the cells begin right of the cross's centre.
        let cells_left = all
            .iter()
            .filter(|e| e.tag == "path")
            .flat_map(|e| {
                e.attr("d")
                    .split('M')
                    .filter(|s| !s.is_empty())
                    .map(|s| s.split(' ').next().unwrap().parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .fold(f64::MAX, f64::min);
        assert!(
            (cells_left - cx).abs() <= 1.5,
            "{name}: the map starts at {cells_left}, the design at {cx}"
        );
    }
    // The universal chart's legend leaves the cross alone.
    for name in [
        "chart/universal-chart.svg",
        "report/universal-chart.svg",
        "slideway/universal-chart.svg",
    ] {
        let all = elements(figure(name));
        let (_, (x0, y0, x1, y1)) = cross(&all);
        let boxes = all
            .iter()
            .filter(|e| e.tag == "rect" && e.attr("fill") == "#FFFFFF" && e.attr("opacity") == "0.9");
        for b in boxes {
            let (bx0, by0) = (b.num("x"), b.num("y"));
            let (bx1, by1) = (bx0 + b.num("width"), by0 + b.num("height"));
            assert!(
                x1 < bx0 || x0 > bx1 || y1 < by0 || y0 > by1,
                "{name}: the legend covers the design"
            );
        }
    }
}

#[test]
fn trends_mark_the_current_design() {
    for (report, file) in [
        ("report", "guideline-report.toml"),
        ("slideway", "guideline-slideway.toml"),
    ] {
        let design = Problem::load(&problem(file), &[]).unwrap();
        let trends: Vec<&(String, String)> = figures()
            .iter()
            .filter(|f| f.0.starts_with(&format!("{report}/trend-")))
            .collect();
        assert_eq!(trends.len(), 4);
        for (name, svg) in trends {
            let all = elements(svg);
            let path = all
                .iter()
                .find(|e| e.tag == "text" && e.text.starts_with("sticking time and frequency against "))
                .unwrap()
                .text
                .trim_start_matches("sticking time and frequency against ")
                .to_string();
            let value = Field::from_path(&path, "test").unwrap().value_in(design.design(), 0.0);
            for panel in 0..2 {
                let fr = frame(&all, panel);
                let tx = x_transform(&all, fr);
                let marker = all
                    .iter()
                    .filter(|e| e.tag == "polyline" && e.attr("stroke") == "#0000FF")
                    .map(|e| e.points())
                    .find(|p| p.len() == 2 && p[0].0 == p[1].0 && p[0].1 >= fr.1 - 1.0 && p[1].1 <= fr.3 + 1.0)
                    .unwrap_or_else(|| panic!("{name}: no design line in panel {panel}"));
                assert!(
                    marker[0].0 > fr.0 && marker[0].0 < fr.2,
                    "{name}: the design line on the axis"
                );
                assert!(
                    (marker[0].0 - tx(value)).abs() <= 1.5,
                    "{name}: design {value} drawn at {}",
                    marker[0].0
                );
            }
            let label = format!("current design at {value:.4}");
            assert_eq!(
                all.iter().filter(|e| e.tag == "text" && e.text == label).count(),
                2,
                "{name}: {label}"
            );
        }
    }
}

/// Width of a text by a sans-serif font's widest usual glyphs: 0.62 em.
fn text_extent(e: &Element) -> (f64, f64) {
    let w = 0.62 * e.num("font-size") * e.text.chars().count() as f64;
    let x = e.num("x");
    match e.attr("text-anchor") {
        "middle" => (x - 0.5 * w, x + 0.5 * w),
        "end" => (x - w, x),
        _ => (x, x + w),
    }
}

#[test]
fn no_text_runs_off_a_figure_and_none_is_below_9_pt_at_a4_width() {
    for (name, svg) in figures() {
        let all = elements(svg);
        let (width, _) = svg_size(&all);
        // 9 pt = 3.175 mm on a 170 mm text width.
        let smallest = 9.0 * 25.4 / 72.0 / 170.0 * width;
        for t in all.iter().filter(|e| e.tag == "text") {
            let size = t.num("font-size");
            assert!(
                size >= smallest,
                "{name}: '{}' at {size:.1} px, under 9 pt at A4 width (≥ {smallest:.1} px)",
                t.text
            );
            if !t.attr("transform").is_empty() {
                continue; // rotated axis titles, centred on their axis
            }
            let (left, right) = text_extent(t);
            assert!(
                left >= 0.0 && right <= width,
                "{name}: '{}' spans {left:.0}..{right:.0} of {width}",
                t.text
            );
        }
    }
}

#[test]
fn the_printed_report_keeps_figures_and_the_claims_table_whole() {
    let dir = common::tempdir().unwrap();
    let out = dir.path().join("r");
    run(
        &[
            "report",
            &problem("guideline-report.toml").to_string_lossy(),
            "--out",
            &out.to_string_lossy(),
        ],
        &out,
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<table class=\"claims\">"));
    let print = &html[html.find("@media print").expect("print rules")..];
    let print = &print[..print.find("</style>").unwrap()];
    assert!(
        print.contains("table.claims") && print.contains("break-inside:avoid"),
        "{print}"
    );
    assert!(
        print.contains("figure svg{width:100%"),
        "figures at the text width: {print}"
    );
}

#[test]
fn figures_differing_only_in_fixed_write_distinct_files() {
    let text = format!(
        "{SEED}[sweep]\nfriction.static_ratio = [1.1, 1.8]\nsystem.damping_ratio = [0.0, 0.6]\nfriction.mu = [0.1, 0.3]\n\
         [[figure]]\nx = \"friction.static_ratio\"\ny = \"system.damping_ratio\"\nfixed.friction.mu = 0.1\n\
         [[figure]]\nx = \"friction.static_ratio\"\ny = \"system.damping_ratio\"\nfixed.friction.mu = 0.3\n"
    );
    let dir = common::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out = run_on(&text, &["sweep", "--plot", "--out", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr_of(&out));
    let read = |name: &str| std::fs::read_to_string(out_dir.join(name)).unwrap();
    for kind in ["surface", "map"] {
        let first = read(&format!("sticking_time-static_ratio-damping_ratio-{kind}.svg"));
        let second = read(&format!("sticking_time-static_ratio-damping_ratio-figure2-{kind}.svg"));
        assert!(first.contains("friction.mu = 0.1") && second.contains("friction.mu = 0.3"));
    }
}
