//! `ftrnav map info`, `ftrnav map render` and `ftrnav map generate`.

use std::process::ExitCode;

use anyhow::{Context, Result};

use crate::args::MapCommand;

/// Runs a map subcommand.
pub fn run(cmd: MapCommand) -> Result<ExitCode> {
    match cmd {
        MapCommand::Info { file, scale } => {
            let map = ftrnav_map::load(&file, scale)?;
            let profile = map.robot_profile();
            let pairs = map.pairs(&profile)?;
            let [w, h] = map.bounds.size();
            let mut kinds = std::collections::BTreeMap::<&str, usize>::new();
            for o in &map.obstacles {
                *kinds.entry(o.kind()).or_default() += 1;
            }
            let kinds: Vec<String> = kinds.iter().map(|(k, n)| format!("{n} {k}")).collect();
            let mut lines = vec![
                format!("file         {}", file.display()),
                format!("name         {}", map.name),
                format!(
                    "bounds       [{}, {}] – [{}, {}]  ({w} × {h} m)",
                    map.bounds.min[0], map.bounds.min[1], map.bounds.max[0], map.bounds.max[1]
                ),
                format!(
                    "obstacles    {}{}",
                    map.obstacles.len(),
                    if kinds.is_empty() { String::new() } else { format!(" ({})", kinds.join(", ")) }
                ),
                format!("unmapped     {}", map.unmapped.len()),
                format!("movers       {}", map.movers.len()),
                format!(
                    "pairs        {} ({} fixed, {} sampled)",
                    pairs.len(),
                    map.pairs.len(),
                    pairs.len() - map.pairs.len()
                ),
                format!(
                    "robot        radius {} m, wheel base {} m, goal radius {} m, {} steps, lidar {} beams / {}° / {} m",
                    profile.radius,
                    profile.wheel_base,
                    profile.goal_radius,
                    profile.max_steps,
                    profile.lidar.beams,
                    profile.lidar.fov_deg,
                    profile.lidar.range
                ),
            ];
            for (i, m) in map.movers.iter().enumerate() {
                lines.push(format!(
                    "mover[{i}]     {} {}: {} waypoints, {} m/step, {:?}",
                    m.name,
                    m.shape.kind(),
                    m.waypoints.len(),
                    m.speed,
                    m.mode
                ));
            }
            if !map.description.is_empty() {
                lines.push(format!("description  {}", map.description.trim()));
            }
            #[allow(clippy::print_stdout)]
            for l in lines {
                println!("{l}");
            }
            Ok(ExitCode::SUCCESS)
        }
        MapCommand::Render { file, output, scale, pairs } => {
            let map = ftrnav_map::load(&file, scale)?;
            let tasks = map.pairs(&map.robot_profile())?;
            let n = pairs.unwrap_or(tasks.len()).min(tasks.len());
            let fig = ftrnav_plot::MapFigure {
                map: &map,
                title: Some(map.name.clone()),
                paths: Vec::new(),
                tasks: tasks[..n].iter().map(|t| ([t.start.x, t.start.y], t.goal)).collect(),
                ..ftrnav_plot::MapFigure::new(&map)
            };
            ftrnav_plot::render_map(&fig, &output)?;
            Ok(ExitCode::SUCCESS)
        }
        MapCommand::Generate { kind, seed, count, pairs, split, movers, unmapped, out, render } => {
            let kind = ftrnav_map::WorldKind::from_name(&kind).ok_or_else(|| anyhow::anyhow!("--kind {kind}"))?;
            let split = match split.as_str() {
                "validation" => ftrnav_map::Split::Validation,
                "test" => ftrnav_map::Split::Test,
                _ => ftrnav_map::Split::Train,
            };
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            for k in 0..count {
                let mut map = ftrnav_map::generate(kind, seed + k, pairs, split);
                let placed = ftrnav_map::add_movers(&mut map, movers, seed + k);
                if placed < movers {
                    anyhow::bail!("{}: room for only {placed} of the {movers} movers asked for", map.name);
                }
                if let Some(density) = unmapped {
                    let keep: Vec<[f32; 2]> = map.pairs.iter().flat_map(|p| [p.start, p.goal]).collect();
                    ftrnav_map::add_unmapped(&mut map, density, seed + k, &keep)
                        .with_context(|| format!("--unmapped {density}"))?;
                }
                let path = out.join(format!("{}.toml", map.name));
                map.save(&path)?;
                if render {
                    let tasks = map.pairs(&map.robot_profile())?;
                    let fig = ftrnav_plot::MapFigure {
                        map: &map,
                        title: Some(map.name.clone()),
                        paths: Vec::new(),
                        tasks: tasks.iter().map(|t| ([t.start.x, t.start.y], t.goal)).collect(),
                        ..ftrnav_plot::MapFigure::new(&map)
                    };
                    ftrnav_plot::render_map(&fig, &path.with_extension("svg"))?;
                }
                #[allow(clippy::print_stdout)]
                {
                    println!("{}", path.display());
                }
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}
