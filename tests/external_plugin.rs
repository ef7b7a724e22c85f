//! A plugin from a crate that is not the core (this test crate) adds a part kind, a controller
//! and a trace column through the same calls the core's own use, and a scene names them as it
//! names the core's. Checked against closed forms: the part (a viscous damper) decays a flywheel
//! exponentially; the controller (a proportional speed hold on a torque source) settles where its
//! torque balances the damper's; the controller's column holds what it computed at each tick. The
//! whole CLI runs the scene from a one-function `main`'s call.

mod support {
    pub mod scratch;
}

use bevy_ecs::prelude::*;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use shiftlab::network::MemberId;
use shiftlab::plant::{ChannelId, EvalCtx, ForceElement, Power};
use shiftlab::record::{Column, Recording};
use shiftlab::scene::SceneError;
use shiftlab::scene::part::{Part, PartCtx};
use shiftlab::shift::{Attach, Control, ResolveCtx, SpawnCtx};
use shiftlab::sim::{ChannelCommand, Readout, Simulation, TickSet};
use shiftlab::{App, Plugin};

/// The part's model: a torque `−c·ω` on one member.
#[derive(Debug, Clone)]
struct Damper {
    name: String,
    member: usize,
    c: f64,
}

impl ForceElement for Damper {
    fn name(&self) -> &str {
        &self.name
    }
    fn members(&self) -> Vec<usize> {
        vec![self.member]
    }
    fn eval(&self, ctx: &EvalCtx, _: &[f64], tau: &mut [f64], _: &mut [f64]) -> Power {
        let w = ctx.omega[self.member];
        tau[self.member] -= self.c * w;
        Power {
            source_w: 0.0,
            loss_w: self.c * w * w,
        }
    }
    fn tick_changed_eval(&self) -> bool {
        false
    }
    fn output_names(&self) -> Vec<String> {
        vec![format!("{}_torque_Nm", self.name)]
    }
    fn observe(&self, ctx: &EvalCtx, _: &[f64], out: &mut [f64]) {
        out[0] = -self.c * ctx.omega[self.member];
    }
}

/// The part kind `ViscousDamper(name, member, damping_Nms_per_rad)`.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "ViscousDamper", deny_unknown_fields)]
struct ViscousDamper {
    name: String,
    member: String,
    damping_Nms_per_rad: f64,
}

impl Part for ViscousDamper {
    const KIND: &'static str = "ViscousDamper";
    fn name(&self) -> &str {
        &self.name
    }
    fn build(&self, ctx: &mut PartCtx<'_>) -> Result<(), SceneError> {
        let member = ctx.member("member", &self.member)?;
        ctx.positive(
            "damping_Nms_per_rad",
            self.damping_Nms_per_rad,
            "damping in N·m·s/rad",
        )?;
        ctx.add_force(Damper {
            name: self.name.clone(),
            member: member.index(),
            c: self.damping_Nms_per_rad,
        });
        Ok(())
    }
}

/// The controller kind `SpeedHold(member, torque, target_rad_s, kp_Nm_per_rad_s)`: a
/// proportional speed controller that drives a channel (a torque source's).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(rename = "SpeedHold", deny_unknown_fields)]
struct SpeedHold {
    member: String,
    torque: String,
    target_rad_s: f64,
    kp_Nm_per_rad_s: f64,
}

struct ResolvedHold {
    member: MemberId,
    torque: ChannelId,
    target: f64,
    kp: f64,
}

#[derive(Component)]
struct Hold {
    member: Entity,
    torque: ChannelId,
    target: f64,
    kp: f64,
    error: Column,
}

impl Control for SpeedHold {
    const KIND: &'static str = "SpeedHold";
    fn resolve(&self, ctx: &ResolveCtx<'_>) -> Result<Box<dyn Attach>, SceneError> {
        ctx.scene_controller()?;
        Ok(Box::new(ResolvedHold {
            member: ctx.member("member", &self.member)?,
            torque: ctx.channel("torque", &self.torque)?,
            target: self.target_rad_s,
            kp: self.kp_Nm_per_rad_s,
        }))
    }
    fn add_systems(schedule: &mut Schedule) {
        schedule.add_systems(hold_speed.in_set(TickSet::Control));
    }
}

