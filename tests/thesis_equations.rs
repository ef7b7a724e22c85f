//! The network's four modes of the 1-2 upshift against the thesis's hand-derived mode equations
//! (ch. 3, sec. 3.3, eqs 3.22–3.45).
//!
//! The plant never codes those equations: it assembles `M·ω̇ = τ + Gᵀλ, G·ω̇ = 0` from the scene
//! (members, the compound-set lever, the locked friction elements) and solves it per mode. Here we
//! load `scenes/jeep_wj_45rfe_1_2.ron`, apply many random torques, and compare the network's
//! accelerations and lock torques with the thesis's closed forms, to 1e-12 relative.
//!
//! Load convention (the thesis's): the turbine carries the turbine torque `T_t`; the drive shaft
//! loads the reaction carrier (`τ_cr = −T_ds`); a slipping clutch 2 transmits `T_c2` from the
//! turbine to the input carrier (`τ_t −= T_c2`, `τ_ci += T_c2`, exactly what the plant does for a
//! slipping friction element: `τ_a −= T`, `τ_b += T`). The reaction sun is the housing (eqs 3.26,
//! 3.36, 3.44 hold by construction: the lever's "ground" position). The members outside the gear box
//! (engine, axle input, wheel, vehicle body) get random torques of their own: they are separate
//! rigid blocks (converter, drive shaft and tyre are force elements), so they must neither disturb
//! the gear box nor be disturbed by it; that is checked too.
//!
//! Every comparison is `|actual − expected| ≤ 1e-12 · max(|expected|, scale)`, where `scale` is the
//! size of the largest term of the closed form: a plain relative test would be meaningless where the
//! terms nearly cancel (e.g. `T_t ≈ T_ds/i1`), and an absolute one would depend on units.
//!
//! The last tests break the network on purpose (a lever sign, a ratio, an inertia, the direction of
//! a friction element) and require the same checks to fail, so they cannot pass vacuously.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shiftlab::network::{LockSet, ModeMatrices, Network};
use std::path::Path;

/// First-gear ratio of the compound set, ω_si / ω_cr (params: `ratio_first`).
const I1: f64 = 3.00;
/// Second-gear ratio, ω_ci / ω_cr (params: `ratio_second`).
const I2: f64 = 1.67;
/// Final drive, ω_axle_input / ω_wheel.
const FINAL_DRIVE: f64 = 3.73;
/// Turbine inertia I_t, kg·m².
const I_T: f64 = 0.060;
/// Input sun I_si, kg·m².
const I_SI: f64 = 0.005;
/// Input carrier I_ci, kg·m².
const I_CI: f64 = 0.020;
/// Reaction carrier (with the gearbox half of the drive shaft) I_cr, kg·m².
const I_CR: f64 = 0.030;
/// Relative tolerance of every comparison.
const TOL: f64 = 1e-12;
/// Random load cases per mode.
const SAMPLES: usize = 2000;

fn scene_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/jeep_wj_45rfe_1_2.ron")
}

/// The 1-2 scene's network with the indices the thesis's equations talk about.
struct Gearbox {
    net: Network,
    engine: usize,
    turbine: usize,
    sun: usize,
    carrier_in: usize,
    carrier_r: usize,
    axle: usize,
    wheel: usize,
    vehicle: usize,
    sprag: usize,
    clutch2: usize,
}

impl Gearbox {
    fn load() -> Self {
        let shiftlab::scene::Loaded {
            scene: _,
            resolved: built,
        } = shiftlab::App::new()
            .load_file(&scene_path())
            .expect("the 1-2 scene loads");
        let net = built.plant.into_network();
        let m = |name: &str| {
            net.member(name)
                .unwrap_or_else(|| panic!("member `{name}` in the 1-2 scene"))
        };
        let f = |name: &str| {
            net.friction(name)
                .unwrap_or_else(|| panic!("friction element `{name}` in the 1-2 scene"))
        };
        Gearbox {
            engine: m("engine"),
            turbine: m("turbine"),
            sun: m("input_sun"),
            carrier_in: m("input_carrier"),
            carrier_r: m("reaction_carrier"),
            axle: m("axle_input"),
            wheel: m("wheel"),
            vehicle: m("vehicle"),
            sprag: f("sprag"),
            clutch2: f("clutch2"),
            net,
        }
    }

