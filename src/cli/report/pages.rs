//! The HTML pages of the reproduction: one per preset (the result of the figure's seed, as
//! `GET /v1/jobs/{id}/report` shows a job's) and an index linking them.

use trilab::experiments::{ExperimentResult, Preset};
use trilab::io::report_page::{ReportPage, Table, experiment_page};

/// The page of `preset`'s result for `seed`.
pub fn preset_page(preset: &Preset, result: &ExperimentResult, seed: u64) -> String {
    let mut page = experiment_page(result);
    page.title = format!("{}: {}", preset.id, preset.caption);
    page.facts = vec![
        ("preset".to_owned(), preset.id.clone()),
        (
            "paper figure".to_owned(),
            if preset.paper {
                format!("Fig. {}", preset.figure)
            } else {
                format!("variant of Fig. {}", preset.figure)
            },
        ),
        ("seed".to_owned(), seed.to_string()),
        ("trilab".to_owned(), result.trilab_version.clone()),
    ];
    page.links = vec![
        ("all presets".to_owned(), "index.html".to_owned()),
        (
            "the claims, judged over every seed".to_owned(),
            "../reproduction.md".to_owned(),
        ),
        (
            "the measured claims (JSON)".to_owned(),
            "claims.json".to_owned(),
        ),
        ("every preset's tables".to_owned(), "results.md".to_owned()),
    ];
    page.render()
}

/// The index of the preset pages.
pub fn index_page(presets: &[Preset]) -> String {
    let rows = presets
        .iter()
        .map(|p| {
            vec![
                p.id.clone(),
                p.figure.to_string(),
                if p.paper { "paper" } else { "variant" }.to_owned(),
                p.caption.clone(),
            ]
        })
        .collect();
    ReportPage {
        title: "trilab reproduction: every preset".to_owned(),
        subtitle: "One page per preset: its figures with captions, the statistics of every \
                   series and each method's verdict against mid-point, for the seed of the \
                   committed figures."
            .to_owned(),
        links: presets
            .iter()
            .map(|p| {
                (
                    format!("{} (Fig. {})", p.id, p.figure),
                    format!("{}.html", p.id),
                )
            })
            .collect(),
        tables: vec![Table {
            caption: "Presets".to_owned(),
            header: ["preset", "figure", "kind", "caption"]
                .map(str::to_owned)
                .to_vec(),
            rows,
        }],
        ..ReportPage::default()
    }
    .render()
}
