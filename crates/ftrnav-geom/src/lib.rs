//! Geometry and lidar for ftrnav.
//!
//! This crate knows nothing about robots or episodes. It provides:
//!
//! - [`Shape`]: the obstacle shapes a map can hold (rotated box, disc,
//!   convex polygon, wall segment with thickness), turned into `parry2d`
//!   shapes by [`Shape::to_placed`];
//! - [`StaticScene`]: every static obstacle of a world in one `parry2d`
//!   bounding-volume hierarchy, for fast ray casts (boxes, walls and
//!   discs are cast by parry2d's arithmetic written out: the same bits,
//!   2.5× faster for a whole scan; a fan tests each obstacle only with the
//!   beams inside its angular extent, found in plain arithmetic within a
//!   margin, since any superset of those beams gives the same distances);
//! - [`Lidar`]: a planar range scanner with the paper's defaults (37 beams
//!   from −90° to +90°, 5 m range), optional seeded Gaussian noise, and the
//!   grouping of beams into the five sectors L, LM, M, RM, R;
//! - [`round_i64`], [`floor_i64`], [`ceil_i64`]: `f32` to grid index
//!   without the C library call that `f32::round` is on the baseline
//!   x86-64 target (the same integers).
//!
//! Angles follow the usual mathematical convention: counter-clockwise is
//! positive, so a beam at +90° looks to the robot's left.
//!
//! ```
//! use ftrnav_geom::{Lidar, LidarConfig, Pose, Shape, StaticScene};
//!
//! // A wall 3 m in front of a robot at the origin that faces +x.
//! let wall = Shape::Wall { from: [3.0, -5.0], to: [3.0, 5.0], thickness: 0.2 };
//! let scene = StaticScene::new(&[wall.to_placed().unwrap()]);
//! let lidar = Lidar::new(LidarConfig::default()).unwrap();
//! let mut scan = vec![0.0; lidar.beam_count()];
//! lidar.scan(&scene, &[], Pose::new(0.0, 0.0, 0.0), None, &mut scan);
//! // The middle beam looks straight ahead and hits the wall's near face.
//! assert!((scan[18] - 2.9).abs() < 1e-4);
//! let sectors = lidar.sectors(&scan);
//! assert!((sectors.m - 2.9).abs() < 1e-4);
//! ```

mod error;
mod lidar;
mod pose;
mod rounding;
mod scene;
mod shape;

pub use error::GeomError;
pub use lidar::{Lidar, LidarConfig, Sector, Sectors};
pub use pose::{Pose, wrap_angle};
pub use rounding::{ceil_i64, floor_i64, round_i64};
pub use scene::{Fan, StaticScene};
pub use shape::{PlacedShape, Shape};

/// Re-exported `parry2d` math and shape types, so downstream crates use the
/// exact versions this crate was built with.
pub use parry2d;
pub use parry2d::math::{Pose2, Real, Rot2, Vec2};