    fn inertia(&self, member: usize) -> f64 {
        self.net.members[member].inertia
    }
    // The gear-box inertias of the thesis's lumped model (the scene's values, pinned by
    // `scene_is_the_thesis_lumped_model`). The closed forms use these constants, not the network's
    // members, so that a wrong inertia in the network shows up as a mismatch.
    fn i_t(&self) -> f64 {
        I_T
    }
    fn i_si(&self) -> f64 {
        I_SI
    }
    fn i_ci(&self) -> f64 {
        I_CI
    }
    fn i_cr(&self) -> f64 {
        I_CR
    }

    /// Eq. 3.27: `I_t1 = I_t + I_si + I_ci (i2/i1)² + I_cr / i1²`.
    fn i_t1(&self) -> f64 {
        self.i_t() + self.i_si() + self.i_ci() * (I2 / I1).powi(2) + self.i_cr() / (I1 * I1)
    }

    /// Eq. 3.45: `I_t2 = I_t + I_ci + I_si (i1/i2)² + I_cr / i2²`.
    fn i_t2(&self) -> f64 {
        self.i_t() + self.i_ci() + self.i_si() * (I1 / I2).powi(2) + self.i_cr() / (I2 * I2)
    }

    /// `I_si12` of eq. 3.37, which the thesis uses without defining it. Derivation: take the gear
    /// set (input sun, input carrier, reaction carrier; reaction sun held) as one body with the
    /// input-sun angle as its coordinate. Its kinematics are 3.23–3.25 divided through by ω_t = ω_si:
    /// `ω_ci = (i2/i1)·ω_si`, `ω_cr = ω_si/i1`, so its kinetic energy is
    /// `½ (I_si + I_ci (i2/i1)² + I_cr/i1²) ω_si² = ½ I_si12 ω_si²`. The virtual power of the torques
    /// acting on it is `(T_sp + T_c2·i2/i1 − T_ds/i1)·ω_si` (sprag on the sun, clutch 2 on the input
    /// carrier, drive shaft on the reaction carrier), so Lagrange's equation reads
    /// `I_si12 θ̈_si = T_sp + T_c2 i2/i1 − T_ds/i1`, i.e.
    /// `T_sp = T_ds/i1 − T_c2 i2/i1 + I_si12 θ̈_si`, which is eq. 3.37 with
    /// `I_si12 = I_si + I_ci (i2/i1)² + I_cr/i1²` (the gear set reflected to the input sun; note
    /// `I_t1 = I_t + I_si12`).
    fn i_si12(&self) -> f64 {
        self.i_si() + self.i_ci() * (I2 / I1).powi(2) + self.i_cr() / (I1 * I1)
    }

    /// `I_cr12` of eq. 3.32, also undefined in the thesis. Derivation as for [`Self::i_si12`], with
    /// the reaction-carrier angle as coordinate and the sprag free: kinematics 3.34–3.35,
    /// `ω_ci = i2 ω_cr`, `ω_si = i1 ω_cr`, kinetic energy `½ (I_cr + I_ci i2² + I_si i1²) ω_cr²`,
    /// virtual power `(T_c2 i2 − T_ds)·ω_cr`, hence `I_cr12 θ̈_cr = T_c2 i2 − T_ds` (eq. 3.32) with
    /// `I_cr12 = I_cr + I_ci i2² + I_si i1²` (the gear set reflected to the reaction carrier).
    fn i_cr12(&self) -> f64 {
        self.i_cr() + self.i_ci() * I2 * I2 + self.i_si() * I1 * I1
    }

    /// `I_ci12` of eq. 3.39 (undefined in the thesis): the gear set reflected to the input carrier,
    /// `I_ci + I_si (i1/i2)² + I_cr/i2²`. With the input-carrier angle as coordinate
    /// (`ω_si = (i1/i2) ω_ci`, `ω_cr = ω_ci/i2`) the set obeys `I_ci12 θ̈_ci = T_c2 − T_ds/i2`, so the
    /// torque clutch 2 carries is `T_c2 = I_ci12 θ̈_ci + T_ds/i2 = I_ci12 i2 θ̈_cr + T_ds/i2`
    /// (eq. 3.39 with `T_d = T_ds`); note `I_t2 = I_t + I_ci12`.
    fn i_ci12(&self) -> f64 {
        self.i_ci() + self.i_si() * (I1 / I2).powi(2) + self.i_cr() / (I2 * I2)
    }

