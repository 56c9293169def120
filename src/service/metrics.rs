//! Prometheus metrics: one process-wide recorder, rendered at `/metrics`.

use metrics_exporter_prometheus::{Matcher, PrometheusBuilder, PrometheusHandle};
use std::sync::OnceLock;

static HANDLE: OnceLock<PrometheusHandle> = OnceLock::new();

/// Latency buckets in seconds, from 0.5 ms to 5 s.
const LATENCY_BUCKETS_S: &[f64] = &[
    0.0005, 0.001, 0.0025, 0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0,
];

/// The handle of the process-wide recorder, installing it on first use. Several servers in one
/// process (as in the tests) share it.
pub fn prometheus() -> PrometheusHandle {
    HANDLE
        .get_or_init(|| {
            let builder = PrometheusBuilder::new()
                .set_buckets_for_metric(Matcher::Suffix("_seconds".into()), LATENCY_BUCKETS_S)
                .unwrap_or_else(|_| PrometheusBuilder::new());
            let recorder = builder.build_recorder();
            let handle = recorder.handle();
            if metrics::set_global_recorder(recorder).is_err() {
                tracing::warn!("a metrics recorder was already installed; /metrics will be empty");
            }
            describe();
            handle
        })
        .clone()
}

fn describe() {
    metrics::describe_counter!(
        "dikslam_frames_total",
        "Frames processed, by outcome (accepted or refused)"
    );
    metrics::describe_counter!(
        "dikslam_refusals_total",
        "Requests refused, by problem type"
    );
    metrics::describe_histogram!(
        "dikslam_frame_latency_seconds",
        "Time from receiving a frame request to answering it"
    );
    metrics::describe_histogram!(
        "dikslam_stage_seconds",
        "Time each pipeline stage took on a frame"
    );
    metrics::describe_histogram!(
        "dikslam_queue_wait_seconds",
        "Time a frame waited in its session's queue"
    );
    metrics::describe_gauge!("dikslam_sessions_live", "Sessions with a live engine");
    metrics::describe_gauge!(
        "dikslam_queue_depth",
        "Frames waiting in all session queues"
    );
}
