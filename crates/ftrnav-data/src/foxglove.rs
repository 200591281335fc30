//! Foxglove's message types, as their published JSON Schemas and as serde
//! structs that serialise to messages valid against them.
//!
//! The schema texts are Foxglove's own (`schemas/jsonschema/*.json` of
//! `foxglove/foxglove-sdk`, the files that `@foxglove/schemas` publishes),
//! embedded verbatim less two optional top-level properties that newer
//! releases added, `message_id` and `lineage`: in `LaserScan` and
//! `SceneUpdate` `lineage` is a `$ref` to a sibling file
//! (`LineageInfo.json`) that cannot resolve inside a self-contained MCAP
//! schema record, and ftrnav writes neither. Every other field, type,
//! description and `required` list is as published, so what validates here
//! validates against the full schemas too.
//!
//! Only the fields ftrnav fills are modelled as Rust data; a primitive kind
//! the schema requires but ftrnav never draws (`texts`, `models`) is still
//! written, as an empty list.
//!
//! Numbers: Foxglove's fields are doubles. ftrnav's values are `f32`, so
//! [`wide`] widens an `f32` to the `f64` of its shortest decimal: the JSON
//! then reads `0.1`, not `0.10000000149011612`, and parses back as `f32`
//! to the very same value.

use serde::Serialize;

/// Schema name and JSON Schema of `foxglove.LaserScan`.
pub const LASER_SCAN: (&str, &str) = ("foxglove.LaserScan", include_str!("schemas/foxglove.LaserScan.json"));
/// Schema name and JSON Schema of `foxglove.FrameTransform`.
pub const FRAME_TRANSFORM: (&str, &str) =
    ("foxglove.FrameTransform", include_str!("schemas/foxglove.FrameTransform.json"));
/// Schema name and JSON Schema of `foxglove.PosesInFrame`.
pub const POSES_IN_FRAME: (&str, &str) = ("foxglove.PosesInFrame", include_str!("schemas/foxglove.PosesInFrame.json"));
/// Schema name and JSON Schema of `foxglove.PoseInFrame`.
pub const POSE_IN_FRAME: (&str, &str) = ("foxglove.PoseInFrame", include_str!("schemas/foxglove.PoseInFrame.json"));
/// Schema name and JSON Schema of `foxglove.SceneUpdate`.
pub const SCENE_UPDATE: (&str, &str) = ("foxglove.SceneUpdate", include_str!("schemas/foxglove.SceneUpdate.json"));

/// Every embedded Foxglove schema, as `(name, JSON Schema)`.
pub const SCHEMAS: [(&str, &str); 5] = [LASER_SCAN, FRAME_TRANSFORM, POSES_IN_FRAME, POSE_IN_FRAME, SCENE_UPDATE];

/// The `f64` nearest the shortest decimal that prints `x`: serialised, it
/// reads as `x` would print, and it parses back as `f32` to exactly `x`.
pub fn wide(x: f32) -> f64 {
    // Display of an f32 is its shortest round-trip decimal; re-parsing it
    // as f64 cannot fail for a finite value. Non-finite values have no JSON
    // form anyway (serde_json writes null), so they pass through as is.
    if x.is_finite() { x.to_string().parse().unwrap_or(f64::from(x)) } else { f64::from(x) }
}

/// `time`: seconds and nanoseconds since the epoch (here: since the log's
/// simulated time 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Timestamp {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds, 0 … 999 999 999.
    pub nsec: u32,
}

impl Timestamp {
    /// From a log time in nanoseconds.
    pub fn from_ns(ns: u64) -> Self {
        Timestamp { sec: u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX), nsec: (ns % 1_000_000_000) as u32 }
    }
}

/// `duration`: seconds and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, 0 … 999 999 999.
    pub nsec: u32,
}

/// `foxglove.Vector3` (also used for sizes and scales).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Vector3 {
    /// A vector from `f32` components (see [`wide`]).
    pub fn new(x: f32, y: f32, z: f32) -> Self {
        Vector3 { x: wide(x), y: wide(y), z: wide(z) }
    }
}

/// `foxglove.Point3`.
pub type Point3 = Vector3;

/// `foxglove.Quaternion`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Quaternion = Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 };

    /// A rotation by `theta` radians about +z (counter-clockwise seen from
    /// above, as ftrnav's headings).
    pub fn yaw(theta: f32) -> Self {
        let (s, c) = (f64::from(theta) / 2.0).sin_cos();
        Quaternion { x: 0.0, y: 0.0, z: s, w: c }
    }
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion::IDENTITY
    }
}