    /// Wheel-side block (axle input geared to the wheel) reflected to the wheel.
    fn i_wheel_block(&self) -> f64 {
        self.inertia(self.wheel) + self.inertia(self.axle) * FINAL_DRIVE * FINAL_DRIVE
    }
}

/// The four modes of the upshift (sec. 3.3), called stages here to keep `mode` for the network's.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// Sprag locked, clutch 2 open (`T_c2 = 0`).
    FirstGear,
    /// Sprag locked, clutch 2 slipping with `T_c2`.
    TorquePhase,
    /// Sprag overrunning, clutch 2 slipping.
    InertiaPhase,
    /// Clutch 2 locked, sprag overrunning.
    SecondGear,
}

impl Stage {
    const ALL: [Stage; 4] = [
        Stage::FirstGear,
        Stage::TorquePhase,
        Stage::InertiaPhase,
        Stage::SecondGear,
    ];

    fn locked(self, gb: &Gearbox) -> LockSet {
        match self {
            Stage::FirstGear | Stage::TorquePhase => 1 << gb.sprag,
            Stage::InertiaPhase => 0,
            Stage::SecondGear => 1 << gb.clutch2,
        }
    }

    fn clutch2_slipping(self) -> bool {
        matches!(self, Stage::TorquePhase | Stage::InertiaPhase)
    }
}

/// One random load case, N·m (N for the vehicle body).
#[derive(Debug, Clone, Copy)]
struct Load {
    t_t: f64,
    t_ds: f64,
    t_c2: f64,
    t_engine: f64,
    t_axle: f64,
    t_wheel: f64,
    f_vehicle: f64,
}

impl Load {
    fn random(rng: &mut ChaCha8Rng) -> Self {
        Load {
            t_t: rng.random_range(-600.0..600.0),
            t_ds: rng.random_range(-4000.0..4000.0),
            t_c2: rng.random_range(-1000.0..1000.0),
            t_engine: rng.random_range(-500.0..500.0),
            t_axle: rng.random_range(-2000.0..2000.0),
            t_wheel: rng.random_range(-10000.0..10000.0),
            f_vehicle: rng.random_range(-20000.0..20000.0),
        }
    }
}

/// Applied torques of a load case in a phase. The clutch-2 torque goes on the friction element's
/// own members a and b, as the plant applies a slipping element's torque.
fn torques(gb: &Gearbox, load: &Load, phase: Stage) -> Vec<f64> {
    let mut tau = vec![0.0; gb.net.members.len()];
    tau[gb.turbine] += load.t_t;
    tau[gb.carrier_r] -= load.t_ds;
    tau[gb.engine] += load.t_engine;
    tau[gb.axle] += load.t_axle;
    tau[gb.wheel] += load.t_wheel;
    tau[gb.vehicle] += load.f_vehicle;
    if phase.clutch2_slipping() {
        let c2 = &gb.net.frictions[gb.clutch2];
        tau[c2.a] -= load.t_c2;
        if let Some(b) = c2.b {
            tau[b] += load.t_c2;
        }
    }
    tau
}

/// Collects scaled errors and remembers the worst.
#[derive(Debug, Default)]
struct Checker {
    worst: f64,
    worst_case: String,
    checks: usize,
}

impl Checker {
    /// Records `|actual − expected| / max(|expected|, scale)`.
    fn check(&mut self, label: &str, actual: f64, expected: f64, scale: f64) {
        self.checks += 1;
        let denom = expected.abs().max(scale.abs()).max(f64::MIN_POSITIVE);
        let mut err = (actual - expected).abs() / denom;
        if !err.is_finite() {
            err = f64::INFINITY;
        }
        if err > self.worst || self.worst_case.is_empty() {
            self.worst = err;
            self.worst_case = format!(
                "{label}: network {actual:e}, thesis {expected:e}, scale {scale:e}, error {err:e}"
            );
        }
    }

    fn assert_within(&self, tol: f64) {
        assert!(self.checks > 0, "nothing was checked");
        assert!(
            self.worst <= tol,
            "worst of {} comparisons exceeds {tol:e}: {}",
            self.checks,
            self.worst_case
        );
    }
}

