//! Building a [`Model`] from URDF, with a mobile base added from configuration.
//!
//! Reading happens in two passes over the same text:
//! 1. a positional pass with `roxmltree`: well-formed XML, known joint types, required attributes and
//!    children, every numeric attribute. Errors carry `file:line:col` and the element, because
//!    urdf-rs's own errors carry neither;
//! 2. urdf-rs parses the typed structure, from which the tree is built and checked (names, a single
//!    root, no cycle, physical inertias, limits, no massless subtree).
//!
//! Rules a user should know:
//! - Supported joints: revolute, continuous, prismatic, fixed. Floating and planar joints are refused:
//!   the mobile base is added by [`crate::config::MobileBaseConfig`], in front of the URDF's root link,
//!   as joints `x`, `y` (prismatic along world X, Y) and `yaw` (revolute about Z), so q_v = (x, y, yaw).
//! - A link without `<inertial>` is massless (as in Pinocchio). A positive mass with an all-zero
//!   inertia tensor is a point mass and allowed; otherwise the tensor must be positive definite and
//!   satisfy the triangle inequality.
//! - Fixed joints are merged into the moving parent; every link and every joint is a named frame.
//! - `<mimic>` is ignored (the joint stays independent), as Pinocchio does by default; a warning is kept.
//! - Geometry (`<visual>`, `<collision>`) is not used by the dynamics and its mesh files, `package://`
//!   or not, are never opened: the paths are neither resolved nor checked.
//! - The URDF's root link is fixed in the world when no base is configured.

use crate::config::{MobileBaseConfig, RobotConfig};
use crate::error::{Location, ModelError, UrdfProblem};
use crate::model::{Frame, FrameKind, Joint, JointKind, JointLimits, Model};
use crate::spatial::{Inertia, Se3};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// Gravity used when no configuration gives one (m/s^2, world frame), as Pinocchio's default.
pub const DEFAULT_GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];

/// Largest URDF file read (bytes). Geometry lives in mesh files, which are never opened; the
/// Panda's description is about 20 kB.
pub const MAX_URDF_BYTES: usize = 16 << 20;

/// Load a URDF file. `base` adds the mobile base in front of the root link. Only a regular file
/// is read (a named pipe or a device is refused at once, never waited on), and at most
/// [`MAX_URDF_BYTES`] of it.
pub fn load_urdf_file(path: &Path, base: Option<&MobileBaseConfig>) -> Result<Model, ModelError> {
    let label = path.display().to_string();
    let text = read_urdf(path).map_err(|source| ModelError::Io {
        path: label.clone(),
        source,
    })?;
    model_from_urdf_str(&text, &label, base)
}

/// The text of a URDF file, within the rules of [`load_urdf_file`].
fn read_urdf(path: &Path) -> std::io::Result<String> {
    use std::io::{Error, Read};
    use std::os::unix::fs::OpenOptionsExt;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    if !file.metadata()?.file_type().is_file() {
        return Err(Error::other("not a regular file"));
    }
    let mut text = String::new();
    file.take(MAX_URDF_BYTES as u64 + 1)
        .read_to_string(&mut text)?;
    if text.len() > MAX_URDF_BYTES {
        return Err(Error::other(format!(
            "larger than {} MiB, the limit for a URDF file",
            MAX_URDF_BYTES >> 20
        )));
    }
    Ok(text)
}

/// Build a model from URDF text; `file` labels the errors.
pub fn model_from_urdf_str(
    text: &str,
    file: &str,
    base: Option<&MobileBaseConfig>,
) -> Result<Model, ModelError> {
    let positions = precheck(text, file)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| {
        ModelError::urdf(
            positions.robot.clone(),
            "robot",
            UrdfProblem::Parser(e.to_string()),
        )
    })?;
    build(&robot, &positions, base)
}

/// Element positions gathered by the positional pass.
struct Positions {
    robot: Location,
    links: HashMap<String, Location>,
    joints: HashMap<String, Location>,
}

impl Positions {
    fn link_err(&self, name: &str, problem: UrdfProblem) -> ModelError {
        ModelError::urdf(
            self.links.get(name).cloned().unwrap_or(self.robot.clone()),
            format!("link '{name}'"),
            problem,
        )
    }
    fn joint_err(&self, name: &str, problem: UrdfProblem) -> ModelError {
        ModelError::urdf(
            self.joints.get(name).cloned().unwrap_or(self.robot.clone()),
            format!("joint '{name}'"),
            problem,
        )
    }
}

fn location(doc: &roxmltree::Document, file: &str, node: roxmltree::Node) -> Location {
    let p = doc.text_pos_at(node.range().start);
    Location {
        file: file.to_string(),
        line: p.row,
        col: p.col,
    }
}

