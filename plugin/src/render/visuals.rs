//! Link and plate meshes from the model's URDF primitives, and contact gizmos.

use crate::{ImpactHistory, ImpactPlate, ImpactRobot, ImpactWorld, RobotLink};
use bevy::prelude::*;
use impact_map::model::Geometry;

/// Meshes for every [`RobotLink`] (its URDF `<visual>` primitives) and [`ImpactPlate`], and gizmos for
/// the sphere–plate contact: the contact point, the plate normal and the normal impulse of the contact.
pub struct ImpactMapVisualsPlugin;

/// Look of the scene. `Default`: light links, brushed-steel plate, impulse arrows 0.5 m per N·s.
#[derive(Resource, Clone, Copy, Debug)]
pub struct VisualSettings {
    /// Colour of visuals without a URDF material.
    pub link_color: Color,
    /// Plate colour.
    pub plate_color: Color,
    /// Length of the impulse arrow per unit of normal impulse [m/(N·s)]; default 0.5.
    pub impulse_scale: f32,
    /// Length of the normal arrow \[m\]; default 0.12.
    pub normal_length: f32,
    /// Draw the contact gizmos; default true.
    pub contact_gizmos: bool,
    /// Draw a floor at `z = min(0, plate bottom)` and a pedestal under a plate that floats above it
    /// (`impact_map::rapier::Stage`, what the world collides with when its `stage_collisions` is on);
    /// default true.
    pub floor: bool,
}

impl Default for VisualSettings {
    fn default() -> Self {
        Self {
            link_color: Color::srgb(0.9, 0.9, 0.9),
            plate_color: Color::srgb(0.55, 0.58, 0.62),
            impulse_scale: 0.5,
            normal_length: 0.12,
            contact_gizmos: true,
            floor: true,
        }
    }
}

impl Plugin for ImpactMapVisualsPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<VisualSettings>()
            .init_resource::<super::UrdfPackages>()
            .init_asset_loader::<super::StlLoader>()
            .add_systems(
                Update,
                (
                    add_visibility,
                    add_link_meshes,
                    add_plate_mesh,
                    resize_plate_mesh,
                    contact_gizmos,
                ),
            );
    }
}

/// A link visual's material: its URDF colour, or the settings' link colour.
fn link_material(
    shape: &impact_map::model::Shape,
    settings: &VisualSettings,
    materials: &mut Assets<StandardMaterial>,
) -> MeshMaterial3d<StandardMaterial> {
    let color = shape.rgba.map_or(settings.link_color, |c| {
        Color::srgba(c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32)
    });
    MeshMaterial3d(materials.add(StandardMaterial {
        base_color: color,
        perceptual_roughness: 0.55,
        metallic: 0.1,
        ..default()
    }))
}

/// Bevy's cylinders and capsules run along local +Y, URDF's along +Z.
fn y_to_z() -> Quat {
    Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)
}

/// Robots, links and plates are shown (the plugin's core spawns them without render components).
#[allow(clippy::type_complexity)]
fn add_visibility(
    mut commands: Commands,
    new: Query<
        Entity,
        (
            Without<Visibility>,
            Or<(Added<ImpactRobot>, Added<RobotLink>, Added<ImpactPlate>)>,
        ),
    >,
) {
    for e in &new {
        commands.entity(e).insert(Visibility::default());
    }
}

