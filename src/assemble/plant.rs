//! The plant of a scene (rapier or analytic) and the scene's objects as the engine and the
//! viewer see them.

use std::sync::Arc;

use nalgebra::{Isometry3, Unit, Vector3};

use super::model::{dynamics_for, with_armature};
use super::{BuildError, Prepared};
use crate::dynamics::Dynamics;
use crate::engine::objects::{body_frame, collider_box};
use crate::engine::shapes::robot_collision_shapes;
use crate::engine::{Softness, SolverSettings, WorldObject};
use crate::multibody::{Model, Shape};
use crate::plant::contact::{
    ContactLaw, ContactModel, ContactObject, FreeCube, NormalLaw, ObjectGeometry,
    DEFAULT_CONTACT_STIFFNESS, DEFAULT_DISSIPATION, DEFAULT_STICTION_VELOCITY,
};
use crate::plant::free_body::{self, FreeBody};
use crate::plant::{AnalyticPlant, Plant, RapierPlant, SpringWall, Tolerances};
use crate::record::ViewerObject;
use crate::scene::{ContactConfig, ObjectConfig, PlantKind, Scene, SoftnessConfig};
use rapier3d_f64::geometry::SharedShape;

/// The scene's objects as the engine builds them.
pub fn engine_objects(scene: &Scene) -> Vec<WorldObject> {
    const DEFAULT_FRICTION: f64 = 0.5;
    scene
        .objects
        .iter()
        .map(|o| match o {
            ObjectConfig::Table(t) => WorldObject::Table {
                top_center: Vector3::from(t.top_center),
                size: Vector3::from(t.size),
                friction: t.friction.unwrap_or(DEFAULT_FRICTION),
            },
            ObjectConfig::Cube(c) => WorldObject::Cube {
                center: Vector3::from(c.center),
                size: c.size,
                mass: c.mass,
                friction: c.friction.unwrap_or(DEFAULT_FRICTION),
            },
            ObjectConfig::Wall(w) => WorldObject::Wall {
                point: Vector3::from(w.point),
                normal: Unit::new_normalize(Vector3::from(w.normal)),
                size: w.size,
                stiffness: w.stiffness,
                damping: w.damping.unwrap_or(0.0),
                friction: w.friction.unwrap_or(DEFAULT_FRICTION),
            },
        })
        .collect()
}

/// `[plant.contact]` over armlab's defaults ([`SolverSettings::default`]).
pub fn solver_settings(contact: &ContactConfig) -> SolverSettings {
    let d = SolverSettings::default();
    let softness = |s: &Option<SoftnessConfig>, default: Softness| match s {
        None => default,
        Some(s) => Softness {
            natural_frequency: s.natural_frequency.unwrap_or(default.natural_frequency),
            damping_ratio: s.damping_ratio.unwrap_or(default.damping_ratio),
        },
    };
    SolverSettings {
        substeps: contact.num_solver_iterations.unwrap_or(d.substeps),
        pgs_iterations: contact
            .num_internal_pgs_iterations
            .unwrap_or(d.pgs_iterations),
        contact_softness: softness(&contact.contact_softness, d.contact_softness),
        static_contact_softness: softness(
            &contact.static_contact_softness,
            d.static_contact_softness,
        ),
        allowed_linear_error: contact
            .allowed_linear_error
            .unwrap_or(d.allowed_linear_error),
        prediction_distance: contact.prediction_distance.unwrap_or(d.prediction_distance),
    }
}