/// Describe an element for messages: `<inertia>` in link 'x'.
fn describe(node: roxmltree::Node, owner: &str) -> String {
    let tag = node.tag_name().name();
    if tag == "link" || tag == "joint" {
        owner.to_string()
    } else {
        format!("{owner}, <{tag}>")
    }
}

fn precheck(text: &str, file: &str) -> Result<Positions, ModelError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let p = e.pos();
        ModelError::urdf(
            Location {
                file: file.to_string(),
                line: p.row,
                col: p.col,
            },
            "document",
            UrdfProblem::Xml(e.to_string()),
        )
    })?;
    let root = doc.root_element();
    let robot = location(&doc, file, root);
    if root.tag_name().name() != "robot" {
        return Err(ModelError::urdf(
            robot,
            "document",
            UrdfProblem::NotARobot(root.tag_name().name().to_string()),
        ));
    }
    let mut pos = Positions {
        robot,
        links: HashMap::new(),
        joints: HashMap::new(),
    };
    let err = |node: roxmltree::Node, element: String, problem: UrdfProblem| {
        ModelError::urdf(location(&doc, file, node), element, problem)
    };
    for node in root.children().filter(|n| n.is_element()) {
        let tag = node.tag_name().name();
        if tag != "link" && tag != "joint" {
            continue;
        }
        let Some(name) = node.attribute("name") else {
            return Err(err(
                node,
                format!("<{tag}>"),
                UrdfProblem::MissingAttribute("name".into()),
            ));
        };
        let owner = format!("{tag} '{name}'");
        let map = if tag == "link" {
            &mut pos.links
        } else {
            &mut pos.joints
        };
        if let Some(first) = map.get(name) {
            return Err(err(
                node,
                owner,
                UrdfProblem::DuplicateName(first.to_string()),
            ));
        }
        map.insert(name.to_string(), location(&doc, file, node));
        if tag == "link" {
            if let Some(inertial) = node.children().find(|c| c.has_tag_name("inertial")) {
                check_numbers(inertial, &owner, &err)?;
                for required in ["mass", "inertia"] {
                    if !inertial.children().any(|c| c.has_tag_name(required)) {
                        return Err(err(
                            inertial,
                            describe(inertial, &owner),
                            UrdfProblem::MissingElement(required.into()),
                        ));
                    }
                }
                for c in inertial.children().filter(|c| c.is_element()) {
                    let needed: &[&str] = match c.tag_name().name() {
                        "mass" => &["value"],
                        "inertia" => &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"],
                        _ => &[],
                    };
                    for a in needed {
                        if c.attribute(*a).is_none() {
                            return Err(err(
                                c,
                                describe(c, &owner),
                                UrdfProblem::MissingAttribute((*a).into()),
                            ));
                        }
                    }
                }
            }
            continue;
        }
        let Some(kind) = node.attribute("type") else {
            return Err(err(
                node,
                owner,
                UrdfProblem::MissingAttribute("type".into()),
            ));
        };
        match kind {
            "revolute" | "continuous" | "prismatic" | "fixed" => {}
            "floating" | "planar" => {
                return Err(err(
                    node,
                    owner,
                    UrdfProblem::UnsupportedJointType(kind.into()),
                ));
            }
            other => {
                return Err(err(
                    node,
                    owner,
                    UrdfProblem::UnknownJointType(other.into()),
                ));
            }
        }
        for required in ["parent", "child"] {
            match node.children().find(|c| c.has_tag_name(required)) {
                None => {
                    return Err(err(
                        node,
                        owner,
                        UrdfProblem::MissingElement(required.into()),
                    ));
                }
                Some(c) if c.attribute("link").is_none() => {
                    return Err(err(
                        c,
                        describe(c, &owner),
                        UrdfProblem::MissingAttribute("link".into()),
                    ));
                }
                Some(_) => {}
            }
        }
        let limit = node.children().find(|c| c.has_tag_name("limit"));
        if matches!(kind, "revolute" | "prismatic") {
            let Some(limit) = limit else {
                return Err(err(
                    node,
                    owner,
                    UrdfProblem::MissingElement("limit".into()),
                ));
            };
            if limit.attribute("velocity").is_none() {
                return Err(err(
                    limit,
                    describe(limit, &owner),
                    UrdfProblem::MissingAttribute("velocity".into()),
                ));
            }
        }
        check_numbers(node, &owner, &err)?;
    }
    if pos.links.is_empty() {
        return Err(ModelError::urdf(
            pos.robot.clone(),
            "robot",
            UrdfProblem::MissingElement("link".into()),
        ));
    }
    Ok(pos)
}

