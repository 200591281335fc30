//! `--live`: starting the Foxglove live view and saying where it is.

use std::sync::Arc;

use anyhow::Result;
use ftrnav_data::LiveView;

use crate::args::LiveArgs;

/// The live view `--live` asks for, started, its address on stderr.
pub fn start(args: &LiveArgs) -> Result<Option<Arc<LiveView>>> {
    let Some(addr) = &args.live else { return Ok(None) };
    let view = LiveView::start(addr, args.live_rate).map_err(|e| anyhow::anyhow!("--live: {e}"))?;
    #[allow(clippy::print_stderr)]
    {
        eprintln!(
            "live view on {} at {} steps/s (Foxglove: Open connection → Foxglove WebSocket; or {})",
            view.url(),
            view.rate(),
            view.app_url()
        );
    }
    Ok(Some(Arc::new(view)))
}
