//! Writing figures to files: what comes out, and what is refused.

use std::path::{Path, PathBuf};

use pursuit_plot::{
    Figure, Marker, Panel, PlotError, Point, Series, pixel_size, svg_string, write_both, write_png,
    write_svg,
};

/// A fresh folder of its own for each test, under the system's temporary folder.
fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pursuit-plot-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn line(label: &str, points: &[(f64, f64, f64)]) -> Series {
    let points = points.iter().map(|&(x, y, ci)| Point::new(x, y, ci));
    Series::new(label, points.collect())
}

fn figure() -> Figure {
    let panel = |title: &str, scale: f64| {
        let mut panel = Panel::new(
            title,
            vec![
                line(
                    "alpha",
                    &[(1.0, 10.0 * scale, 1.0), (2.0, 14.0 * scale, 2.0)],
                ),
                line("beta", &[(1.0, 5.0 * scale, 0.5), (2.0, 7.0 * scale, 0.0)]),
            ],
        );
        panel.markers.push(Marker::new("best", 2.0, 7.0 * scale));
        panel
    };
    Figure {
        title: "Test figure".into(),
        x_label: "flies".into(),
        y_label: "episode length".into(),
        panels: vec![panel("left panel", 1.0), panel("right panel", 3.0)],
        ..Figure::default()
    }
}

/// The texts of an SVG's `<text>` elements, trimmed.
fn texts(svg: &str) -> Vec<&str> {
    svg.split("<text")
        .skip(1)
        .map(|t| {
            let body = &t[t.find('>').unwrap() + 1..];
            body[..body.find("</text>").unwrap()].trim()
        })
        .collect()
}

fn count(svg: &str, text: &str) -> usize {
    texts(svg).iter().filter(|t| **t == text).count()
}

