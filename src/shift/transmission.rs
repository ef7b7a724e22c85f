//! A scene's transmission as the scene resolves it: gears (application chart) with their applied
//! friction elements, and the shifts between them, all by typed id.

use crate::math::Table1;
use crate::network::{FrictionId, MemberId, Network, kinematics};
use crate::plant::ChannelId;
pub use crate::scene::schema::ShiftDirection;

/// Index of a gear in [`Transmission::gears`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GearId(pub(crate) usize);

impl GearId {
    /// Position of the gear in the chart.
    pub fn index(self) -> usize {
        self.0
    }
}

/// A gear of the application chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Gear {
    /// Name (`first`, ...), also the trace's phase name while in it.
    pub name: String,
    /// The friction elements applied in it.
    pub applied: Vec<FrictionId>,
}

/// A shift between two gears.
#[derive(Debug, Clone)]
pub struct Shift {
    /// Gear shifted from.
    pub from: GearId,
    /// Gear shifted to.
    pub to: GearId,
    /// Element that hands over (a one-way clutch overruns by itself).
    pub off_going: FrictionId,
    /// Element that takes over.
    pub on_coming: FrictionId,
    /// Which side of its schedule line commands the shift.
    pub direction: ShiftDirection,
    /// Output speed (rad/s) over throttle at which the shift is commanded.
    pub schedule: Table1,
}

/// The transmission: where the shift schedule reads, the chart and the shifts (a resource of the
/// world).
#[derive(Debug, Clone, bevy_ecs::resource::Resource)]
pub struct Transmission {
    /// Output-shaft member the schedule reads.
    pub output: MemberId,
    /// Throttle channel the schedule reads.
    pub throttle: ChannelId,
    /// Gear the run starts in.
    pub initial_gear: GearId,
    /// The chart.
    pub gears: Vec<Gear>,
    /// The shifts, in scene order.
    pub shifts: Vec<Shift>,
}

impl Transmission {
    /// The gear of this name.
    pub fn gear(&self, name: &str) -> Option<GearId> {
        self.gears.iter().position(|g| g.name == name).map(GearId)
    }

    /// A gear by id.
    pub fn gear_info(&self, id: GearId) -> &Gear {
        &self.gears[id.0]
    }

    /// The names of the gears, in chart order.
    pub fn gear_names(&self) -> Vec<&str> {
        self.gears.iter().map(|g| g.name.as_str()).collect()
    }

    /// The speed ratio ω_input / ω_output of `gear` with its applied elements locked, from the
    /// network's kinematics.
    pub fn ratio(
        &self,
        network: &Network,
        gear: GearId,
        input: MemberId,
        output: MemberId,
    ) -> Result<f64, kinematics::KinematicsError> {
        let locked: Vec<usize> = self.gears[gear.0]
            .applied
            .iter()
            .map(|f| f.index())
            .collect();
        kinematics::gear_ratio(network, &locked, input.index(), output.index())
    }
}
