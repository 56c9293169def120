//! One actor per live session: a tokio task that owns the engine, takes commands from a bounded
//! queue, runs the engine on the blocking pool, and commits each batch of accepted frames to the
//! store before answering them (an acknowledged frame is a committed frame).

use super::error::ApiError;
use super::maps::keyframe_record;
use super::planning::{self, PlanSlot};
use super::wire::{CameraPoseDto, FrameAck, PoseDto, TimingDto};
use crate::sensors::{Frame, SensorConfig};
use crate::slam::{FrameResult, Session, SlamError, StageSwitches};
use crate::store::{CameraPose, FrameWrite, KeyframeRecord, PoseRecord, SessionId, Store};
use std::sync::Arc;
use std::time::Instant;
use tokio::sync::{broadcast, mpsc, oneshot};

/// A job run on the engine between frames, on the blocking pool.
pub type EngineJob = Box<dyn FnOnce(&mut Session) + Send + 'static>;

enum Command {
    Frame {
        frame: Frame,
        queued: Instant,
        reply: oneshot::Sender<Result<FrameAck, ApiError>>,
    },
    With(EngineJob),
    Close(oneshot::Sender<Session>),
}

/// How a client reaches a live session.
#[derive(Debug)]
pub struct SessionHandle {
    pub id: SessionId,
    pub sensors: SensorConfig,
    tx: mpsc::Sender<Command>,
    stream: broadcast::Sender<Arc<str>>,
    retry_after_s: u32,
    /// The session's path plan, if one is set.
    pub plan: Arc<PlanSlot>,
}

impl SessionHandle {
    /// Starts the actor of a new session whose next frame gets sequence number `next_seq`.
    pub fn spawn(
        id: SessionId,
        session: Session,
        store: Store,
        queue_capacity: usize,
        batch_max_frames: usize,
        retry_after_s: u32,
    ) -> Arc<Self> {
        let (tx, rx) = mpsc::channel(queue_capacity);
        let (stream, _) = broadcast::channel(256);
        let sensors = session.config().sensors;
        let plan = Arc::new(PlanSlot::default());
        let actor = Actor {
            plan: plan.clone(),
            id,
            store,
            rx,
            stream: stream.clone(),
            batch_max_frames,
            next_seq: 0,
            keyframes_stored: 0,
            stored_stages: session.config().stages,
        };
        tokio::spawn(actor.run(session));
        Arc::new(Self {
            id,
            sensors,
            tx,
            stream,
            retry_after_s,
            plan,
        })
    }

    /// Queues a frame and waits for its answer; refuses at once with 429 if the queue is full.
    pub async fn submit(&self, frame: Frame) -> Result<FrameAck, ApiError> {
        let (reply, answer) = oneshot::channel();
        let cmd = Command::Frame {
            frame,
            queued: Instant::now(),
            reply,
        };
        match self.tx.try_send(cmd) {
            Ok(()) => metrics::gauge!("dikslam_queue_depth").increment(1.0),
            Err(mpsc::error::TrySendError::Full(_)) => {
                return Err(ApiError::Busy {
                    detail: format!("session {} has a full frame queue", self.id),
                    retry_after_s: self.retry_after_s,
                });
            }
            Err(mpsc::error::TrySendError::Closed(_)) => return Err(self.gone()),
        }
        answer.await.map_err(|_| self.gone())?
    }

    /// Runs `job` on the engine after the frames already queued, and returns its result.
    pub async fn with<R: Send + 'static>(
        &self,
        job: impl FnOnce(&mut Session) -> R + Send + 'static,
    ) -> Result<R, ApiError> {
        let (reply, answer) = oneshot::channel();
        let boxed: EngineJob = Box::new(move |s| {
            let _ = reply.send(job(s));
        });
        self.tx
            .send(Command::With(boxed))
            .await
            .map_err(|_| self.gone())?;
        answer.await.map_err(|_| self.gone())
    }

    /// Stops the actor after the frames already queued and hands back the engine.
    pub async fn close(&self) -> Result<Session, ApiError> {
        let (reply, answer) = oneshot::channel();
        self.tx
            .send(Command::Close(reply))
            .await
            .map_err(|_| self.gone())?;
        answer.await.map_err(|_| self.gone())
    }

    /// A receiver of the session's live stream (JSON text messages).
    pub fn subscribe(&self) -> broadcast::Receiver<Arc<str>> {
        self.stream.subscribe()
    }

    fn gone(&self) -> ApiError {
        ApiError::SessionNotLive(format!("session {} has stopped", self.id))
    }
}

struct Actor {
    id: SessionId,
    store: Store,
    rx: mpsc::Receiver<Command>,
    stream: broadcast::Sender<Arc<str>>,
    batch_max_frames: usize,
    next_seq: u64,
    /// How many of the engine's keyframes are already in the store.
    keyframes_stored: usize,
    /// The stages the store's copy of the configuration has; the engine's settle on a first
    /// frame under the `auto` preset, and the store then gets the new configuration.
    stored_stages: StageSwitches,
    plan: Arc<PlanSlot>,
}

