//! `GET /v1/jobs/{id}/report`: a self-contained HTML page per job.

use serde_json::Value;

use crate::common::app::{Store, TestApp, problem};
use crate::common::bodies::two_view_request;

crate::on_each_store!(
    an_experiment_report_has_its_figures_tables_and_spec_and_nothing_from_elsewhere,
    a_triangulation_report_counts_points_by_status,
    the_report_of_an_unknown_job_is_404,
);

async fn submitted(response: reqwest::Response) -> String {
    assert_eq!(response.status(), 202);
    let job: Value = response.json().await.unwrap();
    job["id"].as_str().unwrap().to_owned()
}

async fn report(app: &TestApp, id: &str) -> String {
    let response = app
        .request(reqwest::Method::GET, &format!("/v1/jobs/{id}/report"), None)
        .await;
    assert_eq!(response.status(), 200);
    let headers = response.headers().clone();
    assert_eq!(headers["content-type"], "text/html; charset=utf-8");
    let csp = headers["content-security-policy"].to_str().unwrap();
    assert!(csp.starts_with("default-src 'none'"), "{csp}");
    response.text().await.unwrap()
}

/// Every `src=` and `href=` of the page, which must all stay on this server.
fn references(html: &str) -> Vec<String> {
    let mut found = Vec::new();
    for attribute in ["src=\"", "href=\""] {
        for (at, _) in html.match_indices(attribute) {
            let rest = &html[at + attribute.len()..];
            found.push(rest[..rest.find('"').unwrap()].to_owned());
        }
    }
    found
}

async fn an_experiment_report_has_its_figures_tables_and_spec_and_nothing_from_elsewhere(
    store: Store,
) {
    let app = TestApp::spawn(store).await;
    let body = serde_json::json!({"preset": "fig3-position", "trials": 20});
    let id = submitted(app.post_experiments(&body).await).await;
    let queued = report(&app, &id).await;
    assert!(queued.contains("<h1>trilab experiment job"), "{queued}");
    let job = app.wait_until_finished(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let html = report(&app, &id).await;
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(!html.contains("<script"), "no script");
    let figures: Vec<Value> = app.get_job_figures(&id).await.json().await.unwrap();
    assert!(!figures.is_empty());
    for figure in &figures {
        let name = figure["name"].as_str().unwrap();
        assert!(
            html.contains(&format!("<figure id=\"figure-{name}\">")),
            "{name}"
        );
    }
    assert_eq!(html.matches("<svg").count(), figures.len());
    assert!(html.contains("Against midpoint"), "the verdict table");
    assert!(html.contains("<th scope=\"col\">median</th>"));
    assert!(html.contains("<h2>Specification</h2>"));
    assert!(html.contains(&format!("<td>{id}</td>")));
    assert!(html.contains("<th scope=\"row\">ran for</th>"));
    for reference in references(&html) {
        assert!(
            reference.starts_with(&format!("/v1/jobs/{id}")),
            "a reference off this job: {reference}"
        );
    }
}

async fn a_triangulation_report_counts_points_by_status(store: Store) {
    let app = TestApp::spawn(store).await;
    let id = submitted(app.post_triangulations(&two_view_request(12)).await).await;
    app.wait_until_finished(&id).await;
    let html = report(&app, &id).await;
    assert!(html.contains("<caption>Points by status and reprojection error (px) per method"));
    let result: Value = app.get_job_result(&id).await.json().await.unwrap();
    for method in result["results"].as_array().unwrap() {
        let name = method["method"].as_str().unwrap();
        let points = method["summary"]["points"].as_u64().unwrap();
        assert!(
            html.contains(&format!("<tr><td>{name}</td><td>{points}</td>")),
            "{name}"
        );
    }
    assert!(
        html.contains("&quot;... 7 more&quot;"),
        "the 12 points of the input are abridged"
    );
}

async fn the_report_of_an_unknown_job_is_404(store: Store) {
    let app = TestApp::spawn(store).await;
    let response = app
        .request(
            reqwest::Method::GET,
            "/v1/jobs/3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11/report",
            None,
        )
        .await;
    problem(response, 404).await;
}