/// Check every numeric attribute below `node` (origin, axis, mass, inertia, limit, dynamics).
fn check_numbers<'a, 'b>(
    node: roxmltree::Node<'a, 'b>,
    owner: &str,
    err: &dyn Fn(roxmltree::Node<'a, 'b>, String, UrdfProblem) -> ModelError,
) -> Result<(), ModelError> {
    for c in node.descendants().filter(|c| c.is_element()) {
        let attrs: &[(&str, usize)] = match c.tag_name().name() {
            "origin" => &[("xyz", 3), ("rpy", 3)],
            "axis" => &[("xyz", 3)],
            "mass" => &[("value", 1)],
            "inertia" => &[
                ("ixx", 1),
                ("ixy", 1),
                ("ixz", 1),
                ("iyy", 1),
                ("iyz", 1),
                ("izz", 1),
            ],
            "limit" => &[("lower", 1), ("upper", 1), ("effort", 1), ("velocity", 1)],
            "dynamics" => &[("damping", 1), ("friction", 1)],
            _ => &[],
        };
        for (a, count) in attrs {
            let Some(v) = c.attribute(*a) else { continue };
            let parts: Vec<&str> = v.split_whitespace().collect();
            let ok = parts.len() == *count
                && parts
                    .iter()
                    .all(|p| p.parse::<f64>().map(f64::is_finite).unwrap_or(false));
            if !ok {
                let expected = if *count == 1 {
                    "a finite number".to_string()
                } else {
                    format!("{count} finite numbers separated by spaces")
                };
                return Err(err(
                    c,
                    describe(c, owner),
                    UrdfProblem::BadNumber {
                        attribute: (*a).into(),
                        value: v.into(),
                        expected,
                    },
                ));
            }
        }
    }
    Ok(())
}