#[allow(clippy::too_many_arguments)]
fn add_link_meshes(
    mut commands: Commands,
    links: Query<(Entity, &RobotLink), Added<RobotLink>>,
    worlds: Query<&ImpactWorld>,
    shared: Query<&crate::SharedWorldRobot>,
    settings: Res<VisualSettings>,
    packages: Res<super::UrdfPackages>,
    server: Res<AssetServer>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    mut warned: Local<std::collections::HashSet<String>>,
) {
    for (entity, link) in &links {
        // the robot's own world, or the scenario of a robot that joined another's
        let model = match (worlds.get(link.robot), shared.get(link.robot)) {
            (Ok(w), _) => &w.scenario().robot.model,
            (_, Ok(s)) => match &s.scenario {
                Some(sc) => &sc.robot.model,
                None => continue,
            },
            _ => continue,
        };
        for shape in model.visuals().iter().filter(|s| s.frame == link.frame) {
            // URDF mesh files: STL through the asset source, scaled; other formats are skipped with
            // one warning per file
            if let Geometry::Mesh { filename, scale } = &shape.geometry {
                let path = packages.asset_path(filename).and_then(|p| {
                    if super::is_stl(&p) {
                        Ok(p)
                    } else {
                        Err(format!("{filename}: only STL meshes are loaded"))
                    }
                });
                match path {
                    Ok(p) => {
                        let mut t = crate::to_transform(&shape.origin);
                        t.scale = Vec3::new(scale.x as f32, scale.y as f32, scale.z as f32);
                        let material = link_material(shape, &settings, &mut materials);
                        let child = commands.spawn((Mesh3d(server.load(p)), material, t)).id();
                        commands.entity(entity).add_child(child);
                    }
                    Err(why) => {
                        if warned.insert(filename.clone()) {
                            warn!("URDF visual not drawn: {why}");
                        }
                    }
                }
                continue;
            }
            let (mesh, extra): (Mesh, Quat) = match &shape.geometry {
                Geometry::Box { size } => (
                    Cuboid::new(size.x as f32, size.y as f32, size.z as f32).into(),
                    Quat::IDENTITY,
                ),
                Geometry::Cylinder { radius, length } => (
                    Cylinder::new(*radius as f32, *length as f32).into(),
                    y_to_z(),
                ),
                Geometry::Capsule { radius, length } => (
                    Capsule3d::new(*radius as f32, *length as f32).into(),
                    y_to_z(),
                ),
                Geometry::Sphere { radius } => (Sphere::new(*radius as f32).into(), Quat::IDENTITY),
                _ => continue,
            };
            let mut t = crate::to_transform(&shape.origin);
            t.rotation *= extra;
            let material = link_material(shape, &settings, &mut materials);
            let child = commands.spawn((Mesh3d(meshes.add(mesh)), material, t)).id();
            commands.entity(entity).add_child(child);
        }
    }
}

fn add_plate_mesh(
    mut commands: Commands,
    plates: Query<(Entity, &ImpactPlate, &Transform, Option<&ChildOf>), Added<ImpactPlate>>,
    settings: Res<VisualSettings>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    for (entity, plate, pose, parent) in &plates {
        commands.entity(entity).insert((
            Mesh3d(meshes.add(Cuboid::from_size(plate.half_extents * 2.0))),
            MeshMaterial3d(materials.add(StandardMaterial {
                base_color: settings.plate_color,
                perceptual_roughness: 0.35,
                metallic: 0.8,
                ..default()
            })),
        ));
        if settings.floor {
            // in the robot's frame (siblings of the plate), so moving or tilting the plate leaves them
            let floor = spawn_floor(&mut commands, plate, pose, &mut meshes, &mut materials);
            if let Some(p) = parent {
                commands.entity(p.parent()).add_children(&floor);
            }
        }
    }
}

/// A plate whose size changed gets a new mesh.
fn resize_plate_mesh(
    mut plates: Query<(&ImpactPlate, &mut Mesh3d), Changed<ImpactPlate>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut sizes: Local<std::collections::HashMap<AssetId<Mesh>, Vec3>>,
) {
    for (plate, mut mesh) in &mut plates {
        let size = plate.half_extents * 2.0;
        if sizes.get(&mesh.0.id()) == Some(&size) {
            continue;
        }
        if !(size.is_finite() && size.min_element() > 0.0) {
            continue;
        }
        mesh.0 = meshes.add(Cuboid::from_size(size));
        sizes.insert(mesh.0.id(), size);
    }
}

