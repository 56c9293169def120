//! The demo's output folder: maps, trajectories and events as the server serves them, the
//! simulator's truth next to them, and `report.json`.

use super::DemoError;
use super::drive::DrivenRun;
use crate::eval::Trajectory;
use crate::geometry::Pose2;
use crate::service::client::Client;
use std::path::Path;

/// Writes `bytes` to `path`.
pub fn write(path: &Path, bytes: impl AsRef<[u8]>) -> Result<(), DemoError> {
    std::fs::write(path, bytes).map_err(|source| DemoError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Creates `dir` and its parents.
pub fn create_dir(dir: &Path) -> Result<(), DemoError> {
    std::fs::create_dir_all(dir).map_err(|source| DemoError::Io {
        path: dir.to_owned(),
        source,
    })
}

/// Removes a database file and its WAL companions so the demo starts fresh.
pub fn remove_database(db: &Path) -> Result<(), DemoError> {
    for suffix in ["", "-wal", "-shm"] {
        let mut p = db.as_os_str().to_owned();
        p.push(suffix);
        let p = std::path::PathBuf::from(p);
        match std::fs::remove_file(&p) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(source) => return Err(DemoError::Io { path: p, source }),
        }
    }
    Ok(())
}

/// The live session's map as PNG, PGM and ROS YAML (read while the session is open).
pub async fn write_live_map(client: &Client, session: &str, dir: &Path) -> Result<(), DemoError> {
    for (format, file) in [("png", "map.png"), ("pgm", "map.pgm"), ("yaml", "map.yaml")] {
        let bytes = client
            .get_bytes(&format!("/v1/sessions/{session}/map?format={format}"))
            .await?;
        write(&dir.join(file), bytes)?;
    }
    Ok(())
}

/// A stored reference map's image as PNG, PGM and ROS YAML.
pub async fn write_reference_map(client: &Client, map: &str, dir: &Path) -> Result<(), DemoError> {
    for (format, file) in [("png", "map.png"), ("pgm", "map.pgm"), ("yaml", "map.yaml")] {
        let bytes = client
            .get_bytes(&format!("/v1/maps/{map}/image?format={format}"))
            .await?;
        write(&dir.join(file), bytes)?;
    }
    Ok(())
}

/// The session's camera trajectory (TUM, from the server), its base poses and the truth in the
/// reference map's frame (TUM), and its events (JSON, from the server).
pub async fn write_session_records(
    client: &Client,
    session: &str,
    run: &DrivenRun,
    reference_origin: Pose2,
    dir: &Path,
) -> Result<(), DemoError> {
    let tum = client
        .get_bytes(&format!("/v1/sessions/{session}/trajectory?format=tum"))
        .await?;
    write(&dir.join("trajectory.tum"), tum)?;
    let base = Trajectory::from_planar(run.frames.iter().map(|f| (f.stamp, f.pose)));
    write(&dir.join("base_trajectory.tum"), base.to_tum_string())?;
    let origin = reference_origin.inverse();
    let truth = Trajectory::from_planar(
        run.frames
            .iter()
            .map(|f| (f.stamp, origin.compose(&f.truth_world))),
    );
    write(
        &dir.join("truth_in_reference_frame.tum"),
        truth.to_tum_string(),
    )?;
    let events = client
        .get_bytes(&format!("/v1/sessions/{session}/events?limit=10000"))
        .await?;
    write(&dir.join("events.json"), events)?;
    Ok(())
}