fn v3(a: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

fn pose(p: &urdf_rs::Pose) -> Se3 {
    Se3::from_xyz_rpy(&v3(&p.xyz.0), &v3(&p.rpy.0))
}

/// The inertia of a link in its own frame, checked for physical consistency.
fn link_inertia(link: &urdf_rs::Link, pos: &Positions) -> Result<Inertia, ModelError> {
    // urdf-rs gives a default (zero) inertial to a link without `<inertial>`: massless.
    let inertial = &link.inertial;
    let mass = inertial.mass.value;
    if !(mass.is_finite() && mass >= 0.0) {
        return Err(pos.link_err(&link.name, UrdfProblem::BadMass(mass)));
    }
    let i = &inertial.inertia;
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let all_zero = tensor.iter().all(|x| *x == 0.0);
    if mass == 0.0 && !all_zero {
        return Err(pos.link_err(
            &link.name,
            UrdfProblem::NonPhysicalInertia("rotational inertia without mass".into()),
        ));
    }
    if mass > 0.0 && !all_zero {
        let eig = SymmetricEigen::new(tensor).eigenvalues;
        let (mut e0, mut e1, mut e2) = (eig[0], eig[1], eig[2]);
        if e0 > e1 {
            std::mem::swap(&mut e0, &mut e1);
        }
        if e1 > e2 {
            std::mem::swap(&mut e1, &mut e2);
        }
        if e0 > e1 {
            std::mem::swap(&mut e0, &mut e1);
        }
        if e0 <= 0.0 {
            return Err(pos.link_err(
                &link.name,
                UrdfProblem::NonPhysicalInertia(format!(
                    "the tensor is not positive definite (principal moments {e0:.6e}, {e1:.6e}, {e2:.6e} kg m^2)"
                )),
            ));
        }
        let tol = 1e-9 * (e0 + e1 + e2);
        if e0 + e1 < e2 - tol {
            return Err(pos.link_err(
                &link.name,
                UrdfProblem::NonPhysicalInertia(format!(
                    "principal moments {e0:.6e} + {e1:.6e} < {e2:.6e} kg m^2 break the triangle inequality"
                )),
            ));
        }
    }
    let origin = pose(&inertial.origin);
    Ok(origin.act_inertia(&Inertia {
        mass,
        com: Vector3::zeros(),
        inertia_com: tensor,
    }))
}

fn build(
    robot: &urdf_rs::Robot,
    pos: &Positions,
    base: Option<&MobileBaseConfig>,
) -> Result<Model, ModelError> {
    let link_index: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    // Parent joint of each link, children joints of each link (file order).
    let mut parent_of: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    for (ji, j) in robot.joints.iter().enumerate() {
        let Some(&p) = link_index.get(j.parent.link.as_str()) else {
            return Err(pos.joint_err(&j.name, UrdfProblem::UnknownLink(j.parent.link.clone())));
        };
        let Some(&c) = link_index.get(j.child.link.as_str()) else {
            return Err(pos.joint_err(&j.name, UrdfProblem::UnknownLink(j.child.link.clone())));
        };
        if let Some(other) = parent_of[c] {
            return Err(pos.joint_err(
                &j.name,
                UrdfProblem::TwoParents {
                    link: j.child.link.clone(),
                    other: robot.joints[other].name.clone(),
                },
            ));
        }
        parent_of[c] = Some(ji);
        children[p].push(ji);
    }
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&l| parent_of[l].is_none())
        .collect();
    if roots.is_empty() {
        let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        return Err(ModelError::urdf(
            pos.robot.clone(),
            "robot",
            UrdfProblem::Cycle(names.join(" -> ")),
        ));
    }
    let root = roots[0];
    if let Some(&other) = roots.get(1) {
        return Err(pos.link_err(
            &robot.links[other].name,
            UrdfProblem::Disconnected(
                robot.links[other].name.clone(),
                robot.links[root].name.clone(),
            ),
        ));
    }

    let gravity = Vector3::new(DEFAULT_GRAVITY[0], DEFAULT_GRAVITY[1], DEFAULT_GRAVITY[2]);
    let mut model = Model {
        name: robot.name.clone(),
        joints: vec![
            Joint::new(
                "universe",
                JointKind::Revolute,
                Vector3::z(),
                0,
                Se3::identity(),
                JointLimits::unlimited(),
                true,
            )
            .ok_or_else(|| pos.joint_err("universe", UrdfProblem::ZeroAxis))?,
        ],
        bodies: vec![Inertia::zero()],
        frames: vec![Frame {
            name: "universe".into(),
            parent_joint: 0,
            joint_from_frame: Se3::identity(),
            kind: FrameKind::Link,
        }],
        gravity,
        warnings: Vec::new(),
    };

    // The root link's carrier: the base yaw joint (with the mount) or the universe.
    let (root_joint, root_placement) = match base {
        Some(b) => {
            let clash = |n: &str| link_index.contains_key(n) || pos.joints.contains_key(n);
            for n in [
                &b.link_name,
                &b.joint_names.0,
                &b.joint_names.1,
                &b.joint_names.2,
            ] {
                if clash(n) {
                    return Err(pos.link_err(n, UrdfProblem::ClashesWithBase));
                }
            }
            add_base(&mut model, b);
            (model.nv(), b.mount())
        }
        None => (0, Se3::identity()),
    };

    // Depth-first, parents before children, children in file order.
    let mut stack = vec![(root, root_joint, root_placement)];
    let mut visited = vec![false; robot.links.len()];
    while let Some((li, joint_idx, joint_from_link)) = stack.pop() {
        visited[li] = true;
        let link = &robot.links[li];
        model.frames.push(Frame {
            name: link.name.clone(),
            parent_joint: joint_idx,
            joint_from_frame: joint_from_link,
            kind: FrameKind::Link,
        });
        let inertia = joint_from_link.act_inertia(&link_inertia(link, pos)?);
        model.bodies[joint_idx] = model.bodies[joint_idx].add(&inertia);
        for &ji in children[li].iter().rev() {
            let j = &robot.joints[ji];
            let child = link_index[j.child.link.as_str()];
            let placement = joint_from_link.mul(&pose(&j.origin));
            if j.mimic.is_some() {
                model.warnings.push(format!(
                    "joint '{}': <mimic> ignored, the joint is independent",
                    j.name
                ));
            }
            let kind = match j.joint_type {
                urdf_rs::JointType::Fixed => None,
                urdf_rs::JointType::Prismatic => Some((JointKind::Prismatic, false)),
                urdf_rs::JointType::Continuous => Some((JointKind::Revolute, true)),
                urdf_rs::JointType::Revolute => Some((JointKind::Revolute, false)),
                _ => {
                    return Err(pos.joint_err(
                        &j.name,
                        UrdfProblem::UnsupportedJointType(format!("{:?}", j.joint_type)),
                    ));
                }
            };
            match kind {
                None => {
                    model.frames.push(Frame {
                        name: j.name.clone(),
                        parent_joint: joint_idx,
                        joint_from_frame: placement,
                        kind: FrameKind::FixedJoint,
                    });
                    stack.push((child, joint_idx, placement));
                }
                Some((kind, continuous)) => {
                    let limits = joint_limits(j, continuous, pos)?;
                    let joint = Joint::new(
                        &j.name,
                        kind,
                        v3(&j.axis.xyz.0),
                        joint_idx,
                        placement,
                        limits,
                        continuous,
                    )
                    .ok_or_else(|| pos.joint_err(&j.name, UrdfProblem::ZeroAxis))?;
                    model.joints.push(joint);
                    model.bodies.push(Inertia::zero());
                    let new_idx = model.nv();
                    model.frames.push(Frame {
                        name: j.name.clone(),
                        parent_joint: new_idx,
                        joint_from_frame: Se3::identity(),
                        kind: FrameKind::Joint,
                    });
                    stack.push((child, new_idx, Se3::identity()));
                }
            }
        }
    }
    if let Some(l) = visited.iter().position(|v| !v) {
        // Every link has one parent but some are unreachable from the root: their chain loops.
        let mut cycle = vec![robot.links[l].name.clone()];
        let mut cur = l;
        while let Some(ji) = parent_of[cur] {
            let p = link_index[robot.joints[ji].parent.link.as_str()];
            if p == l || cycle.len() > robot.links.len() {
                break;
            }
            cycle.push(robot.links[p].name.clone());
            cur = p;
        }
        return Err(pos.link_err(&robot.links[l].name, UrdfProblem::Cycle(cycle.join(" <- "))));
    }
    if let Err(ModelError::MasslessSubtree { joint }) = model.check_subtree_inertia() {
        return Err(if pos.joints.contains_key(&joint) {
            pos.joint_err(&joint, UrdfProblem::MasslessSubtree)
        } else {
            ModelError::MasslessSubtree { joint }
        });
    }
    Ok(model)
}

