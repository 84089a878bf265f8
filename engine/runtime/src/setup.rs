//! What both backends read before a run: the robot's files ([`RunOptions`], [`read_robot`]).

use crate::error::RunError;
use mocaman_control::ControllerConfig;
use mocaman_robot::{Model, RobotConfig};
use std::path::{Path, PathBuf};

/// Options of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOptions {
    /// The robot description (URDF), configuration and controller settings.
    pub urdf: PathBuf,
    /// See above.
    pub robot_config: PathBuf,
    /// See above.
    pub controller_config: PathBuf,
}

impl RunOptions {
    /// The shipped MOCA under `root`.
    pub fn moca(root: &Path) -> Self {
        let d = root.join("robots/moca");
        Self {
            urdf: d.join("moca.urdf"),
            robot_config: d.join("moca.ron"),
            controller_config: d.join("controller.ron"),
        }
    }
}

/// The robot description, its configuration and the controller settings of `opts`.
pub fn read_robot(opts: &RunOptions) -> Result<(RobotConfig, Model, ControllerConfig), RunError> {
    let cfg = RobotConfig::from_file(&opts.robot_config)?;
    let model = cfg.load_model(&opts.urdf)?;
    let settings = ControllerConfig::from_file(&opts.controller_config)?;
    Ok((cfg, model, settings))
}