impl Attach for ResolvedHold {
    fn spawn(self: Box<Self>, ctx: &mut SpawnCtx<'_>) {
        let error = ctx.column("speed_hold_error_rad_s");
        let member = ctx.read_member(self.member);
        ctx.insert(Hold {
            member,
            torque: self.torque,
            target: self.target,
            kp: self.kp,
            error,
        });
    }
}

fn hold_speed(
    holds: Query<&Hold>,
    readouts: Query<&Readout>,
    mut recording: ResMut<Recording>,
    mut commands: MessageWriter<ChannelCommand>,
) {
    for h in &holds {
        let w = readouts
            .get(h.member)
            .ok()
            .and_then(Readout::member)
            .map_or(f64::NAN, |m| m.speed);
        let e = h.target - w;
        recording.set(h.error, e);
        commands.write(ChannelCommand::hold(h.torque, h.kp * e));
    }
}

struct TestPlugin;

impl Plugin for TestPlugin {
    fn build(&self, app: &mut App) {
        app.add_part::<ViscousDamper>()
            .add_controller::<SpeedHold>();
    }
}

const J: f64 = 0.5;
const C: f64 = 0.2;

fn scene(controllers: &str, speed: f64) -> String {
    format!(
        r#"Scene(
    name: "flywheel_with_a_plugin",
    solver: (duration_s: 3.0, tick_s: 0.001, rtol: 1e-10, atol: 1e-10),
    members: [(name: "J", inertia_kgm2: {J}, speed_rad_s: {speed})],
    channels: [(name: "drive_Nm", initial: 0.0)],
    parts: [
        ViscousDamper(name: "damper", member: "J", damping_Nms_per_rad: {C}),
        TorqueSource(name: "drive", member: "J", torque: "drive_Nm"),
    ],
    controllers: [{controllers}],
)"#
    )
}

fn app() -> App {
    App::new().with(TestPlugin)
}

#[test]
fn a_plugin_part_decays_a_flywheel_as_the_closed_form_says() {
    let loaded = app()
        .load_str("damper.ron", &scene("", 10.0))
        .unwrap_or_else(|e| panic!("{e}"));
    let r = Simulation::new(loaded.resolved).run();
    assert!(r.error.is_none(), "{:?}", r.error);
    let (t, w) = (r.trace.time(), r.trace.column("J_speed_rad_s").unwrap());
    let torque = r
        .trace
        .column("damper_torque_Nm")
        .expect("the part's output column");
    for k in 0..t.len() {
        let exact = 10.0 * (-C * t[k] / J).exp();
        assert!(
            (w[k] - exact).abs() < 1e-8,
            "t = {}: {} vs {exact}",
            t[k],
            w[k]
        );
        assert_eq!(torque[k], -C * w[k]);
    }
    // The damper's loss is the kinetic energy lost.
    assert!(
        r.energy.relative_residual < 1e-8,
        "{}",
        r.energy.relative_residual
    );
}

#[test]
fn a_plugin_controller_holds_the_speed_where_its_torque_balances_the_damper() {
    let hold =
        r#"SpeedHold(member: "J", torque: "drive_Nm", target_rad_s: 20.0, kp_Nm_per_rad_s: 5.0)"#;
    let loaded = app()
        .load_str("hold.ron", &scene(hold, 0.0))
        .unwrap_or_else(|e| panic!("{e}"));
    let r = Simulation::new(loaded.resolved).run();
    assert!(r.error.is_none(), "{:?}", r.error);
    let w = r.trace.column("J_speed_rad_s").unwrap();
    let error = r
        .trace
        .column("speed_hold_error_rad_s")
        .expect("the controller's column");
    // kp·(target − ω) = c·ω at rest: ω = kp·target / (kp + c).
    let settled = 5.0 * 20.0 / (5.0 + C);
    let end = *w.last().unwrap();
    assert!((end - settled).abs() < 1e-6, "{end} vs {settled}");
    // Each tick's error is what the controller read: the speed at the end of the tick before.
    assert!(
        error[0].is_nan(),
        "no controller has run before the first row"
    );
    for k in 1..w.len() {
        assert_eq!(error[k], 20.0 - w[k - 1], "row {k}");
    }
}

