//! The named random streams of a run.
//!
//! Every random choice of a run comes from ChaCha8 seeded with the run's seed
//! on one of these streams, each used by one consumer, so that adding a
//! consumer (shortcutting a path, say) never changes what another one draws.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Which consumer a random stream belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    /// A fixed-wing planner (FPP or RRT*).
    FwPlanner,
    /// The fixed-wing shortcutter.
    FwSimplifier,
    /// The pruning paper's chain: RRT (node elimination and the optimiser
    /// draw nothing).
    ArmPaperChain,
    /// RRT-Connect and its random shortcuts.
    ArmRrtConnect,
    /// The optimiser's fallback start: RRT-Connect with the clearance.
    ArmOptimize,
    /// A tour's transits (the seed mixed with the pair of places).
    ArmTour,
    /// The generator of stress scenario `index` (the seed is the index).
    StressScenario,
}

impl Stream {
    /// The ChaCha8 stream number (fixed: documents depend on it).
    pub const fn id(self) -> u64 {
        match self {
            Stream::FwPlanner => 0,
            Stream::FwSimplifier => 1,
            Stream::ArmPaperChain => 10,
            Stream::ArmRrtConnect => 11,
            Stream::ArmOptimize => 12,
            Stream::ArmTour => 13,
            Stream::StressScenario => 20,
        }
    }
}

/// The generator of run `seed` for `stream`.
pub fn rng_for(seed: u64, stream: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream.id());
    rng
}
