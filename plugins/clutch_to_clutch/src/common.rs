//! What the strategies resolve of a shift: the on-coming and off-going elements with their laws
//! (for the law's inverse), the input and output members whose speed ratio is the gear ratio, and
//! the gears' ratios; and the entities they read at run time.

use bevy_ecs::prelude::Entity;
use shiftlab::network::{FrictionId, MemberId};
use shiftlab::plant::friction::Direction;
use shiftlab::plant::{ChannelId, FrictionLaw};
use shiftlab::scene::SceneError;
use shiftlab::shift::{ResolveCtx, Shift, SpawnCtx};

/// The input member a strategy measures the shift on, unless its parameters name another.
pub fn turbine() -> String {
    "turbine".into()
}

/// A friction element a strategy drives or watches.
#[derive(Debug, Clone)]
pub struct Element {
    /// The element.
    pub id: FrictionId,
    /// Its apply channel (none for a one-way clutch).
    pub channel: Option<ChannelId>,
    /// Its law, for the command that gives a wanted capacity.
    pub law: Box<dyn FrictionLaw>,
}

impl Element {
    /// The element `id` as the scene resolves it.
    pub fn resolve(ctx: &ResolveCtx<'_>, id: FrictionId) -> Element {
        let law = ctx.law(id);
        Element {
            id,
            channel: law.channel(),
            law: law.clone_box(),
        }
    }

    /// The command (apply pressure) at which the locked element holds `torque` (≥ 0) in
    /// `direction`: the law's inverse of its static capacity.
    pub fn command_for_capacity(&self, direction: Direction, torque: f64) -> Option<f64> {
        self.law.command_for_torque(direction, torque, None)
    }
}

/// The parts of a shift a strategy drives, by id.
#[derive(Debug, Clone)]
pub struct ShiftParts {
    /// The shift.
    pub shift: Shift,
    /// The element that takes over.
    pub on: Element,
    /// The element that lets go.
    pub off: Element,
    /// Input member (`input` of the strategy's parameters).
    pub input: MemberId,
    /// The transmission's output member.
    pub output: MemberId,
}

impl ShiftParts {
    /// The parts of the shift `ctx` resolves for; the input member is named in field `field`.
    pub fn resolve(ctx: &ResolveCtx<'_>, field: &str, input: &str) -> Result<Self, SceneError> {
        let shift = ctx.shift()?.clone();
        let input = ctx.member(field, input)?;
        let output = ctx.transmission()?.output;
        Ok(ShiftParts {
            on: Element::resolve(ctx, shift.on_coming),
            off: Element::resolve(ctx, shift.off_going),
            shift,
            input,
            output,
        })
    }

    /// The ratio ω_input / ω_output of the gear shifted from (`to`: false) or to.
    pub fn ratio(&self, ctx: &ResolveCtx<'_>, field: &str, to: bool) -> Result<f64, SceneError> {
        let gear = if to { self.shift.to } else { self.shift.from };
        ctx.gear_ratio(field, gear, self.input, self.output)
    }
}

/// The entities a strategy reads at run time.
#[derive(Debug, Clone, Copy)]
pub struct Entities {
    /// The on-coming element's.
    pub on: Entity,
    /// The off-going element's.
    pub off: Entity,
    /// The input member's.
    pub input: Entity,
    /// The output member's.
    pub output: Entity,
}

impl Entities {
    /// The entities of `parts`.
    pub fn of(parts: &ShiftParts, ctx: &mut SpawnCtx<'_>) -> Self {
        Entities {
            on: ctx.read_friction(parts.on.id),
            off: ctx.read_friction(parts.off.id),
            input: ctx.read_member(parts.input),
            output: ctx.read_member(parts.output),
        }
    }
}
