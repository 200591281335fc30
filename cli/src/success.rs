//! The success-rate test of §4.4 on the first pairs of a map (Fig. 10's by
//! default), through [`ftrnav_world::success_rate`].

use anyhow::{Result, bail};
use ftrnav_map::Map;
use ftrnav_world::{Controller, SuccessStats, World};

/// Runs the first `pairs` tasks of `map` (its fixed and seeded pairs) in
/// parallel with controllers from `make`.
pub fn success_rate<F>(map: &Map, pairs: usize, make: F) -> Result<SuccessStats>
where
    F: Fn() -> Box<dyn Controller> + Sync,
{
    let tasks = map.pairs(&map.robot_profile())?;
    if tasks.len() < pairs {
        bail!("{}: has {} start–goal pairs, {pairs} asked", map.source.display(), tasks.len());
    }
    let tasks: Vec<_> = tasks.into_iter().take(pairs).map(|t| (0, t)).collect();
    Ok(ftrnav_world::success_rate(&[World::new(map)?], &tasks, make)?)
}
