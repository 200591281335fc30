//! Obstacle shapes as map files write them (boxes, discs, walls, polygons) and
//! their parry2d forms.

use parry2d::bounding_volume::Aabb;
use parry2d::query::Ray;
use parry2d::shape::{Ball, ConvexPolygon, Cuboid, SharedShape};
use serde::{Deserialize, Serialize};

use crate::{GeomError, Pose2, Vec2};

/// An obstacle shape as written in a map file. Coordinates are metres;
/// for a moving obstacle they are relative to the mover's reference point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Shape {
    /// A rectangle `size = [width, height]` centred on `center`, rotated
    /// counter-clockwise by `angle_deg` degrees.
    Box {
        /// Centre (m).
        center: [f32; 2],
        /// Full width and height (m).
        size: [f32; 2],
        /// Counter-clockwise rotation (degrees).
        #[serde(default)]
        angle_deg: f32,
    },
    /// A disc (a column, a round table).
    Disc {
        /// Centre (m).
        center: [f32; 2],
        /// Radius (m).
        radius: f32,
    },
    /// A convex polygon given by its corners in order (either winding).
    Polygon {
        /// Corners (m).
        points: Vec<[f32; 2]>,
    },
    /// A straight wall from `from` to `to` with square ends, `thickness`
    /// metres across, centred on the segment.
    Wall {
        /// One end of the centre line (m).
        from: [f32; 2],
        /// The other end (m).
        to: [f32; 2],
        /// Full thickness (m).
        thickness: f32,
    },
}

/// A `parry2d` shape at a pose: what the ray casts and collision queries use.
#[derive(Clone)]
pub struct PlacedShape {
    /// World pose of the shape's local frame.
    pub pose: Pose2,
    /// The shape in its local frame.
    pub shape: SharedShape,
}

impl std::fmt::Debug for PlacedShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlacedShape").field("pose", &self.pose).field("shape_type", &self.shape.shape_type()).finish()
    }
}

impl PlacedShape {
    /// Bounding box in world coordinates.
    pub fn aabb(&self) -> Aabb {
        self.shape.compute_aabb(&self.pose)
    }

    /// Distance along a unit-direction ray to the first hit, if within
    /// `max`. A ray starting inside the shape hits at 0.
    #[inline]
    pub fn cast_ray(&self, ray: &Ray, max: f32) -> Option<f32> {
        self.shape.cast_ray(&self.pose, ray, max, true)
    }

    /// The same shape carried by the rigid motion `by` (applied after the
    /// shape's own pose): how a mover's local shape is put in the world.
    pub fn moved(&self, by: &Pose2) -> Self {
        Self { pose: *by * self.pose, shape: self.shape.clone() }
    }
}

fn finite(what: &'static str, v: &[f32]) -> Result<(), GeomError> {
    if v.iter().all(|x| x.is_finite()) { Ok(()) } else { Err(GeomError::NotFinite { what }) }
}

fn positive(what: &'static str, v: f32) -> Result<(), GeomError> {
    if v > 0.0 { Ok(()) } else { Err(GeomError::NotPositive { what, value: v }) }
}

impl Shape {
    /// Checks sizes and coordinates; returns the first problem found.
    pub fn validate(&self) -> Result<(), GeomError> {
        self.to_placed().map(|_| ())
    }

