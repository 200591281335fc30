//! The `/scene` entities: obstacles, bounds, robot and movers as Foxglove
//! primitives.

use ftrnav_map::{Mover, Shape};

use crate::foxglove::{
    self, ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, KeyValuePair, SceneEntity, Timestamp,
    TriangleListPrimitive, Vector3,
};

pub(super) const WORLD: &str = "world";
pub(super) const ROBOT: &str = "robot";
pub(super) const OBSTACLE_HEIGHT: f32 = 0.5;
pub(super) const ROBOT_HEIGHT: f32 = 0.3;
pub(super) const OBSTACLE_COLOR: Color = Color::rgba(0.55, 0.55, 0.6, 1.0);
pub(super) const BOUNDS_COLOR: Color = Color::rgba(0.3, 0.3, 0.3, 1.0);
pub(super) const MOVER_COLOR: Color = Color::rgba(1.0, 0.55, 0.1, 1.0);
pub(super) const ROBOT_COLOR: Color = Color::rgba(0.2, 0.45, 0.9, 1.0);

/// A map shape as a `world`-frame entity, `OBSTACLE_HEIGHT` tall.
pub(super) fn shape_entity(ts: Timestamp, id: &str, shape: &Shape, color: Color, episode: u32) -> SceneEntity {
    let h = OBSTACLE_HEIGHT;
    let mut e = SceneEntity::new(ts, WORLD, id);
    e.metadata = episode_tag(episode);
    match shape {
        Shape::Box { center, size, angle_deg } => e.cubes.push(CubePrimitive {
            pose: foxglove::Pose::planar(center[0], center[1], h / 2.0, angle_deg.to_radians()),
            size: Vector3::new(size[0], size[1], h),
            color,
        }),
        Shape::Disc { center, radius } => e.cylinders.push(CylinderPrimitive {
            pose: foxglove::Pose::planar(center[0], center[1], h / 2.0, 0.0),
            size: Vector3::new(2.0 * radius, 2.0 * radius, h),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color,
        }),
        Shape::Wall { from, to, thickness } => {
            let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
            e.cubes.push(CubePrimitive {
                pose: foxglove::Pose::planar((from[0] + to[0]) / 2.0, (from[1] + to[1]) / 2.0, h / 2.0, dy.atan2(dx)),
                size: Vector3::new(dx.hypot(dy), *thickness, h),
                color,
            })
        }
        Shape::Polygon { points } => e.triangles.push(prism(points, h, color)),
    }
    e
}

/// A convex polygon (validated maps hold only convex ones) extruded to
/// height `h`: a triangle fan on top and two triangles per side.
fn prism(points: &[[f32; 2]], h: f32, color: Color) -> TriangleListPrimitive {
    let v = |p: [f32; 2], z: f32| Vector3::new(p[0], p[1], z);
    let mut tri = Vec::with_capacity(3 * (3 * points.len()));
    for i in 1..points.len().saturating_sub(1) {
        tri.extend([v(points[0], h), v(points[i], h), v(points[i + 1], h)]);
    }
    for (i, &a) in points.iter().enumerate() {
        let b = points[(i + 1) % points.len()];
        tri.extend([v(a, 0.0), v(b, 0.0), v(b, h), v(a, 0.0), v(b, h), v(a, h)]);
    }
    TriangleListPrimitive {
        pose: foxglove::Pose::IDENTITY,
        points: tri,
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// The robot's disc and a heading arrow, locked to the `robot` frame.
pub(super) fn robot_entity(ts: Timestamp, radius: f32, episode: u32) -> SceneEntity {
    let mut e = SceneEntity::new(ts, ROBOT, "robot");
    e.frame_locked = true;
    e.metadata = episode_tag(episode);
    e.cylinders.push(CylinderPrimitive {
        pose: foxglove::Pose::planar(0.0, 0.0, ROBOT_HEIGHT / 2.0, 0.0),
        size: Vector3::new(2.0 * radius, 2.0 * radius, ROBOT_HEIGHT),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: ROBOT_COLOR,
    });
    e.arrows.push(ArrowPrimitive {
        pose: foxglove::Pose::planar(0.0, 0.0, ROBOT_HEIGHT + 0.05, 0.0),
        shaft_length: f64::from(radius),
        shaft_diameter: 0.05,
        head_length: f64::from(radius) / 2.0,
        head_diameter: 0.12,
        color: ROBOT_COLOR,
    });
    e
}

/// Every mover at step `t`, as entities `mover/<i>`.
pub(super) fn mover_entities(movers: &[Mover], ts: Timestamp, t: f32, episode: u32) -> Vec<SceneEntity> {
    movers
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let p = m.position_at(t);
            shape_entity(ts, &format!("mover/{i}"), &m.shape.translated([p.x, p.y]), MOVER_COLOR, episode)
        })
        .collect()
}

/// The `episode` key of an entity's metadata.
pub(super) fn episode_tag(index: u32) -> Vec<KeyValuePair> {
    vec![KeyValuePair { key: "episode".into(), value: index.to_string() }]
}