/// Compares one phase of the network with the thesis for `samples` random load cases.
fn check_phase(gb: &Gearbox, phase: Stage, seed: u64, samples: usize) -> Checker {
    let mode = ModeMatrices::new(&gb.net, phase.locked(gb));
    let mut ck = Checker::default();
    let n = gb.net.members.len();
    let mut acc = vec![0.0; n];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);

    // Rigid blocks: engine, turbine (+ gear set when a friction element is locked), gear set,
    // axle input + wheel, vehicle body.
    let dof = if phase == Stage::InertiaPhase { 5 } else { 4 };
    ck.check("dof", mode.dof as f64, dof as f64, 1.0);

    let (i_t, i_t1, i_t2) = (gb.i_t(), gb.i_t1(), gb.i_t2());
    let (i_si12, i_cr12, i_ci12) = (gb.i_si12(), gb.i_cr12(), gb.i_ci12());

    for _ in 0..samples {
        let load = Load::random(&mut rng);
        let tau = torques(gb, &load, phase);
        mode.accelerations(&tau, &mut acc);
        let (t_t, t_ds) = (load.t_t, load.t_ds);
        let t_c2 = if phase.clutch2_slipping() {
            load.t_c2
        } else {
            0.0
        };

        // Outside the gear box: engine, wheel block, vehicle body on their own.
        ck.check(
            "engine",
            acc[gb.engine],
            load.t_engine / gb.inertia(gb.engine),
            0.0,
        );
        let wheel_scale =
            (load.t_wheel.abs() + FINAL_DRIVE * load.t_axle.abs()) / gb.i_wheel_block();
        let wheel = (load.t_wheel + FINAL_DRIVE * load.t_axle) / gb.i_wheel_block();
        ck.check("wheel", acc[gb.wheel], wheel, wheel_scale);
        ck.check(
            "axle input",
            acc[gb.axle],
            FINAL_DRIVE * wheel,
            FINAL_DRIVE * wheel_scale,
        );
        ck.check(
            "vehicle",
            acc[gb.vehicle],
            load.f_vehicle / gb.inertia(gb.vehicle),
            0.0,
        );

        match phase {
            Stage::FirstGear | Stage::TorquePhase => {
                // Eq. 3.22 (T_c2 = 0) and eq. 3.28, both with I_t1 of eq. 3.27.
                let gen_force = t_t - t_ds / I1 - t_c2 * (1.0 - I2 / I1);
                let gen_scale = t_t.abs() + t_ds.abs() / I1 + t_c2.abs() * (1.0 - I2 / I1).abs();
                let dd_t = gen_force / i_t1;
                let s_t = gen_scale / i_t1;
                let eq = if phase == Stage::FirstGear {
                    "3.22"
                } else {
                    "3.28"
                };
                ck.check(&format!("turbine, eq. {eq}"), acc[gb.turbine], dd_t, s_t);
                // Kinematics 3.23–3.25 (unchanged in the torque phase).
                ck.check(
                    "reaction carrier, eq. 3.23",
                    acc[gb.carrier_r],
                    dd_t / I1,
                    s_t / I1,
                );
                ck.check(
                    "input carrier, eq. 3.24",
                    acc[gb.carrier_in],
                    dd_t * I2 / I1,
                    s_t * I2 / I1,
                );
                ck.check("input sun, eq. 3.25", acc[gb.sun], dd_t, s_t);

                // Sprag reaction torque, eq. 3.37, with the thesis's own θ̈_si = θ̈_t (eq. 3.25).
                // The network's λ is the constraint torque on the sprag's member a (the turbine);
                // the torque it passes from the turbine to the input sun is −λ.
                let t_sp = -mode
                    .lock_torque(gb.sprag, &tau)
                    .expect("the sprag is locked in this phase");
                let dd_si = dd_t;
                let eq_3_37 = t_ds / I1 - t_c2 * I2 / I1 + i_si12 * dd_si;
                let s_3_37 = t_ds.abs() / I1 + t_c2.abs() * I2 / I1 + i_si12 * s_t;
                ck.check("sprag torque, eq. 3.37", t_sp, eq_3_37, s_3_37);
                // Eq. 3.37 again with the network's own input-sun acceleration.
                let eq_3_37_net = t_ds / I1 - t_c2 * I2 / I1 + i_si12 * acc[gb.sun];
                ck.check(
                    "sprag torque, eq. 3.37 with the network's θ̈_si",
                    t_sp,
                    eq_3_37_net,
                    s_3_37,
                );
                // The same torque from the turbine's free body: I_t θ̈_t = T_t − T_c2 − T_sp.
                let free_body = t_t - t_c2 - i_t * dd_t;
                let s_free = t_t.abs() + t_c2.abs() + i_t * s_t;
                ck.check("sprag torque, turbine free body", t_sp, free_body, s_free);
                ck.check(
                    "clutch 2 is not locked",
                    mode.lock_torque(gb.clutch2, &tau).map_or(0.0, |_| 1.0),
                    0.0,
                    1.0,
                );
            }
            Stage::InertiaPhase => {
                // Eq. 3.32 (the thesis prints θ̂_cr; the acceleration is meant).
                let dd_cr = (t_c2 * I2 - t_ds) / i_cr12;
                let s_cr = (t_c2.abs() * I2 + t_ds.abs()) / i_cr12;
                ck.check("reaction carrier, eq. 3.32", acc[gb.carrier_r], dd_cr, s_cr);
                // Eq. 3.33: the turbine on its own.
                let dd_t = (t_t - t_c2) / i_t;
                let s_t = (t_t.abs() + t_c2.abs()) / i_t;
                ck.check("turbine, eq. 3.33", acc[gb.turbine], dd_t, s_t);
                // Kinematics 3.34–3.35.
                ck.check(
                    "input carrier, eq. 3.34",
                    acc[gb.carrier_in],
                    dd_cr * I2,
                    s_cr * I2,
                );
                ck.check("input sun, eq. 3.35", acc[gb.sun], dd_cr * I1, s_cr * I1);
                let locks = [gb.sprag, gb.clutch2]
                    .iter()
                    .filter(|&&e| mode.lock_torque(e, &tau).is_some())
                    .count();
                ck.check("nothing is locked", locks as f64, 0.0, 1.0);
            }
            Stage::SecondGear => {
                // Eq. 3.40 with I_t2 of eq. 3.45.
                let dd_t = (t_t - t_ds / I2) / i_t2;
                let s_t = (t_t.abs() + t_ds.abs() / I2) / i_t2;
                ck.check("turbine, eq. 3.40", acc[gb.turbine], dd_t, s_t);
                // Kinematics 3.41–3.43.
                let dd_cr = dd_t / I2;
                let s_cr = s_t / I2;
                ck.check("reaction carrier, eq. 3.41", acc[gb.carrier_r], dd_cr, s_cr);
                ck.check("input carrier, eq. 3.42", acc[gb.carrier_in], dd_t, s_t);
                ck.check(
                    "input sun, eq. 3.43",
                    acc[gb.sun],
                    dd_t * I1 / I2,
                    s_t * I1 / I2,
                );
                // Torque the locked clutch 2 carries from the turbine to the input carrier (−λ),
                // against both reaction torques of sec. 3.3.4.
                let t_c2_locked = -mode
                    .lock_torque(gb.clutch2, &tau)
                    .expect("clutch 2 is locked in second gear");
                let up = t_t - i_t * dd_t; // eq. 3.38
                ck.check(
                    "clutch 2 torque, eq. 3.38",
                    t_c2_locked,
                    up,
                    t_t.abs() + i_t * s_t,
                );
                let down = i_ci12 * I2 * dd_cr + t_ds / I2; // eq. 3.39, T_d = T_ds
                ck.check(
                    "clutch 2 torque, eq. 3.39",
                    t_c2_locked,
                    down,
                    i_ci12 * I2 * s_cr + t_ds.abs() / I2,
                );
                ck.check(
                    "sprag is not locked",
                    mode.lock_torque(gb.sprag, &tau).map_or(0.0, |_| 1.0),
                    0.0,
                    1.0,
                );
            }
        }
    }
    ck
}