#[test]
fn a_plugin_kind_is_named_with_the_core_s_errors() {
    // A misspelt plugin part: ron's unknown-variant error, at the name, listing every kind.
    let text = scene("", 1.0).replace("ViscousDamper(", "ViscusDamper(");
    let e = app().load_str("bad.ron", &text).unwrap_err();
    assert!(e.message.contains("did you mean `ViscousDamper`?"), "{e}");
    assert!(e.message.contains("`Engine`"), "core kinds listed too: {e}");
    assert_eq!(e.line, 7, "{e}");
    // A field of the plugin's part: the core's field error with did-you-mean, at the field.
    let text = scene("", 1.0).replace("damping_Nms_per_rad: 0.2", "damping_Nms_per_radian: 0.2");
    let e = app().load_str("bad.ron", &text).unwrap_err();
    assert!(
        e.message.contains("did you mean `damping_Nms_per_rad`?"),
        "{e}"
    );
    assert_eq!(e.field, "damper.damping_Nms_per_radian", "{e}");
    // A value the plugin's builder rejects: at its field.
    let text = scene("", 1.0).replace("damping_Nms_per_rad: 0.2", "damping_Nms_per_rad: -0.2");
    let e = app().load_str("bad.ron", &text).unwrap_err();
    assert_eq!(e.field, "damper.damping_Nms_per_rad", "{e}");
    assert!(e.message.contains("expected a positive damping"), "{e}");
    // Without the plugin, the core names what it knows.
    let e = App::new().load_str("bad.ron", &scene("", 1.0)).unwrap_err();
    assert!(e.message.contains("ViscousDamper"), "{e}");
}

#[test]
fn the_scene_schema_of_a_composition_with_the_plugin_offers_its_kinds() {
    let offered = |app: &App, family: &str| -> Vec<String> {
        let schema = shiftlab::scene::json_schema(app.kinds());
        schema["$defs"][family]["oneOf"]
            .as_array()
            .map(|kinds| {
                kinds
                    .iter()
                    .map(|k| k["title"].as_str().unwrap().to_string())
                    .collect()
            })
            .unwrap_or_default()
    };
    let parts = offered(&app(), "PartSpec");
    assert!(parts.contains(&"ViscousDamper".to_string()), "{parts:?}");
    assert!(parts.contains(&"Engine".to_string()), "{parts:?}");
    assert_eq!(offered(&app(), "ControllerSpec"), ["SpeedHold"]);
    assert!(!offered(&App::new(), "PartSpec").contains(&"ViscousDamper".to_string()));
}

#[test]
fn the_whole_cli_runs_the_plugin_scene_from_one_call() {
    let dir = support::scratch::scratch("shiftlab_external", "cli");
    let scene_file = dir.join("hold.ron");
    let hold =
        r#"SpeedHold(member: "J", torque: "drive_Nm", target_rad_s: 20.0, kp_Nm_per_rad_s: 5.0)"#;
    std::fs::write(&scene_file, scene(hold, 0.0)).unwrap();
    let out = dir.join("out");
    // What an out-of-tree crate's `main` is: `shiftlab::cli::main(App::new().with(TestPlugin))`.
    let code = shiftlab::cli::run(
        &app(),
        [
            "shiftlab".as_ref(),
            "run".as_ref(),
            scene_file.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--no-plots".as_ref(),
        ],
    );
    assert_eq!(code, std::process::ExitCode::SUCCESS);
    let header = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header = header.lines().next().unwrap();
    assert!(header.contains("damper_torque_Nm"), "{header}");
    assert!(header.ends_with("speed_hold_error_rad_s"), "{header}");
    assert!(out.join("summary.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