/// `foxglove.Pose`: position and orientation.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Pose {
    /// Position.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// The identity pose.
    pub const IDENTITY: Pose = Pose { position: Vector3 { x: 0.0, y: 0.0, z: 0.0 }, orientation: Quaternion::IDENTITY };

    /// A planar pose at height `z`, heading `theta` about +z.
    pub fn planar(x: f32, y: f32, z: f32, theta: f32) -> Self {
        Pose { position: Vector3::new(x, y, z), orientation: Quaternion::yaw(theta) }
    }
}

/// `foxglove.Color`, components in 0 … 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha.
    pub a: f64,
}

impl Color {
    /// A colour from its components.
    pub const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Self {
        Color { r, g, b, a }
    }
}

/// `foxglove.LaserScan`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LaserScan {
    /// Time of the scan.
    pub timestamp: Timestamp,
    /// Frame of the scan.
    pub frame_id: String,
    /// Origin of the scan in `frame_id`.
    pub pose: Pose,
    /// Bearing of the first range (rad).
    pub start_angle: f64,
    /// Bearing of the last range (rad).
    pub end_angle: f64,
    /// Ranges at equally spaced bearings from `start_angle` to `end_angle`
    /// (kept `f32`: serialised shortest, they parse back exactly).
    pub ranges: Vec<f32>,
    /// Intensities (ftrnav's lidar has none: empty).
    pub intensities: Vec<f32>,
}

/// `foxglove.FrameTransform`: where `child_frame_id` is in `parent_frame_id`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameTransform {
    /// Time of the transform.
    pub timestamp: Timestamp,
    /// Parent frame.
    pub parent_frame_id: String,
    /// Child frame.
    pub child_frame_id: String,
    /// Child origin in the parent frame.
    pub translation: Vector3,
    /// Child orientation in the parent frame.
    pub rotation: Quaternion,
}

/// `foxglove.PoseInFrame`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PoseInFrame {
    /// Time of the pose.
    pub timestamp: Timestamp,
    /// Frame of the pose.
    pub frame_id: String,
    /// The pose.
    pub pose: Pose,
}

/// `foxglove.PosesInFrame`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PosesInFrame {
    /// Time of the poses.
    pub timestamp: Timestamp,
    /// Frame of the poses.
    pub frame_id: String,
    /// The poses.
    pub poses: Vec<Pose>,
}