/// The scene's objects as the viewer draws them (initial poses).
pub fn viewer_objects(scene: &Scene) -> Vec<ViewerObject> {
    const PLATE_THICKNESS: f64 = 0.02;
    scene
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| match o {
            ObjectConfig::Table(t) => ViewerObject {
                name: format!("table{i}"),
                shape: Shape::Box {
                    size: Vector3::from(t.size),
                },
                pose: Isometry3::translation(
                    t.top_center[0],
                    t.top_center[1],
                    t.top_center[2] - t.size[2] / 2.0,
                ),
                rgba: [0.6, 0.45, 0.3, 1.0],
            },
            ObjectConfig::Cube(c) => ViewerObject {
                name: format!("cube{i}"),
                shape: Shape::Box {
                    size: Vector3::repeat(c.size),
                },
                pose: Isometry3::translation(c.center[0], c.center[1], c.center[2]),
                rgba: [0.8, 0.2, 0.2, 1.0],
            },
            ObjectConfig::Wall(w) => {
                let normal = Unit::new_normalize(Vector3::from(w.normal));
                let rot = crate::plant::analytic::plate_rotation(&normal);
                // The drawn plate lies behind its contact surface.
                let centre = Vector3::from(w.point) - normal.into_inner() * PLATE_THICKNESS / 2.0;
                ViewerObject {
                    name: format!("wall{i}"),
                    shape: Shape::Box {
                        size: Vector3::new(w.size[0], w.size[1], PLATE_THICKNESS),
                    },
                    pose: Isometry3::from_parts(centre.into(), rot),
                    rgba: if w.stiffness.is_some() {
                        [0.3, 0.7, 0.3, 0.8]
                    } else {
                        [0.5, 0.5, 0.55, 0.8]
                    },
                }
            }
        })
        .collect()
}

/// Builds the scene's plant of the given kind.
pub fn build_plant(
    scene: &Scene,
    prepared: &Prepared,
    kind: PlantKind,
) -> Result<Box<dyn Plant>, BuildError> {
    let q0 = &scene.robot.q0;
    let qd0 = &scene.robot.qd0;
    let dt = scene.plant.dt;
    match kind {
        PlantKind::Rapier => {
            let mut plant = RapierPlant::new(
                &prepared.model,
                prepared.base,
                &engine_objects(scene),
                dt,
                solver_settings(&scene.plant.contact),
                q0,
                qd0,
            )
            .map_err(|e| {
                let key = match e {
                    crate::plant::PlantError::Robot(_) => "robot.urdf",
                    _ => "objects",
                };
                BuildError::BadInput(scene.error(key, e.to_string()))
            })?;
            if let Some(armature) = &scene.robot.actuators.armature {
                plant.set_armature(armature).map_err(|e| {
                    BuildError::BadInput(scene.error("robot.actuators.armature", e.to_string()))
                })?;
            }
            set_cube_velocities(scene, &mut plant)?;
            Ok(Box::new(plant))
        }
        PlantKind::Analytic => Ok(Box::new(analytic_plant(scene, prepared)?)),
    }
}

/// Starts every cube given a `velocity` or an `angular_velocity` moving. A cube at rest is left
/// untouched, so that a scene without the keys builds the same world as before they existed.
fn set_cube_velocities(scene: &Scene, plant: &mut RapierPlant) -> Result<(), BuildError> {
    for (i, o) in scene.objects.iter().enumerate() {
        let ObjectConfig::Cube(c) = o else { continue };
        if c.velocity == [0.0; 3] && c.angular_velocity == [0.0; 3] {
            continue;
        }
        plant
            .set_object_velocity(
                i,
                &Vector3::from(c.velocity),
                &Vector3::from(c.angular_velocity),
            )
            .map_err(|e| {
                BuildError::BadInput(scene.error(format!("objects.{i}"), e.to_string()))
            })?;
    }
    Ok(())
}

/// The scene's analytic plant, as its own type (tests read its accelerations).
pub fn analytic_plant(scene: &Scene, prepared: &Prepared) -> Result<AnalyticPlant, BuildError> {
    let q0 = &scene.robot.q0;
    let qd0 = &scene.robot.qd0;
    let dt = scene.plant.dt;
    let contacts = analytic_contacts(scene, &prepared.model)?;
    let dynamics = plant_dynamics(scene, &prepared.model)?;
    let tolerances = Tolerances {
        rtol: scene.plant.rtol,
        atol: scene.plant.atol,
        ..Tolerances::default()
    };
    let plant = AnalyticPlant::new(
        prepared.model.clone(),
        dynamics,
        prepared.base,
        contacts,
        engine_objects(scene).iter().map(body_frame).collect(),
        dt,
        tolerances,
        q0,
        qd0,
    )
    .map_err(|e| BuildError::Failed(e.to_string()))?;
    Ok(plant)
}