struct Job {
    frame: Option<Frame>,
    queued: Instant,
    reply: oneshot::Sender<Result<FrameAck, ApiError>>,
}

impl Actor {
    async fn run(mut self, mut session: Session) {
        let mut pending: Option<Command> = None;
        loop {
            let cmd = match pending.take() {
                Some(c) => c,
                None => match self.rx.recv().await {
                    Some(c) => c,
                    None => break,
                },
            };
            match cmd {
                Command::Frame {
                    frame,
                    queued,
                    reply,
                } => {
                    let mut jobs = vec![Job {
                        frame: Some(frame),
                        queued,
                        reply,
                    }];
                    while jobs.len() < self.batch_max_frames {
                        match self.rx.try_recv() {
                            Ok(Command::Frame {
                                frame,
                                queued,
                                reply,
                            }) => jobs.push(Job {
                                frame: Some(frame),
                                queued,
                                reply,
                            }),
                            Ok(other) => {
                                pending = Some(other);
                                break;
                            }
                            Err(_) => break,
                        }
                    }
                    metrics::gauge!("dikslam_queue_depth").decrement(jobs.len() as f64);
                    match self.process_batch(session, jobs).await {
                        Some(s) => session = s,
                        None => break,
                    }
                }
                Command::With(job) => {
                    match tokio::task::spawn_blocking(move || {
                        job(&mut session);
                        session
                    })
                    .await
                    {
                        Ok(s) => session = s,
                        Err(e) => {
                            tracing::error!(session = %self.id, "engine job failed: {e}");
                            break;
                        }
                    }
                }
                Command::Close(reply) => {
                    let _ = reply.send(session);
                    return;
                }
            }
        }
        self.fail().await;
    }

    /// Runs a batch through the engine, commits the accepted frames, then answers every job.
    /// Returns the engine, or `None` if it or the store failed (the session then stops).
    async fn process_batch(&mut self, session: Session, jobs: Vec<Job>) -> Option<Session> {
        let started = Instant::now();
        let mut stored = self.keyframes_stored;
        let outcome = tokio::task::spawn_blocking(move || {
            let mut session = session;
            let mut jobs = jobs;
            let results: Vec<(Result<FrameResult, SlamError>, Vec<KeyframeRecord>)> = jobs
                .iter_mut()
                .filter_map(|j| j.frame.take())
                .map(|f| {
                    let result = session.process(f);
                    let all = session.keyframes();
                    let new = all[stored.min(all.len())..]
                        .iter()
                        .map(keyframe_record)
                        .collect();
                    stored = all.len();
                    (result, new)
                })
                .collect();
            (session, jobs, results, stored)
        })
        .await;
        let (session, jobs, results, stored) = match outcome {
            Ok(x) => x,
            Err(e) => {
                tracing::error!(session = %self.id, "engine panicked: {e}");
                return None;
            }
        };
        let mut writes = Vec::new();
        let mut answers = Vec::with_capacity(jobs.len());
        self.keyframes_stored = stored;
        for (job, (result, keyframes)) in jobs.into_iter().zip(results) {
            let queue_ms = started.duration_since(job.queued).as_secs_f64() * 1e3;
            metrics::histogram!("dikslam_queue_wait_seconds").record(queue_ms / 1e3);
            match result {
                Ok(r) => {
                    let seq = self.next_seq;
                    self.next_seq += 1;
                    let (mut write, ack) = acknowledge(seq, &r, queue_ms);
                    write.keyframes = keyframes;
                    writes.push(write);
                    answers.push((job.reply, Ok(ack)));
                }
                Err(e) => answers.push((job.reply, Err(ApiError::from(e)))),
            }
        }
        let stages = session.config().stages;
        let config_json = if stages == self.stored_stages {
            None
        } else {
            match serde_json::to_string(session.config()) {
                Ok(json) => Some(json),
                Err(e) => {
                    tracing::error!(session = %self.id, "cannot encode the configuration: {e}");
                    None
                }
            }
        };
        if let Err(e) = self
            .store
            .append_frames(self.id, &writes, config_json.as_deref())
            .await
        {
            tracing::error!(session = %self.id, "cannot commit frames: {e}");
            for (reply, _) in answers {
                let _ = reply.send(Err(ApiError::Internal(e.to_string())));
            }
            return None;
        }
        if config_json.is_some() {
            self.stored_stages = stages;
        }
        for (reply, answer) in answers {
            if let Ok(ack) = &answer {
                self.broadcast(ack);
                for t in &ack.timings {
                    metrics::histogram!("dikslam_stage_seconds", "stage" => t.stage.clone())
                        .record(t.ms / 1e3);
                }
                metrics::counter!("dikslam_frames_total", "outcome" => "accepted").increment(1);
            } else {
                metrics::counter!("dikslam_frames_total", "outcome" => "refused").increment(1);
            }
            let _ = reply.send(answer);
        }
        planning::after_batch(&self.plan, session, &self.stream).await
    }