/// `foxglove.SceneUpdate`: deletions first, then entities added or
/// replaced (by id).
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct SceneUpdate {
    /// Entities to delete.
    pub deletions: Vec<SceneEntityDeletion>,
    /// Entities to add or replace.
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.SceneEntityDeletion`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneEntityDeletion {
    /// Only entities older than this are deleted.
    pub timestamp: Timestamp,
    /// 0 = the entity `id`, 1 = every entity on the topic.
    #[serde(rename = "type")]
    pub kind: u8,
    /// The id for `kind` 0.
    pub id: String,
}

impl SceneEntityDeletion {
    /// `type` MATCHING_ID.
    pub const MATCHING_ID: u8 = 0;
    /// `type` ALL.
    pub const ALL: u8 = 1;

    /// Deletes every entity on the topic older than `timestamp`.
    pub fn all(timestamp: Timestamp) -> Self {
        SceneEntityDeletion { timestamp, kind: Self::ALL, id: String::new() }
    }
}

/// `foxglove.KeyValuePair`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// `foxglove.SceneEntity`: a set of primitives sharing a frame and an id.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneEntity {
    /// Time of the entity.
    pub timestamp: Timestamp,
    /// Frame of every primitive.
    pub frame_id: String,
    /// Identifier; a later entity with the same id on the topic replaces it.
    pub id: String,
    /// Zero: until replaced or deleted.
    pub lifetime: Duration,
    /// Follow `frame_id` as it moves (true) or stay put in the fixed frame.
    pub frame_locked: bool,
    /// Free key–value pairs.
    pub metadata: Vec<KeyValuePair>,
    /// Arrows.
    pub arrows: Vec<ArrowPrimitive>,
    /// Boxes.
    pub cubes: Vec<CubePrimitive>,
    /// Spheres.
    pub spheres: Vec<SpherePrimitive>,
    /// Cylinders.
    pub cylinders: Vec<CylinderPrimitive>,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Triangle lists.
    pub triangles: Vec<TriangleListPrimitive>,
    /// Text labels.
    pub texts: Vec<TextPrimitive>,
    /// 3D models (ftrnav writes none).
    pub models: Vec<ModelPrimitive>,
}

impl SceneEntity {
    /// An empty entity: no primitives, no metadata, infinite lifetime.
    pub fn new(timestamp: Timestamp, frame_id: &str, id: &str) -> Self {
        SceneEntity {
            timestamp,
            frame_id: frame_id.to_string(),
            id: id.to_string(),
            lifetime: Duration::default(),
            frame_locked: false,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }
}

/// `foxglove.ArrowPrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArrowPrimitive {
    /// Tail position; identity orientation points along +x.
    pub pose: Pose,
    /// Shaft length.
    pub shaft_length: f64,
    /// Shaft diameter.
    pub shaft_diameter: f64,
    /// Head length.
    pub head_length: f64,
    /// Head diameter.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CubePrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CubePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Size along each axis.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.SpherePrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpherePrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Diameter along each axis.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CylinderPrimitive` (axis along z).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CylinderPrimitive {
    /// Centre and orientation.
    pub pose: Pose,
    /// Bounding-box size.
    pub size: Vector3,
    /// Bottom face diameter as a fraction of the box (1 = cylinder).
    pub bottom_scale: f64,
    /// Top face diameter as a fraction of the box (1 = cylinder).
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.LinePrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinePrimitive {
    /// 0 strip, 1 loop, 2 list.
    #[serde(rename = "type")]
    pub kind: u8,
    /// Origin of the points.
    pub pose: Pose,
    /// Thickness (m unless `scale_invariant`).
    pub thickness: f64,
    /// Thickness in screen pixels.
    pub scale_invariant: bool,
    /// The points.
    pub points: Vec<Point3>,
    /// Colour of the whole line.
    pub color: Color,
    /// Per-point colours (empty: use `color`).
    pub colors: Vec<Color>,
    /// Indices into `points` (empty: all, in order).
    pub indices: Vec<u32>,
}

impl LinePrimitive {
    /// `type` LINE_STRIP.
    pub const STRIP: u8 = 0;
    /// `type` LINE_LOOP.
    pub const LOOP: u8 = 1;
    /// `type` LINE_LIST.
    pub const LIST: u8 = 2;
}

/// `foxglove.TriangleListPrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TriangleListPrimitive {
    /// Origin of the points.
    pub pose: Pose,
    /// Vertices, three per triangle (or indexed by `indices`).
    pub points: Vec<Point3>,
    /// Colour of the whole shape.
    pub color: Color,
    /// Per-vertex colours (empty: use `color`).
    pub colors: Vec<Color>,
    /// Indices into `points` (empty: all, in order).
    pub indices: Vec<u32>,
}

/// `foxglove.TextPrimitive`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TextPrimitive {
    /// Centre of the text box.
    pub pose: Pose,
    /// Always face the camera.
    pub billboard: bool,
    /// Height of one line.
    pub font_size: f64,
    /// `font_size` in screen pixels.
    pub scale_invariant: bool,
    /// Colour.
    pub color: Color,
    /// The text.
    pub text: String,
}

/// `foxglove.ModelPrimitive` (modelled for completeness; ftrnav writes none).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModelPrimitive {
    /// Origin of the model.
    pub pose: Pose,
    /// Scale along each axis.
    pub scale: Vector3,
    /// Colour used when `override_color`.
    pub color: Color,
    /// Use `color` instead of the model's materials.
    pub override_color: bool,
    /// Where the model file is.
    pub url: String,
    /// Media type of `data`.
    pub media_type: String,
    /// Embedded model, base64.
    pub data: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wide_prints_like_the_f32_and_parses_back_exactly() {
        for x in [0.1f32, 1.0 / 3.0, -2.5, 5.0, 1e-7, 123_456.79, f32::MAX, f32::MIN_POSITIVE] {
            let text = serde_json::to_string(&wide(x)).unwrap_or_default();
            assert_eq!(text.parse::<f32>().ok(), Some(x), "{x} -> {text}");
            assert_eq!(serde_json::from_str::<f32>(&text).ok(), Some(x), "{x} -> {text}");
        }
        assert_eq!(serde_json::to_string(&wide(0.1)).unwrap_or_default(), "0.1");
    }

    #[test]
    fn schemas_are_json_and_titled_by_their_name() {
        for (name, text) in SCHEMAS {
            let v: serde_json::Value = serde_json::from_str(text).unwrap_or_default();
            assert_eq!(v["title"], name);
            assert!(!text.contains("$ref"), "{name} must be self-contained");
        }
    }

    #[test]
    fn yaw_quaternion_is_a_unit_rotation_about_z() {
        let q = Quaternion::yaw(std::f32::consts::FRAC_PI_2);
        assert!(
            (q.z - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-7
                && (q.w - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-7
        );
        assert_eq!(Timestamp::from_ns(3_000_000_007), Timestamp { sec: 3, nsec: 7 });
    }
}