/// The objects the analytic plant touches: the static ones (rigid walls, tables, spring-mounted
/// plates) and the cubes, free bodies of its ODE, with the laws their keys declare. Needs no
/// robot: the sweep checks it before any run.
pub fn analytic_objects(scene: &Scene) -> Result<(Vec<ContactObject>, Vec<FreeCube>), BuildError> {
    let world = engine_objects(scene);
    let mut objects = Vec::with_capacity(world.len());
    let mut cube_configs = Vec::new();
    for (i, (o, w)) in scene.objects.iter().zip(&world).enumerate() {
        let (contact_stiffness, dissipation, stiction) = match o {
            ObjectConfig::Table(t) => (t.contact_stiffness, t.dissipation, t.stiction_velocity),
            ObjectConfig::Wall(w) => (w.contact_stiffness, w.dissipation, w.stiction_velocity),
            ObjectConfig::Cube(c) => {
                cube_configs.push((i, c));
                continue;
            }
        };
        let (friction, spring) = match w {
            WorldObject::Wall {
                friction,
                stiffness,
                damping,
                ..
            } => (*friction, stiffness.map(|k| (k, *damping))),
            WorldObject::Table { friction, .. } | WorldObject::Cube { friction, .. } => {
                (*friction, None)
            }
        };
        let normal = match spring {
            Some((stiffness, damping)) => NormalLaw::Spring {
                stiffness,
                damping,
                surface: contact_stiffness.unwrap_or(DEFAULT_CONTACT_STIFFNESS),
            },
            None => NormalLaw::HuntCrossley {
                stiffness: contact_stiffness.unwrap_or(DEFAULT_CONTACT_STIFFNESS),
                dissipation: dissipation.unwrap_or(DEFAULT_DISSIPATION),
            },
        };
        let geometry = match (w, spring) {
            (WorldObject::Wall { size, .. }, Some(_)) => ObjectGeometry::Plate {
                frame: body_frame(w),
                half: [size[0] / 2.0, size[1] / 2.0],
            },
            _ => {
                let (half, offset) = collider_box(w);
                ObjectGeometry::Box {
                    shape: SharedShape::cuboid(half.x, half.y, half.z),
                    pose: body_frame(w) * Isometry3::translation(offset.x, offset.y, offset.z),
                }
            }
        };
        objects.push(ContactObject {
            object: i,
            geometry,
            law: ContactLaw {
                normal,
                friction,
                stiction_velocity: stiction.unwrap_or(DEFAULT_STICTION_VELOCITY),
            },
        });
    }
    let mut cubes = Vec::with_capacity(cube_configs.len());
    for (i, c) in cube_configs {
        let body = FreeBody::cube(c.mass, c.size).map_err(|e| {
            BuildError::BadInput(scene.error(format!("objects.{i}"), e.to_string()))
        })?;
        let law = ContactLaw {
            normal: NormalLaw::HuntCrossley {
                stiffness: c.contact_stiffness.unwrap_or(DEFAULT_CONTACT_STIFFNESS),
                dissipation: c.dissipation.unwrap_or(DEFAULT_DISSIPATION),
            },
            friction: match &world[i] {
                WorldObject::Cube { friction, .. } => *friction,
                _ => unreachable!("engine_objects keeps the scene's kinds"),
            },
            stiction_velocity: c.stiction_velocity.unwrap_or(DEFAULT_STICTION_VELOCITY),
        };
        let mut initial = [0.0; free_body::STATE_LEN];
        free_body::pack(
            &Isometry3::translation(c.center[0], c.center[1], c.center[2]),
            &Vector3::from(c.velocity),
            &Vector3::from(c.angular_velocity),
            &mut initial,
        );
        cubes.push(FreeCube {
            object: i,
            half: c.size / 2.0,
            body,
            initial,
            object_laws: objects
                .iter()
                .map(|o| object_pair_law(&law, &o.law))
                .collect(),
            law,
        });
    }
    Ok((objects, cubes))
}