fn joint_limits(
    j: &urdf_rs::Joint,
    continuous: bool,
    pos: &Positions,
) -> Result<JointLimits, ModelError> {
    let l = &j.limit;
    let or_inf = |v: f64| if v > 0.0 { v } else { f64::INFINITY };
    if continuous {
        return Ok(JointLimits {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity: or_inf(l.velocity),
            effort: or_inf(l.effort),
        });
    }
    if l.lower > l.upper {
        return Err(pos.joint_err(
            &j.name,
            UrdfProblem::BadLimits(format!("lower {} > upper {}", l.lower, l.upper)),
        ));
    }
    if l.velocity < 0.0 || l.effort < 0.0 {
        return Err(pos.joint_err(
            &j.name,
            UrdfProblem::BadLimits("velocity and effort must be >= 0".into()),
        ));
    }
    Ok(JointLimits {
        lower: l.lower,
        upper: l.upper,
        velocity: l.velocity,
        effort: l.effort,
    })
}

/// Add the planar mobile base: prismatic x, prismatic y, revolute yaw, chassis on the yaw joint.
fn add_base(model: &mut Model, b: &MobileBaseConfig) {
    let speed = JointLimits {
        velocity: b.max_speed_m_per_s,
        ..JointLimits::unlimited()
    };
    let yaw = JointLimits {
        velocity: b.max_yaw_rate_rad_per_s,
        ..JointLimits::unlimited()
    };
    let specs = [
        (&b.joint_names.0, JointKind::Prismatic, Vector3::x(), speed),
        (&b.joint_names.1, JointKind::Prismatic, Vector3::y(), speed),
        (&b.joint_names.2, JointKind::Revolute, Vector3::z(), yaw),
    ];
    for (name, kind, axis, limits) in specs {
        let parent = model.nv();
        if let Some(joint) = Joint::new(
            name,
            kind,
            axis,
            parent,
            Se3::identity(),
            limits,
            kind == JointKind::Revolute,
        ) {
            model.joints.push(joint);
            model.bodies.push(Inertia::zero());
            model.frames.push(Frame {
                name: name.clone(),
                parent_joint: model.nv(),
                joint_from_frame: Se3::identity(),
                kind: FrameKind::Joint,
            });
        }
    }
    let carrier = model.nv();
    model.bodies[carrier] = b.chassis_inertia();
    model.frames.push(Frame {
        name: b.link_name.clone(),
        parent_joint: carrier,
        joint_from_frame: Se3::identity(),
        kind: FrameKind::Link,
    });
}

impl RobotConfig {
    /// Load the URDF with this configuration: the base added, gravity set, the named frames checked.
    pub fn load_model(&self, urdf: &Path) -> Result<Model, ModelError> {
        let mut model = load_urdf_file(urdf, self.base.as_ref())?;
        model.gravity = Vector3::from(self.gravity_m_per_s2);
        for name in [
            &self.frames.end_effector,
            &self.frames.ft_sensor,
            &self.frames.arm_base,
        ] {
            model.frame_id(name)?;
        }
        Ok(model)
    }
}
