//! The figures of every preset kind, drawn from small runs: each SVG parses (usvg, as the
//! PNG rasteriser reads it), each PNG decodes at twice the SVG's size, each figure has a
//! caption, and the sensitivity figure has its comparison panels with the legend beside
//! the data.

use resvg::{tiny_skia, usvg};
use trilab::experiments::figures::{Figure, PNG_SCALE, figure_png};
use trilab::experiments::{ExperimentSpec, NoProgress, SpecOverrides, figures, presets, run};

/// The figures of a preset run with `trials` trials (runs).
fn drawn(id: &str, trials: usize) -> (ExperimentSpec, Vec<Figure>) {
    let preset = presets()
        .into_iter()
        .find(|p| p.id == id)
        .expect("a preset");
    let spec = preset
        .spec
        .with_overrides(&SpecOverrides {
            trials: Some(trials),
            ..SpecOverrides::default()
        })
        .expect("a valid spec");
    let result = run(&spec, &NoProgress).expect("the run succeeds");
    (spec, figures(&result))
}

/// Every text of an SVG, with its x coordinate.
fn texts(svg: &str) -> Vec<(f64, String)> {
    let document = roxmltree::Document::parse(svg).expect("well-formed XML");
    document
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            let x = n.attribute("x").and_then(|x| x.parse().ok()).unwrap_or(0.0);
            (x, n.text().unwrap_or_default().trim().to_owned())
        })
        .collect()
}

fn check_parses_and_rasterise(id: &str, figure: &Figure) {
    let tree = usvg::Tree::from_str(&figure.svg, &usvg::Options::default(), &Default::default())
        .unwrap_or_else(|e| panic!("{id}/{}: usvg cannot parse it: {e}", figure.name));
    let png = figure_png(&figure.svg).unwrap_or_else(|e| panic!("{id}/{}: {e}", figure.name));
    let pixmap = tiny_skia::Pixmap::decode_png(&png).expect("the png decodes");
    let size = tree.size();
    assert_eq!(
        (pixmap.width(), pixmap.height()),
        (
            (size.width() * PNG_SCALE).round() as u32,
            (size.height() * PNG_SCALE).round() as u32
        ),
        "{id}/{}",
        figure.name
    );
    let sentence = figure.caption.trim();
    assert!(
        sentence.len() > 20 && sentence.ends_with('.') && !figure.caption.contains('\n'),
        "{id}/{}: caption {:?}",
        figure.name,
        figure.caption
    );
}

#[test]
fn the_figures_of_every_preset_kind_parse_rasterise_and_have_a_caption() {
    let ids = [
        "fig3-position",
        "fig7-two-camera-runs",
        "fig12-fountain-pairs",
        "fig14-herz-jesus-three-view-summary",
    ];
    let mut names = Vec::new();
    for id in ids {
        let (_, figures) = drawn(id, 4);
        assert!(!figures.is_empty(), "{id}");
        for figure in &figures {
            check_parses_and_rasterise(id, figure);
            names.push(figure.name.clone());
        }
    }
    for name in [
        "sensitivity",
        "scene",
        "runs",
        "summary",
        "real_subsets",
        "real_summary",
    ] {
        assert!(
            names.iter().any(|n| n == name),
            "no {name} figure among {names:?}"
        );
    }
}

#[test]
fn the_sensitivity_figure_compares_with_the_reference_beside_the_absolute_errors() {
    let (spec, figures) = drawn("fig3-position", 12);
    let ExperimentSpec::Sensitivity(sensitivity) = &spec else {
        panic!("a sensitivity preset")
    };
    let figure = figures.iter().find(|f| f.name == "sensitivity").unwrap();
    let texts = texts(&figure.svg);
    let has = |wanted: &str| texts.iter().any(|(_, t)| t == wanted);
    for configuration in ["conf1", "conf2", "conf3"] {
        assert!(
            has(&format!("error relative to midpoint, {configuration}")),
            "{texts:?}"
        );
        assert!(
            has(&format!("mean position error, {configuration}")),
            "{texts:?}"
        );
    }
    assert!(
        has("(e - e_midpoint) / mean of both (%), 95 % CI"),
        "{texts:?}"
    );
    // A spec changed from the preset's is titled by its kind.
    assert!(has("sensitivity: position error"), "{texts:?}");
    // The legend (one text per method) lies right of every data curve (a polyline of more
    // than two points; the legend swatches have two).
    let document = roxmltree::Document::parse(&figure.svg).unwrap();
    let data_right = document
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .filter_map(|n| n.attribute("points"))
        .filter(|points| points.split_whitespace().count() > 2)
        .flat_map(|points| {
            points
                .split_whitespace()
                .map(|p| p.split(',').next().unwrap().parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(data_right.is_finite());
    for method in &sensitivity.methods {
        let (x, _) = texts
            .iter()
            .find(|(_, t)| t == method)
            .unwrap_or_else(|| panic!("no legend entry {method}"));
        assert!(
            *x > data_right,
            "legend entry {method} at x = {x}, data up to {data_right}"
        );
    }
    // The caption states the pooled verdict of each method against midpoint.
    for method in sensitivity.methods.iter().filter(|m| *m != "midpoint") {
        assert!(
            figure.caption.contains(&format!("midpoint vs {method}: ")),
            "{}",
            figure.caption
        );
    }
}

#[test]
fn a_spec_chooses_the_reference_method() {
    let preset = presets()
        .into_iter()
        .find(|p| p.id == "fig3-position")
        .unwrap();
    let ExperimentSpec::Sensitivity(mut spec) = preset.spec else {
        panic!("a sensitivity preset")
    };
    spec.trials = 6;
    spec.levels = vec![1.0, 2.0];
    spec.reference_method = Some("l2".to_owned());
    let result = run(&ExperimentSpec::Sensitivity(spec), &NoProgress).unwrap();
    let figure = figures(&result).into_iter().next().unwrap();
    assert!(figure.svg.contains("error relative to l2, conf1"));
    assert!(
        figure.caption.contains("l2 vs midpoint: "),
        "{}",
        figure.caption
    );
}