/// Equivalent inertias seen at the turbine: a unit turbine torque and nothing else gives
/// `θ̈_t = 1/I_t1` (first gear, eq. 3.27) and `1/I_t2` (second gear, eq. 3.45); the thesis's
/// kinematic direction (3.23–3.25, 3.41–3.43) is admissible in the mode (the projection leaves it
/// alone) and its kinetic energy at `ω_t = 1` is `½ I_t1` (`½ I_t2`).
fn check_equivalent_inertias(gb: &Gearbox) -> Checker {
    let mut ck = Checker::default();
    let n = gb.net.members.len();
    for (phase, i_eq, name) in [
        (Stage::FirstGear, gb.i_t1(), "I_t1"),
        (Stage::SecondGear, gb.i_t2(), "I_t2"),
    ] {
        let mode = ModeMatrices::new(&gb.net, phase.locked(gb));
        let mut tau = vec![0.0; n];
        tau[gb.turbine] = 1.0;
        let mut acc = vec![0.0; n];
        mode.accelerations(&tau, &mut acc);
        ck.check(&format!("{name}: 1/θ̈_t"), 1.0 / acc[gb.turbine], i_eq, 0.0);
        // Nothing outside the gear box moves.
        for m in [gb.engine, gb.axle, gb.wheel, gb.vehicle] {
            ck.check(&format!("{name}: member {m} at rest"), acc[m], 0.0, 1.0);
        }

        let mut omega = vec![0.0; n];
        omega[gb.turbine] = 1.0;
        match phase {
            Stage::FirstGear => {
                omega[gb.sun] = 1.0;
                omega[gb.carrier_in] = I2 / I1;
                omega[gb.carrier_r] = 1.0 / I1;
            }
            _ => {
                omega[gb.sun] = I1 / I2;
                omega[gb.carrier_in] = 1.0;
                omega[gb.carrier_r] = 1.0 / I2;
            }
        }
        let mut projected = omega.clone();
        mode.project(&mut projected);
        for (j, (&p, &w)) in projected.iter().zip(&omega).enumerate() {
            ck.check(
                &format!("{name}: kinematics admissible, member {j}"),
                p,
                w,
                1.0,
            );
        }
        ck.check(
            &format!("{name}: kinetic energy"),
            2.0 * gb.net.kinetic_energy(&omega),
            i_eq,
            0.0,
        );
    }
    ck
}