    fn broadcast(&self, ack: &FrameAck) {
        if self.stream.receiver_count() == 0 {
            return;
        }
        let pose = serde_json::json!({
            "type": "pose", "seq": ack.seq, "stamp": ack.stamp, "pose": ack.pose,
            "status": ack.status,
        });
        let _ = self.stream.send(Arc::from(pose.to_string()));
        for ev in &ack.events {
            let msg = serde_json::json!({"type": "event", "seq": ack.seq, "event": ev});
            let _ = self.stream.send(Arc::from(msg.to_string()));
        }
    }

    /// The engine is gone: the session can no longer take frames; its records stay.
    async fn fail(&mut self) {
        self.rx.close();
        while let Ok(cmd) = self.rx.try_recv() {
            if let Command::Frame { reply, .. } = cmd {
                metrics::gauge!("dikslam_queue_depth").decrement(1.0);
                let _ = reply.send(Err(ApiError::SessionNotLive(format!(
                    "session {} has stopped",
                    self.id
                ))));
            }
        }
        if let Err(e) = self.store.interrupt_session(self.id).await {
            tracing::error!(session = %self.id, "cannot mark session interrupted: {e}");
        }
    }
}

/// The store row and the answer of one accepted frame.
fn acknowledge(seq: u64, r: &FrameResult, queue_ms: f64) -> (FrameWrite, FrameAck) {
    let camera = CameraPose::from_pose3(&r.camera_pose);
    let status = serde_json::to_value(r.status)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_else(|| format!("{:?}", r.status).to_lowercase());
    let events: Vec<serde_json::Value> = r
        .events
        .iter()
        .filter_map(|e| serde_json::to_value(e).ok())
        .collect();
    let write = FrameWrite {
        pose: PoseRecord {
            seq,
            stamp_s: r.stamp,
            pose: r.pose,
            status: status.clone(),
            camera,
        },
        events: events
            .iter()
            .map(|e| {
                let kind = e
                    .get("kind")
                    .and_then(|k| k.as_str())
                    .unwrap_or("event")
                    .to_owned();
                (kind, e.to_string())
            })
            .collect(),
        keyframes: Vec::new(),
    };
    let ack = FrameAck {
        seq,
        stamp: r.stamp,
        pose: PoseDto::from(r.pose),
        camera_pose: CameraPoseDto::from(camera),
        camera_pose_tum: camera.tum_line(r.stamp),
        status,
        events,
        timings: r
            .timings
            .iter()
            .map(|t| TimingDto {
                stage: t.stage.clone(),
                ms: t.ms,
            })
            .collect(),
        queue_ms,
    };
    (write, ack)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::Odometry;
    use crate::slam::SessionConfig;
    use crate::store::test_support::temp_store;

    fn frame(stamp: f64) -> Frame {
        Frame::odometry_only(stamp, Odometry::new(0.1 * stamp, 0.0, 0.0).unwrap()).unwrap()
    }

    #[tokio::test]
    async fn a_full_queue_refuses_with_retry_after_and_loses_nothing_it_accepted() {
        let (_dir, store) = temp_store().await;
        let id = SessionId::new_random();
        store
            .create_session(id, "t", "mapping", None, "{}")
            .await
            .unwrap();
        let session = Session::new(SessionConfig::default()).unwrap();
        let h = SessionHandle::spawn(id, session, store.clone(), 1, 8, 3);

        // Hold the engine in a job until released, so the queue's one slot stays taken.
        let (started_tx, started_rx) = oneshot::channel();
        let (release_tx, release_rx) = std::sync::mpsc::channel::<()>();
        let busy = {
            let h = h.clone();
            tokio::spawn(async move {
                h.with(move |_| {
                    let _ = started_tx.send(());
                    let _ = release_rx.recv();
                })
                .await
            })
        };
        started_rx.await.unwrap();
        let queued = {
            let h = h.clone();
            tokio::spawn(async move { h.submit(frame(1.0)).await })
        };
        let slot_taken = async {
            while h.tx.capacity() > 0 {
                tokio::task::yield_now().await;
            }
        };
        tokio::time::timeout(std::time::Duration::from_secs(10), slot_taken)
            .await
            .expect("the queued frame takes the queue's slot");
        match h.submit(frame(2.0)).await {
            Err(ApiError::Busy { retry_after_s, .. }) => assert_eq!(retry_after_s, 3),
            other => panic!("expected Busy, got {other:?}"),
        }

        release_tx.send(()).unwrap();
        busy.await.unwrap().unwrap();
        assert_eq!(queued.await.unwrap().unwrap().seq, 0);
        assert_eq!(h.submit(frame(2.0)).await.unwrap().seq, 1);
        let stored: Vec<f64> = store
            .trajectory(id)
            .await
            .unwrap()
            .iter()
            .map(|p| p.stamp_s)
            .collect();
        assert_eq!(stored, [1.0, 2.0]);
    }
}