    /// A short name of the variant, for messages and summaries.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Box { .. } => "box",
            Shape::Disc { .. } => "disc",
            Shape::Polygon { .. } => "polygon",
            Shape::Wall { .. } => "wall",
        }
    }

    /// The shape moved by `d` metres (used by importers and tests).
    pub fn translated(&self, d: [f32; 2]) -> Shape {
        let add = |p: [f32; 2]| [p[0] + d[0], p[1] + d[1]];
        match self {
            Shape::Box { center, size, angle_deg } => {
                Shape::Box { center: add(*center), size: *size, angle_deg: *angle_deg }
            }
            Shape::Disc { center, radius } => Shape::Disc { center: add(*center), radius: *radius },
            Shape::Polygon { points } => Shape::Polygon { points: points.iter().map(|p| add(*p)).collect() },
            Shape::Wall { from, to, thickness } => {
                Shape::Wall { from: add(*from), to: add(*to), thickness: *thickness }
            }
        }
    }

    /// Points along the shape's boundary, no farther apart than `spacing`
    /// metres (every corner included): what a sensor that saw the whole
    /// outline would report. A disc gets at least 8 points.
    pub fn outline(&self, spacing: f32) -> Vec<[f32; 2]> {
        let spacing = if spacing > 0.0 { spacing } else { f32::INFINITY };
        let rectangle = |c: [f32; 2], half: [f32; 2], angle: f32| {
            let (s, co) = angle.sin_cos();
            [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]].map(|[a, b]: [f32; 2]| {
                let (x, y) = (a * half[0], b * half[1]);
                [c[0] + co * x - s * y, c[1] + s * x + co * y]
            })
        };
        let corners: Vec<[f32; 2]> = match self {
            Shape::Box { center, size, angle_deg } => {
                rectangle(*center, [size[0] / 2.0, size[1] / 2.0], angle_deg.to_radians()).to_vec()
            }
            Shape::Wall { from, to, thickness } => {
                let d = [to[0] - from[0], to[1] - from[1]];
                let centre = [(from[0] + to[0]) / 2.0, (from[1] + to[1]) / 2.0];
                rectangle(centre, [d[0].hypot(d[1]) / 2.0, thickness / 2.0], d[1].atan2(d[0])).to_vec()
            }
            Shape::Polygon { points } => points.clone(),
            Shape::Disc { center, radius } => {
                let n = ((std::f32::consts::TAU * radius / spacing).ceil() as usize).clamp(8, 4096);
                return (0..n)
                    .map(|k| {
                        let a = std::f32::consts::TAU * k as f32 / n as f32;
                        [center[0] + radius * a.cos(), center[1] + radius * a.sin()]
                    })
                    .collect();
            }
        };
        let mut out = Vec::new();
        for (i, &a) in corners.iter().enumerate() {
            let b = corners[(i + 1) % corners.len()];
            let n = (((b[0] - a[0]).hypot(b[1] - a[1]) / spacing).ceil() as usize).clamp(1, 4096);
            out.extend((0..n).map(|k| {
                let t = k as f32 / n as f32;
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            }));
        }
        out
    }

    /// Builds the `parry2d` shape, validating the description.
    pub fn to_placed(&self) -> Result<PlacedShape, GeomError> {
        match self {
            Shape::Box { center, size, angle_deg } => {
                finite("box center", center)?;
                finite("box size", size)?;
                finite("box angle_deg", &[*angle_deg])?;
                positive("box width", size[0])?;
                positive("box height", size[1])?;
                Ok(PlacedShape {
                    pose: Pose2::new(Vec2::from(*center), angle_deg.to_radians()),
                    shape: SharedShape::new(Cuboid::new(Vec2::new(size[0] / 2.0, size[1] / 2.0))),
                })
            }
            Shape::Disc { center, radius } => {
                finite("disc center", center)?;
                finite("disc radius", &[*radius])?;
                positive("disc radius", *radius)?;
                Ok(PlacedShape {
                    pose: Pose2::from_translation(Vec2::from(*center)),
                    shape: SharedShape::new(Ball::new(*radius)),
                })
            }
            Shape::Polygon { points } => {
                if points.len() < 3 {
                    return Err(GeomError::BadPolygon(format!("needs at least 3 points, got {}", points.len())));
                }
                for p in points {
                    finite("polygon point", p)?;
                }
                let n = points.len() as f32;
                let centroid = points.iter().fold(Vec2::ZERO, |acc, p| acc + Vec2::from(*p)) / n;
                let local: Vec<Vec2> = points.iter().map(|p| Vec2::from(*p) - centroid).collect();
                check_convex(&local)?;
                let poly = ConvexPolygon::from_convex_hull(&local)
                    .ok_or_else(|| GeomError::BadPolygon("points are collinear".into()))?;
                Ok(PlacedShape { pose: Pose2::from_translation(centroid), shape: SharedShape::new(poly) })
            }
            Shape::Wall { from, to, thickness } => {
                finite("wall from", from)?;
                finite("wall to", to)?;
                finite("wall thickness", &[*thickness])?;
                positive("wall thickness", *thickness)?;
                let (a, b) = (Vec2::from(*from), Vec2::from(*to));
                let d = b - a;
                let len = d.length();
                if len <= 1e-6 {
                    return Err(GeomError::DegenerateWall);
                }
                Ok(PlacedShape {
                    pose: Pose2::new((a + b) / 2.0, d.y.atan2(d.x)),
                    shape: SharedShape::new(Cuboid::new(Vec2::new(len / 2.0, thickness / 2.0))),
                })
            }
        }
    }
}