#[test]
fn scene_is_the_thesis_lumped_model() {
    let gb = Gearbox::load();
    let net = &gb.net;
    let sprag = &net.frictions[gb.sprag];
    assert_eq!((sprag.a, sprag.b), (gb.turbine, Some(gb.sun)));
    assert!(sprag.law.is_one_way());
    let c2 = &net.frictions[gb.clutch2];
    assert_eq!((c2.a, c2.b), (gb.turbine, Some(gb.carrier_in)));
    assert!(!c2.law.is_one_way());
    for (m, i) in [
        (gb.turbine, I_T),
        (gb.sun, I_SI),
        (gb.carrier_in, I_CI),
        (gb.carrier_r, I_CR),
    ] {
        assert_eq!(net.members[m].inertia, i, "{}", net.members[m].name);
    }
    assert!(net.members[gb.vehicle].translating);
}

#[test]
fn derived_inertias_are_one_gear_set_reflected_three_ways() {
    let gb = Gearbox::load();
    let mut ck = Checker::default();
    // Eq. 3.27 and 3.45 split into turbine + reflected gear set.
    ck.check(
        "I_t1 = I_t + I_si12",
        gb.i_t1(),
        gb.i_t() + gb.i_si12(),
        0.0,
    );
    ck.check(
        "I_t2 = I_t + I_ci12",
        gb.i_t2(),
        gb.i_t() + gb.i_ci12(),
        0.0,
    );
    // Reflecting through ω_si = i1 ω_cr and ω_ci = i2 ω_cr scales by the squared ratio.
    ck.check(
        "I_cr12 = i1² I_si12",
        gb.i_cr12(),
        I1 * I1 * gb.i_si12(),
        0.0,
    );
    ck.check(
        "I_cr12 = i2² I_ci12",
        gb.i_cr12(),
        I2 * I2 * gb.i_ci12(),
        0.0,
    );
    ck.assert_within(TOL);
}

#[test]
fn first_gear_matches_eqs_3_22_to_3_27() {
    let gb = Gearbox::load();
    check_phase(&gb, Stage::FirstGear, 1, SAMPLES).assert_within(TOL);
}

#[test]
fn torque_phase_matches_eq_3_28_and_sprag_reaction_eq_3_37() {
    let gb = Gearbox::load();
    check_phase(&gb, Stage::TorquePhase, 2, SAMPLES).assert_within(TOL);
}

#[test]
fn inertia_phase_matches_eqs_3_32_to_3_35() {
    let gb = Gearbox::load();
    check_phase(&gb, Stage::InertiaPhase, 3, SAMPLES).assert_within(TOL);
}

#[test]
fn second_gear_matches_eqs_3_38_to_3_45() {
    let gb = Gearbox::load();
    check_phase(&gb, Stage::SecondGear, 4, SAMPLES).assert_within(TOL);
}