/// A floor at `z = min(0, plate bottom)` and, if the plate floats above it, a pedestal under it, in
/// the robot's frame.
fn spawn_floor(
    commands: &mut Commands,
    plate: &ImpactPlate,
    pose: &Transform,
    meshes: &mut Assets<Mesh>,
    materials: &mut Assets<StandardMaterial>,
) -> Vec<Entity> {
    // the stage the Rapier world collides with when `RapierSettings::stage_collisions` is on
    let stage = impact_map::rapier::Stage::for_plate(&plate.to_plate(pose));
    let z_floor = stage.floor_z as f32;
    let local = Transform::from_translation;
    let (x, y) = (pose.translation.x, pose.translation.y);
    let mut out = vec![
        commands
            .spawn((
                // unlit: the floor covers half the window, and lit pixels are what a software renderer pays for
                Mesh3d(meshes.add(Cuboid::new(2.4, 2.4, 0.01))),
                MeshMaterial3d(materials.add(StandardMaterial {
                    base_color: Color::srgb(0.17, 0.18, 0.21),
                    unlit: true,
                    ..default()
                })),
                local(Vec3::new(x, y, z_floor - 0.005)),
            ))
            .id(),
    ];
    if let Some((c, h)) = stage.pedestal {
        out.push(
            commands
                .spawn((
                    Mesh3d(meshes.add(Cuboid::new(
                        2.0 * h.x as f32,
                        2.0 * h.y as f32,
                        2.0 * h.z as f32,
                    ))),
                    MeshMaterial3d(materials.add(StandardMaterial {
                        base_color: Color::srgb(0.30, 0.26, 0.22),
                        perceptual_roughness: 0.8,
                        ..default()
                    })),
                    local(Vec3::new(c.x as f32, c.y as f32, c.z as f32)),
                ))
                .id(),
        );
    }
    out
}

fn v3(v: &nalgebra::Vector3<f64>) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Contact point (sphere), plate normal (green arrow), the normal impulse of the contact so far (orange
/// arrow, [`ContactState::impulse`](impact_map::rapier::ContactState::impulse)) and the impulse `Λ_N`
/// the refined map predicts with `M + B_θ` (white ring at its arrow length).
fn contact_gizmos(
    mut gizmos: Gizmos,
    robots: Query<(&ImpactWorld, &ImpactHistory, &GlobalTransform)>,
    settings: Res<VisualSettings>,
) {
    if !settings.contact_gizmos {
        return;
    }
    for (world, history, frame) in &robots {
        contact_gizmo(&mut gizmos, world, history, frame, &settings);
    }
}

fn contact_gizmo(
    gizmos: &mut Gizmos,
    world: &ImpactWorld,
    history: &ImpactHistory,
    frame: &GlobalTransform,
    settings: &VisualSettings,
) {
    let Some(c) = world.world().contact() else {
        return;
    };
    // the contact is in the robot's frame
    let p = frame.transform_point(v3(&c.point));
    let n = frame.rotation() * v3(&c.normal);
    let point_color = if c.active {
        Color::srgb(1.0, 0.85, 0.2)
    } else {
        Color::srgb(0.5, 0.5, 0.5)
    };
    gizmos.sphere(Isometry3d::from_translation(p), 0.012, point_color);
    // the normal beside the impulse arrow, offset along a tangent so both stay visible
    let side = n.any_orthonormal_vector() * 0.03;
    gizmos.arrow(
        p + side,
        p + side + n * settings.normal_length,
        Color::srgb(0.3, 0.9, 0.4),
    );
    let len = (c.impulse as f32 * settings.impulse_scale).min(1.0);
    if len > 1e-4 {
        gizmos.arrow(p, p + n * len, Color::srgb(1.0, 0.5, 0.1));
    }
    if let Some(r) = history
        .0
        .iter()
        .rev()
        .find(|r| (r.time - c.start_time).abs() < 2e-3)
    {
        let lp = (r.predicted_normal_impulse.theta as f32 * settings.impulse_scale).min(1.0);
        if lp.is_finite() && lp > 0.0 {
            let rot = Quat::from_rotation_arc(Vec3::Z, n);
            gizmos.circle(Isometry3d::new(p + n * lp, rot), 0.02, Color::WHITE);
        }
    }
}