/// Rejects point lists that are not the corners of a convex polygon in
/// order (a self-intersecting or concave outline would silently become its
/// hull, which is not what the map author drew).
fn check_convex(points: &[Vec2]) -> Result<(), GeomError> {
    let n = points.len();
    let mut sign = 0.0f32;
    for i in 0..n {
        let (a, b, c) = (points[i], points[(i + 1) % n], points[(i + 2) % n]);
        let cross = (b - a).perp_dot(c - b);
        if cross.abs() <= 1e-9 {
            continue;
        }
        if sign == 0.0 {
            sign = cross.signum();
        } else if cross.signum() != sign {
            return Err(GeomError::BadPolygon(format!(
                "points are not the corners of a convex polygon in order (turn reverses at point {})",
                (i + 1) % n
            )));
        }
    }
    if sign == 0.0 {
        return Err(GeomError::BadPolygon("points are collinear".into()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: [f32; 2], d: [f32; 2]) -> Ray {
        Ray::new(Vec2::from(o), Vec2::from(d).normalize())
    }

    #[test]
    fn rotated_box_is_hit_at_its_rotated_face() {
        // A 2x2 box rotated 45° centred at (5, 0): its corner points at -x,
        // at x = 5 - sqrt(2).
        let b = Shape::Box { center: [5.0, 0.0], size: [2.0, 2.0], angle_deg: 45.0 }.to_placed().unwrap();
        let t = b.cast_ray(&ray([0.0, 0.0], [1.0, 0.0]), 10.0).unwrap();
        assert!((t - (5.0 - 2f32.sqrt())).abs() < 1e-4, "{t}");
    }

    #[test]
    fn wall_has_square_ends_and_thickness() {
        let w = Shape::Wall { from: [0.0, 2.0], to: [4.0, 2.0], thickness: 0.4 }.to_placed().unwrap();
        // From below, straight up at x=1: hits the lower face y = 1.8.
        let t = w.cast_ray(&ray([1.0, 0.0], [0.0, 1.0]), 10.0).unwrap();
        assert!((t - 1.8).abs() < 1e-5);
        // Past the end (x = 4.1) misses: square ends, no caps.
        assert!(w.cast_ray(&ray([4.1, 0.0], [0.0, 1.0]), 10.0).is_none());
    }

    #[test]
    fn outlines_lie_on_the_boundary_without_gaps() {
        let shapes = [
            Shape::Box { center: [1.0, -2.0], size: [1.0, 0.4], angle_deg: 30.0 },
            Shape::Wall { from: [0.0, 2.0], to: [3.0, 6.0], thickness: 0.3 },
            Shape::Polygon { points: vec![[0.0, 0.0], [2.0, 0.0], [1.0, 2.0]] },
            Shape::Disc { center: [4.0, 4.0], radius: 0.7 },
        ];
        for shape in &shapes {
            let placed = shape.to_placed().unwrap();
            let points = shape.outline(0.1);
            assert!(points.len() >= 8, "{shape:?}");
            for (i, p) in points.iter().enumerate() {
                let d = placed.shape.distance_to_point(&placed.pose, Vec2::from(*p), false);
                assert!(d < 1e-4, "{shape:?}: point {i} lies {d} m off the boundary");
                let q = points[(i + 1) % points.len()];
                assert!((p[0] - q[0]).hypot(p[1] - q[1]) <= 0.1 + 1e-5, "{shape:?}: gap after point {i}");
            }
        }
    }

    #[test]
    fn polygon_must_be_convex_and_in_order() {
        let ok = Shape::Polygon { points: vec![[0.0, 0.0], [2.0, 0.0], [1.0, 2.0]] };
        assert!(ok.validate().is_ok());
        let cw = Shape::Polygon { points: vec![[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]] };
        assert!(cw.validate().is_ok(), "clockwise winding is fine");
        let concave = Shape::Polygon { points: vec![[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 2.0], [0.0, 2.0]] };
        assert!(matches!(concave.validate(), Err(GeomError::BadPolygon(_))));
        let two = Shape::Polygon { points: vec![[0.0, 0.0], [2.0, 0.0]] };
        assert!(matches!(two.validate(), Err(GeomError::BadPolygon(_))));
    }

    #[test]
    fn bad_sizes_are_rejected() {
        assert!(matches!(
            Shape::Disc { center: [0.0, 0.0], radius: -1.0 }.validate(),
            Err(GeomError::NotPositive { .. })
        ));
        assert!(matches!(
            Shape::Box { center: [f32::NAN, 0.0], size: [1.0, 1.0], angle_deg: 0.0 }.validate(),
            Err(GeomError::NotFinite { .. })
        ));
        assert_eq!(
            Shape::Wall { from: [1.0, 1.0], to: [1.0, 1.0], thickness: 0.1 }.validate(),
            Err(GeomError::DegenerateWall)
        );
    }

    #[test]
    fn unknown_fields_are_rejected_when_parsing() {
        let bad = r#"{"type":"disc","center":[0,0],"radius":1,"colour":"red"}"#;
        let e = serde_json::from_str::<Shape>(bad).unwrap_err().to_string();
        assert!(e.contains("colour"), "{e}");
    }
}