#[test]
fn equivalent_inertias_match_eqs_3_27_and_3_45() {
    let gb = Gearbox::load();
    check_equivalent_inertias(&gb).assert_within(TOL);
    // The numbers themselves, for the record: 0.060 + 0.005 + 0.020·(1.67/3)² + 0.030/9 and
    // 0.060 + 0.020 + 0.005·(3/1.67)² + 0.030/1.67².
    approx::assert_relative_eq!(gb.i_t1(), 0.07453088888888888, max_relative = 1e-12);
    approx::assert_relative_eq!(gb.i_t2(), 0.10689232313815483, max_relative = 1e-12);
}

/// Worst error over all phases that `phases` names, for a (possibly broken) network.
fn worst_over(gb: &Gearbox, phases: &[Stage]) -> Vec<(Stage, f64, String)> {
    phases
        .iter()
        .map(|&p| {
            let ck = check_phase(gb, p, 99, 50);
            (p, ck.worst, ck.worst_case)
        })
        .collect()
}

/// Breaks the loaded network with `mutate` and requires each phase in `must_fail` to miss the
/// thesis by far more than round-off.
fn assert_detected(what: &str, mutate: impl FnOnce(&mut Gearbox), must_fail: &[Stage]) {
    let mut gb = Gearbox::load();
    mutate(&mut gb);
    for (phase, worst, case) in worst_over(&gb, must_fail) {
        assert!(
            worst > 1e-6,
            "{what}: {phase:?} still matches the thesis (worst {worst:e}: {case})"
        );
    }
}

/// The row of the lever that couples `member` to the reaction carrier.
fn lever_row(gb: &mut Gearbox, member: usize) -> &mut Vec<(usize, f64)> {
    let carrier_r = gb.carrier_r;
    &mut gb
        .net
        .constraints
        .iter_mut()
        .find(|c| c.terms.iter().any(|t| t.0 == member) && c.terms.iter().any(|t| t.0 == carrier_r))
        .expect("a lever row couples the member to the reaction carrier")
        .terms
}

#[test]
fn unbroken_network_passes_the_short_checks_used_below() {
    let gb = Gearbox::load();
    for (phase, worst, case) in worst_over(&gb, &Stage::ALL) {
        assert!(worst <= TOL, "{phase:?}: {case}");
    }
}

#[test]
fn a_sign_error_in_the_lever_is_detected() {
    // ω_ci = −i2·ω_cr instead of +i2·ω_cr.
    assert_detected(
        "lever sign",
        |gb| {
            let carrier_r = gb.carrier_r;
            for t in lever_row(gb, gb.carrier_in).iter_mut() {
                if t.0 == carrier_r {
                    t.1 = -t.1;
                }
            }
        },
        &Stage::ALL,
    );
}

#[test]
fn a_wrong_first_gear_ratio_is_detected() {
    // ω_si = 2.9·ω_cr instead of 3.0·ω_cr: every mode in which the sun moves with the set.
    assert_detected(
        "first-gear ratio",
        |gb| {
            let carrier_r = gb.carrier_r;
            for t in lever_row(gb, gb.sun).iter_mut() {
                if t.0 == carrier_r {
                    t.1 *= 2.9 / 3.0;
                }
            }
        },
        &Stage::ALL,
    );
}

#[test]
fn a_wrong_inertia_is_detected() {
    assert_detected(
        "input-sun inertia",
        |gb| gb.net.members[gb.sun].inertia *= 1.01,
        &Stage::ALL,
    );
}

#[test]
fn a_reversed_sprag_is_detected_by_its_reaction_torque() {
    // The accelerations do not depend on the orientation of a locked element, only the sign of its
    // torque does: eq. 3.37 must catch it.
    assert_detected(
        "sprag a/b swapped",
        |gb| {
            let f = &mut gb.net.frictions[gb.sprag];
            let a = f.a;
            f.a = f.b.expect("the sprag has two members");
            f.b = Some(a);
        },
        &[Stage::FirstGear, Stage::TorquePhase],
    );
}

#[test]
fn a_reversed_clutch_2_is_detected() {
    // Slipping: the friction torque goes the wrong way (eqs 3.28, 3.32, 3.33); locked: the sign of
    // the reaction torque (3.38, 3.39).
    assert_detected(
        "clutch 2 a/b swapped",
        |gb| {
            let f = &mut gb.net.frictions[gb.clutch2];
            let a = f.a;
            f.a = f.b.expect("clutch 2 has two members");
            f.b = Some(a);
        },
        &[Stage::TorquePhase, Stage::InertiaPhase, Stage::SecondGear],
    );
}
