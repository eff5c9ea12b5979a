//! The models of softsweep and their registry: the one place that maps a scene's
//! `model = "..."` to a type implementing [`crate::model::Model`]. Adding a model is a folder
//! here and one line in [`with_model`] (and its name in [`NAMES`]).

pub mod command;
pub mod free;
pub mod robot;
pub mod spiral;
pub mod tube;

use crate::error::{Error, SceneError};
use crate::model::Model;

/// The models a scene may name.
pub const NAMES: &[&str] = &["robot", "free", "tube", "spiral", "command"];

/// Something done with a scene of any model (the engine is generic over the model).
pub trait Visit {
    /// What it gives back.
    type Out;
    /// Do it with a scene of model `M`.
    fn visit<M: Model>(self) -> Result<Self::Out, Error>;
}

/// Call `v` with the model type that `name` names.
pub fn with_model<V: Visit>(name: &str, file: &str, v: V) -> Result<V::Out, Error> {
    match name {
        "robot" => v.visit::<robot::RobotModel>(),
        "free" => v.visit::<free::FreeModel>(),
        "tube" => v.visit::<tube::TubeModel>(),
        "spiral" => v.visit::<spiral::SpiralModel>(),
        "command" => v.visit::<command::CommandModel>(),
        other => Err(Error::Scene(SceneError::Invalid { file: file.into(), key: "model".into(), message: format!("unknown model \"{other}\"; expected one of {}", NAMES.join(", ")) })),
    }
}

/// The built-in default scene: the paper's valve sweep (seed 000 Fig. 10).
pub const DEFAULT_SCENE: &str = robot::scene::DEFAULT_SCENE;
/// Name shown for the embedded default scene.
pub const DEFAULT_SCENE_NAME: &str = robot::scene::DEFAULT_SCENE_NAME;
/// Its stem (default name).
pub const DEFAULT_SCENE_STEM: &str = "paper-valves";

/// A scene's text, the name it goes by in messages and its stem: the file at `path`, or the
/// embedded default scene.
pub fn scene_text(path: Option<&std::path::Path>) -> Result<(String, String, String), Error> {
    match path {
        None => Ok((DEFAULT_SCENE.to_string(), DEFAULT_SCENE_NAME.to_string(), DEFAULT_SCENE_STEM.to_string())),
        Some(p) => {
            use std::io::Read;
            // A scene is a page of TOML: more than this is not one (and a device such as
            // /dev/zero, or a FIFO nobody closes, must not be read forever).
            const MAX_SCENE: u64 = 64 << 20;
            let file = p.display().to_string();
            let io = |source: std::io::Error| SceneError::Io { file: file.clone(), source };
            let mut text = String::new();
            std::fs::File::open(p).map_err(io)?.take(MAX_SCENE + 1).read_to_string(&mut text).map_err(io)?;
            if text.len() as u64 > MAX_SCENE {
                return Err(io(std::io::Error::new(std::io::ErrorKind::InvalidData, format!("more than {} MiB; a scene file is TOML text", MAX_SCENE >> 20))).into());
            }
            Ok((text, file, crate::scene::stem_of(p)))
        }
    }
}
