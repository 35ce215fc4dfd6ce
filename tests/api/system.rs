//! The service's own endpoints: health, readiness, metrics, the method list and the docs page.

use crate::common::app::{Store, TestApp, problem};

crate::on_each_store!(
    health_and_ready_answer_ok,
    ready_reports_an_unwritable_store_as_503,
    metrics_count_requests_by_route_template_and_jobs_by_status,
    methods_list_every_method_with_its_description,
    docs_are_served_without_internet,
);

async fn health_and_ready_answer_ok(store: Store) {
    let app = TestApp::spawn(store).await;
    let health: serde_json::Value = app.get_health().await.json().await.unwrap();
    assert_eq!(health["status"], "ok");
    assert_eq!(app.get_ready().await.status(), 200);
}

async fn ready_reports_an_unwritable_store_as_503(store: Store) {
    let app = TestApp::spawn(store).await;
    app.break_store().await;
    let body = problem(app.get_ready().await, 503).await;
    assert_eq!(body["detail"], "job store is not writable");
    assert_eq!(
        app.get_health().await.status(),
        200,
        "liveness is unaffected"
    );
}

async fn metrics_count_requests_by_route_template_and_jobs_by_status(store: Store) {
    let app = TestApp::spawn(store).await;
    app.get_health().await;
    app.get_job("3f8e1f2a-7c55-4a53-9a53-2b3f0f8d9c11").await;
    let response = app.get_metrics().await;
    assert!(
        response.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/plain")
    );
    let text = response.text().await.unwrap();
    assert!(
        text.contains(r#"trilab_http_requests_total{method="GET",route="/health",status="200"} 1"#),
        "{text}"
    );
    assert!(
        text.contains(r#"route="/v1/jobs/{id}",status="404"} 1"#),
        "{text}"
    );
    assert!(text.contains(r#"trilab_jobs{status="queued"} 0"#));
}

async fn methods_list_every_method_with_its_description(store: Store) {
    let app = TestApp::spawn(store).await;
    let methods: Vec<serde_json::Value> = app.get_methods().await.json().await.unwrap();
    assert_eq!(methods.len(), trilab::triangulation::Method::ALL.len());
    let midpoint = methods.iter().find(|m| m["id"] == "midpoint").unwrap();
    assert_eq!(midpoint["views"], serde_json::json!({"at_least": 2}));
    for field in ["name", "cost", "reference"] {
        assert!(
            midpoint[field].as_str().is_some_and(|s| !s.is_empty()),
            "{field}"
        );
    }
}

async fn docs_are_served_without_internet(store: Store) {
    let app = TestApp::spawn(store).await;
    let response = app.get_docs().await;
    assert_eq!(response.status(), 200);
    assert!(response.text().await.unwrap().contains("swagger"));
}
