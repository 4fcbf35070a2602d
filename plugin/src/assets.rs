//! Robot and scenario files as Bevy assets. A robot file (`panda.toml`) names its URDF; a scenario file
//! names its robot file: the loaders read each file the entry names through the same asset source
//! (relative to the file that names it), so each one is a loader dependency and a change to any of them
//! reloads the asset (feature `file_watcher`). Errors are the core's parse and validation errors with
//! their file, returned as the Bevy load failure.

use bevy::asset::io::Reader;
use bevy::asset::{AssetLoader, AssetPath, LoadContext};
use bevy::prelude::*;
use impact_map::robot::{Robot, RobotFileError};
use impact_map::sim::{Scenario, ScenarioError};
use std::path::PathBuf;

/// A robot (robot TOML + its URDF), loaded by [`RobotLoader`].
#[derive(Asset, TypePath, Clone, Debug)]
pub struct RobotAsset(pub Robot);

/// A scenario (with its robot), loaded by [`ScenarioLoader`].
#[derive(Asset, TypePath, Clone, Debug)]
pub struct ScenarioAsset(pub Scenario);

/// Why a robot or scenario asset did not load.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AssetLoadError {
    /// A file could not be read through the asset source.
    #[error("{path}: {message}")]
    Read {
        /// The asset path.
        path: String,
        /// What went wrong.
        message: String,
    },
    /// A file is not UTF-8 text.
    #[error("{path}: not UTF-8 text")]
    Utf8 {
        /// The asset path.
        path: String,
    },
    /// The robot file or its URDF is invalid.
    #[error(transparent)]
    Robot(#[from] RobotFileError),
    /// The scenario file is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
}

/// Loads robot files (`*.toml` read as [`RobotAsset`]: `asset_server.load::<RobotAsset>("panda.toml")`).
#[derive(Default, TypePath)]
pub struct RobotLoader;

/// Loads scenario files (`*.toml` read as [`ScenarioAsset`]).
#[derive(Default, TypePath)]
pub struct ScenarioLoader;

/// The bytes read for `path` (or why they could not be), as UTF-8 text.
fn text_of(
    path: &AssetPath<'_>,
    read: Result<Vec<u8>, impl std::fmt::Display>,
) -> Result<String, AssetLoadError> {
    let bytes = read.map_err(|e| AssetLoadError::Read {
        path: path.to_string(),
        message: e.to_string(),
    })?;
    String::from_utf8(bytes).map_err(|_| AssetLoadError::Utf8 {
        path: path.to_string(),
    })
}

/// A file an entry names, read through the asset source (a loader dependency: its change reloads).
async fn read_text(
    ctx: &mut LoadContext<'_>,
    path: &AssetPath<'static>,
) -> Result<String, AssetLoadError> {
    text_of(path, ctx.read_asset_bytes(path.clone()).await)
}

/// The asset's own file.
async fn read_reader(
    reader: &mut dyn Reader,
    path: &AssetPath<'_>,
) -> Result<String, AssetLoadError> {
    let mut bytes = Vec::new();
    let read = reader.read_to_end(&mut bytes).await.map(|_| bytes);
    text_of(path, read)
}

/// `entry` relative to the file at `base` (RFC 1808, like a link in a page).
fn resolve(base: &AssetPath<'_>, entry: &str) -> Result<AssetPath<'static>, AssetLoadError> {
    base.resolve_embed_str(entry)
        .map_err(|e| AssetLoadError::Read {
            path: format!("{base}: entry '{entry}'"),
            message: e.to_string(),
        })
}

fn label(path: &AssetPath<'_>) -> PathBuf {
    PathBuf::from(path.to_string())
}

/// The robot file at `path` with text `text`, its URDF read through the asset source.
async fn robot_from_text(
    ctx: &mut LoadContext<'_>,
    path: &AssetPath<'static>,
    text: &str,
) -> Result<Robot, AssetLoadError> {
    let file = label(path);
    let urdf = Robot::urdf_entry(text, &file)?;
    let urdf_path = resolve(path, &urdf)?;
    let urdf_text = read_text(ctx, &urdf_path).await?;
    let urdf_label = label(&urdf_path);
    Ok(Robot::from_toml_str(text, &file, |_| {
        Ok((urdf_text, urdf_label))
    })?)
}

impl AssetLoader for RobotLoader {
    type Asset = RobotAsset;
    type Settings = ();
    type Error = AssetLoadError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        ctx: &mut LoadContext<'_>,
    ) -> Result<RobotAsset, AssetLoadError> {
        let path = ctx.path().clone_owned();
        let text = read_reader(reader, &path).await?;
        Ok(RobotAsset(robot_from_text(ctx, &path, &text).await?))
    }

    fn extensions(&self) -> &[&str] {
        &["toml"]
    }
}

impl AssetLoader for ScenarioLoader {
    type Asset = ScenarioAsset;
    type Settings = ();
    type Error = AssetLoadError;

    async fn load(
        &self,
        reader: &mut dyn Reader,
        _settings: &(),
        ctx: &mut LoadContext<'_>,
    ) -> Result<ScenarioAsset, AssetLoadError> {
        let path = ctx.path().clone_owned();
        let file = label(&path);
        let text = read_reader(reader, &path).await?;
        let robot_entry = Scenario::robot_entry(&text, &file)?;
        let robot_path = resolve(&path, &robot_entry)?;
        let robot_text = read_text(ctx, &robot_path).await?;
        // a robot-file error is reported inside the scenario's error, like Scenario::from_file
        let robot = robot_from_text(ctx, &robot_path, &robot_text).await;
        let robot = match robot {
            Ok(r) => Ok(r),
            Err(AssetLoadError::Robot(e)) => Err(e),
            Err(other) => return Err(other),
        };
        Ok(ScenarioAsset(Scenario::from_toml_str(
            &text,
            &file,
            |_| robot,
        )?))
    }

    fn extensions(&self) -> &[&str] {
        &["toml"]
    }
}