/// The law between a cube (`cube`) and a static object (`object`): the two surfaces' stiffnesses
/// in series, k = k₁k₂/(k₁ + k₂), their dissipations weighted by the other's stiffness,
/// d = (k₂d₁ + k₁d₂)/(k₁ + k₂) (so the softer surface's dominates, as Drake combines them), the
/// smaller stiction velocity and the mean friction coefficient (rapier's rule between two
/// objects, `CoefficientCombineRule::Average`). `None` for a spring plate, which a cube does
/// not touch on the analytic plant.
pub fn object_pair_law(cube: &ContactLaw, object: &ContactLaw) -> Option<ContactLaw> {
    let (
        NormalLaw::HuntCrossley {
            stiffness: k1,
            dissipation: d1,
        },
        NormalLaw::HuntCrossley {
            stiffness: k2,
            dissipation: d2,
        },
    ) = (cube.normal, object.normal)
    else {
        return None;
    };
    Some(ContactLaw {
        normal: NormalLaw::HuntCrossley {
            stiffness: k1 * k2 / (k1 + k2),
            dissipation: (k2 * d1 + k1 * d2) / (k1 + k2),
        },
        friction: (cube.friction + object.friction) / 2.0,
        stiction_velocity: cube.stiction_velocity.min(object.stiction_velocity),
    })
}

/// The analytic plant's contact model of the scene: the robot's collision shapes (the ones the
/// rapier world attaches) against [`analytic_objects`], the cubes' state blocks after the joints';
/// `None` without objects, where the robot can touch nothing (and its meshes need not exist).
pub fn analytic_contacts(scene: &Scene, model: &Model) -> Result<Option<ContactModel>, BuildError> {
    let (objects, cubes) = analytic_objects(scene)?;
    if objects.is_empty() && cubes.is_empty() {
        return Ok(None);
    }
    let (shapes, _warnings) = robot_collision_shapes(model)
        .map_err(|e| BuildError::BadInput(scene.error("robot.urdf", e.to_string())))?;
    Ok(Some(ContactModel::new(
        shapes,
        objects,
        cubes,
        scene.objects.len(),
    )))
}

/// The spring-mounted walls the linearised loop models (on the ee point); any other object is bad input (it has no
/// analytic model). Needs no robot: the sweep checks it before any run.
pub fn analytic_walls(scene: &Scene) -> Result<Vec<SpringWall>, BuildError> {
    let mut walls = Vec::new();
    for (i, o) in scene.objects.iter().enumerate() {
        match o {
            ObjectConfig::Wall(w) if w.stiffness.is_some() => walls.push(SpringWall {
                object: i,
                point: Vector3::from(w.point),
                normal: Unit::new_normalize(Vector3::from(w.normal)),
                stiffness: w.stiffness.unwrap_or(0.0),
                damping: w.damping.unwrap_or(0.0),
            }),
            other => {
                return Err(BuildError::BadInput(scene.error(
                    format!("objects.{i}"),
                    format!(
                        "a {} has no analytic model (only a wall with `stiffness` does); run it with plant.kind = \"rapier\"",
                        match other {
                            ObjectConfig::Wall(_) => "rigid wall",
                            ObjectConfig::Table(_) => "table",
                            ObjectConfig::Cube(_) => "cube",
                        }
                    ),
                )))
            }
        }
    }
    Ok(walls)
}

/// The analytic plant's true model: `plant.model`, or the closed form where one exists, with the
/// drives' armature (`robot.actuators.armature`) on M's diagonal.
pub fn plant_dynamics(scene: &Scene, model: &Arc<Model>) -> Result<Box<dyn Dynamics>, BuildError> {
    let bad = |key: &str, e: String| BuildError::BadInput(scene.error(key, e));
    let dynamics = dynamics_for(model, scene.plant.model, 1.0, 1.0)
        .map_err(|e| bad("plant.model", e.to_string()))?;
    with_armature(dynamics, scene.robot.actuators.armature.as_deref())
        .map_err(|e| bad("robot.actuators.armature", e.to_string()))
}
