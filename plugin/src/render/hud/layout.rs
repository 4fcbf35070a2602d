//! The HUD's layout: the panels and their nodes, spawned once at start-up.

use super::*;

pub(super) fn spawn_hud(
    mut commands: Commands,
    mut images: ResMut<Assets<Image>>,
    robots: Query<RobotView>,
    mut spawned: Local<bool>,
) {
    // once, as soon as a robot's world is built (its joint count sizes the panels)
    if *spawned {
        return;
    }
    let Some(robot) = focused(&robots) else {
        return;
    };
    *spawned = true;
    let n = robot.world.scenario().robot.model.nv();
    let white = Color::srgb(0.92, 0.93, 0.95);
    let dim = Color::srgb(0.65, 0.67, 0.72);
    // status, top left
    commands.spawn((
        Node {
            position_type: PositionType::Absolute,
            top: Val::Px(8.0),
            left: Val::Px(8.0),
            padding: UiRect::all(Val::Px(8.0)),
            max_width: Val::Px(750.0),
            ..default()
        },
        BackgroundColor(PANEL),
        children![(
            Text::new(""),
            TextFont::from_font_size(15.0),
            TextColor(white),
            HudText::Status
        )],
    ));
    // key legend, bottom left
    commands.spawn((
        Node {
            position_type: PositionType::Absolute,
            bottom: Val::Px(8.0),
            left: Val::Px(8.0),
            padding: UiRect::all(Val::Px(8.0)),
            ..default()
        },
        BackgroundColor(PANEL),
        children![(text("", 13.0, dim), HudText::Legend)],
    ));
    // per-joint comparison, top right
    let panel = commands
        .spawn((
            Node {
                position_type: PositionType::Absolute,
                top: Val::Px(8.0),
                right: Val::Px(8.0),
                padding: UiRect::all(Val::Px(8.0)),
                flex_direction: FlexDirection::Column,
                row_gap: Val::Px(4.0),
                ..default()
            },
            BackgroundColor(PANEL),
        ))
        .id();
    commands.entity(panel).with_children(|p| {
        p.spawn(text("Velocity jump per joint [deg/s]", 15.0, white));
        // colour key of the markers
        p.spawn(Node {
            flex_direction: FlexDirection::Row,
            column_gap: Val::Px(8.0),
            ..default()
        })
        .with_children(|row| {
            for kind in MarkerKind::ALL {
                row.spawn(text(format!("| {}", kind.name()), 12.0, kind.color()));
            }
        });
        // column heads of the error (17) cells
        p.spawn(Node {
            flex_direction: FlexDirection::Row,
            column_gap: Val::Px(8.0),
            ..default()
        })
        .with_children(|row| {
            row.spawn(cell("", 12.0, dim, 24.0 + TRACK_PX));
            for v in InertiaVariant::ALL {
                let name = if v == InertiaVariant::Link {
                    "|e| M"
                } else {
                    variant_label(v)
                };
                row.spawn(cell(name, 12.0, variant_color(v), ERR_PX));
            }
        });
        for j in 0..n {
            p.spawn((Node {
                flex_direction: FlexDirection::Row,
                align_items: AlignItems::Center,
                column_gap: Val::Px(8.0),
                ..default()
            },))
                .with_children(|row| {
                    let [r, g, b] = joint_color(j);
                    row.spawn((
                        text(format!("J{}", j + 1), 14.0, Color::srgb_u8(r, g, b)),
                        Node {
                            width: Val::Px(24.0),
                            ..default()
                        },
                    ));
                    row.spawn((
                        Node {
                            width: Val::Px(TRACK_PX),
                            height: Val::Px(16.0),
                            ..default()
                        },
                        BackgroundColor(Color::srgb(0.16, 0.17, 0.21)),
                    ))
                    .with_children(|track| {
                        // the zero line
                        track.spawn((
                            Node {
                                position_type: PositionType::Absolute,
                                left: Val::Percent(50.0),
                                width: Val::Px(1.0),
                                height: Val::Percent(100.0),
                                ..default()
                            },
                            BackgroundColor(Color::srgb(0.45, 0.46, 0.5)),
                        ));
                        for kind in MarkerKind::ALL {
                            let full = kind == MarkerKind::Simulated;
                            track.spawn((
                                Node {
                                    position_type: PositionType::Absolute,
                                    left: Val::Percent(50.0),
                                    width: Val::Px(kind.width_px()),
                                    height: Val::Percent(if full { 100.0 } else { 70.0 }),
                                    top: Val::Percent(if full { 0.0 } else { 15.0 }),
                                    ..default()
                                },
                                BackgroundColor(kind.color()),
                                Visibility::Hidden,
                                Marker { joint: j, kind },
                            ));
                        }
                    });
                    for v in InertiaVariant::ALL {
                        row.spawn((
                            cell("", 13.0, variant_color(v), ERR_PX),
                            HudText::Error {
                                joint: j,
                                variant: v,
                            },
                        ));
                    }
                });
        }
        p.spawn((text("", 12.0, dim), HudText::Scale));
        p.spawn((text("", 13.0, white), HudText::Norm));
    });
    // velocity plot, bottom right
    let size = Extent3d {
        width: PLOT_SIZE.0,
        height: PLOT_SIZE.1,
        depth_or_array_layers: 1,
    };
    let image = images.add(Image::new_fill(
        size,
        TextureDimension::D2,
        &[18, 20, 26, 255],
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::default(),
    ));
    commands
        .spawn((
            Node {
                position_type: PositionType::Absolute,
                bottom: Val::Px(8.0),
                right: Val::Px(8.0),
                padding: UiRect::all(Val::Px(6.0)),
                flex_direction: FlexDirection::Column,
                row_gap: Val::Px(4.0),
                max_width: Val::Px(PLOT_SIZE.0 as f32 + 12.0),
                ..default()
            },
            BackgroundColor(PANEL),
        ))
        .with_children(|p| {
            p.spawn(text(
                "Joint velocities [deg/s]; dashed: fitted gross q'+ (cubic, 100 ms)",
                12.0,
                dim,
            ));
            p.spawn(Node {
                flex_direction: FlexDirection::Row,
                column_gap: Val::Px(8.0),
                ..default()
            })
            .with_children(|row| {
                for j in 0..n {
                    let [r, g, b] = joint_color(j);
                    row.spawn(text(format!("J{}", j + 1), 12.0, Color::srgb_u8(r, g, b)));
                }
                row.spawn(text("x prediction  | impact", 12.0, dim));
            });
            p.spawn((
                ImageNode::new(image.clone()),
                Node {
                    width: Val::Px(PLOT_SIZE.0 as f32),
                    height: Val::Px(PLOT_SIZE.1 as f32),
                    ..default()
                },
            ));
        });
    commands.insert_resource(LivePlot {
        image,
        rgb: vec![0; (PLOT_SIZE.0 * PLOT_SIZE.1 * 3) as usize],
        last_draw: f64::NEG_INFINITY,
        drawn: (None, 0),
        t: Vec::new(),
        qdot: Vec::new(),
    });
}