/// The width and height a PNG file declares in its IHDR chunk.
fn png_dimensions(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(
        &bytes[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        path.display()
    );
    assert_eq!(&bytes[12..16], b"IHDR");
    let word = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    (word(16), word(20))
}

#[test]
fn write_both_writes_an_svg_and_a_png_of_the_planned_size() {
    let dir = scratch("both");
    let f = figure();
    write_both(&f, &dir.join("fig.v2")).unwrap();
    let (svg, png) = (dir.join("fig.v2.svg"), dir.join("fig.v2.png"));
    assert!(std::fs::metadata(&svg).unwrap().len() > 1000);
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    let size = pixel_size(&f).unwrap();
    assert_eq!(png_dimensions(&png), size);
    assert_eq!(size.0, 2 * f.panel_size.0);
    assert!(size.1 > f.panel_size.1);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains(&format!("width=\"{}\" height=\"{}\"", size.0, size.1)));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn svg_names_every_series_axis_panel_and_marker_as_text() {
    let svg = svg_string(&figure()).unwrap();
    for text in [
        "Test figure",
        "alpha",
        "beta",
        "best",
        "left panel",
        "right panel",
    ] {
        assert_eq!(count(&svg, text), 1, "{text:?} in {:?}", texts(&svg));
    }
    // One row of two panels: both show the x label, only the first the y label.
    assert_eq!(count(&svg, "flies"), 2);
    assert_eq!(count(&svg, "episode length"), 1);
    assert_eq!(count(&svg, ""), 0, "no empty text elements");
    assert!(svg.contains("font-family=\"DejaVu Sans, sans-serif\""));
}

#[test]
fn legend_names_each_label_once_however_many_panels_use_it() {
    let svg = svg_string(&figure()).unwrap();
    assert_eq!(count(&svg, "alpha"), 1);
    assert_eq!(count(&svg, "best"), 1);
}

#[test]
fn svg_escapes_markup_in_labels() {
    let mut f = figure();
    f.panels[0].series[0].label = "a<b & c".into();
    let svg = svg_string(&f).unwrap();
    assert_eq!(count(&svg, "a&lt;b &amp; c"), 1);
}

#[test]
fn same_figure_same_bytes() {
    let dir = scratch("same");
    let f = figure();
    write_both(&f, &dir.join("a")).unwrap();
    write_both(&f, &dir.join("b")).unwrap();
    for ext in ["svg", "png"] {
        let read = |stem: &str| std::fs::read(dir.join(format!("{stem}.{ext}"))).unwrap();
        assert!(read("a") == read("b"), "{ext} differs between two runs");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn grid_grows_by_rows_of_columns() {
    let dir = scratch("grid");
    let mut f = figure();
    f.columns = 3;
    f.panel_size = (300, 250);
    f.panels = std::iter::repeat_n(f.panels[0].clone(), 5).collect();
    write_png(&f, &dir.join("grid.png")).unwrap();
    let (w, h) = png_dimensions(&dir.join("grid.png"));
    assert_eq!(w, 900);
    assert!(h > 500 && h < 650, "height {h}");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn log_scale_draws_values_spanning_decades_and_non_positive_edges() {
    let mut f = figure();
    f.log_y = true;
    f.panels[0].series[0] = line("alpha", &[(1.0, 0.001, 0.002), (2.0, 1000.0, 10.0)]);
    f.panels[0].series[1] = line("beta", &[(1.0, 0.0, 0.0), (2.0, 5.0, 1.0)]);
    let svg = svg_string(&f).unwrap();
    for tick in ["0.001", "1", "1000"] {
        assert!(
            count(&svg, tick) >= 1,
            "no tick {tick} in {:?}",
            texts(&svg)
        );
    }
}

#[test]
fn single_points_and_marker_only_panels_draw() {
    let mut f = figure();
    f.panels[0].series = vec![line("alpha", &[(3.0, 2.0, 1.0)])];
    f.panels[1].series.clear();
    let svg = svg_string(&f).unwrap();
    // One legend entry each, and both panels titled.
    for label in ["alpha", "best", "left panel", "right panel"] {
        assert_eq!(count(&svg, label), 1, "{label}");
    }
    // The single point is drawn (a dot), and the panel without series draws
    // its markers: a second one there adds its two polygons (halo and core).
    let tags = |svg: &str, tag: &str| svg.matches(tag).count();
    let mut without_point = f.clone();
    without_point.panels[0].series[0].points.clear();
    let other = svg_string(&without_point).unwrap();
    assert_eq!(tags(&svg, "<circle"), tags(&other, "<circle") + 1);
    let mut two_markers = f.clone();
    two_markers.panels[1]
        .markers
        .push(Marker::new("best", 2.5, 22.0));
    let other = svg_string(&two_markers).unwrap();
    assert_eq!(tags(&other, "<polygon"), tags(&svg, "<polygon") + 2);
}

#[test]
fn untitled_figure_with_fewer_panels_than_columns_is_one_panel_wide() {
    let mut f = figure();
    f.title.clear();
    f.x_label.clear();
    f.y_label.clear();
    f.columns = 3;
    f.panels.truncate(1);
    let (w, h) = pixel_size(&f).unwrap();
    assert_eq!(w, f.panel_size.0);
    assert!(h > f.panel_size.1 && h < f.panel_size.1 + 60, "height {h}");
    let svg = svg_string(&f).unwrap();
    assert_eq!(count(&svg, "flies"), 0);
}

/// The shape of figure the experiments draw: four panels of four series over ten x values, on
/// linear and logarithmic y axes.
#[test]
fn representative_grid_writes_in_both_scales() {
    let dir = scratch("grid4");
    let methods = ["random", "closest", "hungarian-greedy", "rollout"];
    let panels: Vec<Panel> = (1..=4)
        .map(|spiders| {
            let series = methods.iter().enumerate().map(|(m, label)| {
                let points = (1..=10).map(|flies| {
                    let y = 20.0 + 380.0 * flies as f64 / (10.0 * (spiders + m) as f64);
                    Point::new(flies as f64, y, 0.08 * y)
                });
                Series::new(*label, points.collect())
            });
            Panel::new(format!("{spiders} spiders"), series.collect())
        })
        .collect();
    let mut f = Figure {
        title: "Mean episode length".into(),
        x_label: "flies".into(),
        y_label: "steps".into(),
        panels,
        ..Figure::default()
    };
    for (stem, log_y) in [("linear", false), ("log", true)] {
        f.log_y = log_y;
        write_both(&f, &dir.join(stem)).unwrap();
        let (w, h) = png_dimensions(&dir.join(format!("{stem}.png")));
        assert_eq!((w, h), pixel_size(&f).unwrap());
        assert_eq!(w, 2 * f.panel_size.0);
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        for label in methods.iter().chain(&["1 spiders", "4 spiders"]) {
            assert_eq!(count(&svg, label), 1, "{label}");
        }
        let ticks: Vec<String> = (1..=10).map(|x| x.to_string()).collect();
        assert!(ticks.iter().all(|t| count(&svg, t) >= 1), "x ticks 1..=10");
    }
    std::fs::remove_dir_all(dir).unwrap();
}

fn error_of(f: &Figure) -> PlotError {
    svg_string(f).expect_err("the figure should be refused")
}

#[test]
fn empty_figure_is_refused() {
    let f = Figure {
        title: "nothing".into(),
        ..Figure::default()
    };
    let e = error_of(&f);
    assert!(matches!(e, PlotError::Empty { .. }), "{e:?}");
    assert_eq!(e.to_string(), "figure \"nothing\" has no panels to draw");
    assert!(matches!(pixel_size(&f), Err(PlotError::Empty { .. })));
}

#[test]
fn panel_without_data_is_refused() {
    let mut f = figure();
    f.panels[1].series.clear();
    f.panels[1].markers.clear();
    let e = error_of(&f);
    assert!(
        matches!(e, PlotError::EmptyPanel { ref panel } if panel == "right panel"),
        "{e:?}"
    );
}

#[test]
fn nan_and_infinite_values_are_refused_with_where_they_are() {
    let mut f = figure();
    f.panels[1].series[1].points[1].y = f64::NAN;
    let e = error_of(&f);
    assert!(
        matches!(e, PlotError::NotFinite { field: "y", .. }),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "panel \"right panel\", series \"beta\", point 1: y is NaN, but every value must be finite"
    );

    let mut f = figure();
    f.panels[0].series[0].points[0].above = f64::INFINITY;
    assert!(matches!(
        error_of(&f),
        PlotError::NotFinite { field: "above", .. }
    ));

    let mut f = figure();
    f.panels[0].markers[0].x = f64::NAN;
    assert!(matches!(
        error_of(&f),
        PlotError::NotFinite { field: "x", .. }
    ));
}

#[test]
fn negative_ci_is_refused() {
    let mut f = figure();
    f.panels[0].series[0].points[0].below = -1.0;
    assert!(matches!(
        error_of(&f),
        PlotError::NegativeCi { value: -1.0, .. }
    ));
}

#[test]
fn log_scale_without_a_positive_value_is_refused() {
    let mut f = figure();
    f.log_y = true;
    f.panels[1].series = vec![line("alpha", &[(1.0, 0.0, 0.0), (2.0, -1.0, 0.0)])];
    f.panels[1].markers.clear();
    let e = error_of(&f);
    assert!(matches!(e, PlotError::NoPositiveValue { ref panel } if panel == "right panel"));
}

#[test]
fn impossible_layouts_are_refused() {
    let mut f = figure();
    f.columns = 0;
    assert!(error_of(&f).to_string().contains("columns is 0"));
    let mut f = figure();
    f.panel_size = (20, 20);
    assert!(error_of(&f).to_string().contains("panel_size 20x20"));
}

#[test]
fn unwritable_paths_are_io_errors_naming_the_path() {
    let dir = scratch("io");
    let missing = dir.join("no such folder");
    for result in [
        write_svg(&figure(), &missing.join("f.svg")),
        write_png(&figure(), &missing.join("f.png")),
        write_both(&figure(), &missing.join("f")),
    ] {
        let e = result.expect_err("writing into a missing folder should fail");
        assert!(matches!(e, PlotError::Io { .. }), "{e:?}");
        assert!(e.to_string().contains("no such folder"), "{e}");
    }
    std::fs::remove_dir_all(dir).unwrap();
}
