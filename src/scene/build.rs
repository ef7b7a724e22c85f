//! Turning a parsed scene into a network, its channels and its initial state, checking on the way
//! what parses but is physically wrong.

use super::error::{SceneError, SourceMap};
use super::schema::*;
use crate::integrate::Tolerance;
use crate::math::table::TableError;
use crate::math::{LevelTable, Table1};
use crate::network::{Constraint, Member, ModeMatrices, Network, SolverOptions};
use crate::plant::converter::TorqueConverter;
use crate::plant::engine::{Engine, IdleControl};
use crate::plant::shaft::ElasticShaft;
use crate::plant::sources::{QuadraticLoad, TorqueSource};
use crate::plant::tyre::{GRAVITY, RoadLoad, Tyre};
use crate::plant::{Channel, ChannelId, ChannelSource, Channels, FrictionElement, FrictionLaw};

const RPM: f64 = std::f64::consts::PI / 30.0;

/// A scene ready to simulate.
#[derive(Debug)]
pub struct BuiltScene {
    /// The network.
    pub network: Network,
    /// Its input channels.
    pub channels: Channels,
    /// Initial member speeds.
    pub initial_speeds: Vec<f64>,
    /// Integration options.
    pub solver: SolverOptions,
    /// Control tick, s.
    pub tick_s: f64,
    /// Run length, s.
    pub duration_s: f64,
    /// Record every this many ticks.
    pub record_every: usize,
}

/// Builds the network of `scene`, reporting errors against `map`.
pub fn build(scene: &Scene, map: &SourceMap) -> Result<BuiltScene, SceneError> {
    let b = Builder { scene, map };
    b.build()
}

struct Builder<'a> {
    scene: &'a Scene,
    map: &'a SourceMap<'a>,
}

impl Builder<'_> {
    fn err(&self, item: &str, field: &str, message: String) -> SceneError {
        let needle = format!("{field}:");
        self.map.error_at(
            Some(item),
            Some(&needle),
            &format!("{item}.{field}"),
            message,
        )
    }

    fn build(&self) -> Result<BuiltScene, SceneError> {
        let s = self.scene;
        let solver = &s.solver;
        let check = |ok: bool, field: &str, msg: String| {
            if ok {
                Ok(())
            } else {
                Err(self.map.error_at(
                    None,
                    Some(&format!("{field}:")),
                    &format!("solver.{field}"),
                    msg,
                ))
            }
        };
        check(
            solver.duration_s > 0.0 && solver.duration_s.is_finite(),
            "duration_s",
            format!(
                "expected a positive run length in s, got {}",
                solver.duration_s
            ),
        )?;
        check(
            solver.tick_s > 1e-6 && solver.tick_s <= 0.1,
            "tick_s",
            format!(
                "expected a control tick between 1e-6 s and 0.1 s (a TCU runs at 1 ms), got {}",
                solver.tick_s
            ),
        )?;
        check(
            solver.rtol > 1e-14 && solver.rtol < 0.1,
            "rtol",
            format!(
                "expected a relative tolerance between 1e-14 and 0.1, got {}",
                solver.rtol
            ),
        )?;
        check(
            solver.atol > 0.0 && solver.atol < 1.0,
            "atol",
            format!(
                "expected an absolute tolerance between 0 and 1, got {}",
                solver.atol
            ),
        )?;
        check(
            solver.record_every >= 1,
            "record_every",
            "expected at least 1".into(),
        )?;

        let mut net = Network::default();
        let mut speeds = Vec::new();
        for m in &s.members {
            if !(m.inertia_kgm2 > 0.0 && m.inertia_kgm2.is_finite()) {
                return Err(self.err(
                    &m.name,
                    "inertia_kgm2",
                    format!(
                        "expected a positive moment of inertia in kg·m², got {}",
                        m.inertia_kgm2
                    ),
                ));
            }
            let w = match (m.speed_rad_s, m.speed_rpm) {
                (Some(_), Some(_)) => {
                    return Err(self.err(
                        &m.name,
                        "speed_rpm",
                        "give either speed_rad_s or speed_rpm, not both".into(),
                    ));
                }
                (Some(w), None) => w,
                (None, Some(rpm)) => rpm * RPM,
                (None, None) => 0.0,
            };
            self.unique(&net, &m.name)?;
            net.members.push(Member {
                name: m.name.clone(),
                inertia: m.inertia_kgm2,
                translating: false,
            });
            speeds.push(w);
        }
        for body in &s.bodies {
            if !(body.mass_kg > 0.0 && body.mass_kg.is_finite()) {
                return Err(self.err(
                    &body.name,
                    "mass_kg",
                    format!("expected a positive mass in kg, got {}", body.mass_kg),
                ));
            }
            self.unique(&net, &body.name)?;
            net.members.push(Member {
                name: body.name.clone(),
                inertia: body.mass_kg,
                translating: true,
            });
            speeds.push(body.speed_m_s);
        }

        let mut channels = Channels::default();
        for c in &s.channels {
            if channels.find(&c.name).is_some() {
                return Err(self.err(
                    &c.name,
                    "name",
                    "a channel of this name exists already: names must be unique".into(),
                ));
            }
            if c.lag_s < 0.0 {
                return Err(self.err(
                    &c.name,
                    "lag_s",
                    format!("expected a lag time constant >= 0 s, got {}", c.lag_s),
                ));
            }
            if c.min > c.max {
                return Err(self.err(
                    &c.name,
                    "max",
                    format!("max = {} is below min = {}", c.max, c.min),
                ));
            }
            let source = match &c.signal {
                Some(sig) => {
                    sig.validate().map_err(|m| self.err(&c.name, "signal", m))?;
                    ChannelSource::Signal {
                        signal: sig.clone(),
                        started_s: 0.0,
                    }
                }
                None => ChannelSource::Held(c.initial),
            };
            channels.add(Channel {
                name: c.name.clone(),
                source,
                lag_s: c.lag_s,
                limits: (c.min, c.max),
            });
        }

        for c in &s.couplings {
            self.coupling(&mut net, c)?;
        }
        let grade = s.road.grade_rad;
        if !(grade.abs() < 0.8) {
            return Err(self.map.error_at(
                None,
                Some("grade_rad:"),
                "road.grade_rad",
                format!("expected a grade in rad within ±0.8 (±80 %), got {grade}"),
            ));
        }
        for p in &s.parts {
            self.part(&mut net, &channels, p, grade)?;
        }

        // Structure checks: every member connected, the rigid couplings consistent.
        if let Some(name) = net.unconnected_members().first() {
            return Err(self.err(name, "name", format!("member `{name}` is connected to nothing: add a coupling, clutch or part that uses it, or remove it")));
        }
        let base = ModeMatrices::new(&net, 0);
        if base.redundant || !base.frozen.is_empty() || base.dof == 0 {
            let culprit = s.couplings.last().map(coupling_name).unwrap_or("couplings");
            let frozen: Vec<&str> = base
                .frozen
                .iter()
                .map(|&i| net.members[i].name.as_str())
                .collect();
            return Err(self.err(culprit, "name", format!(
                "the rigid couplings over-constrain the network: {}; each coupling must remove one \
                 independent degree of freedom",
                if frozen.is_empty() { "some constraints repeat or contradict others".to_string() } else { format!("they force {} to stand still", frozen.join(", ")) }
            )));
        }
        Ok(BuiltScene {
            network: net,
            channels,
            initial_speeds: speeds,
            solver: SolverOptions {
                tolerance: Tolerance {
                    rtol: solver.rtol,
                    atol: solver.atol,
                },
                max_step_s: solver.tick_s,
                ..SolverOptions::default()
            },
            tick_s: solver.tick_s,
            duration_s: solver.duration_s,
            record_every: solver.record_every,
        })
    }

    fn unique(&self, net: &Network, name: &str) -> Result<(), SceneError> {
        if net.member(name).is_some() || name == "ground" {
            return Err(self.err(name, "name", format!("`{name}` is used twice (or is the reserved name `ground`): member and body names must be unique")));
        }
        Ok(())
    }

    fn member(
        &self,
        net: &Network,
        item: &str,
        field: &str,
        name: &str,
    ) -> Result<usize, SceneError> {
        net.member(name).ok_or_else(|| {
            let known: Vec<&str> = net.members.iter().map(|m| m.name.as_str()).collect();
            self.err(
                item,
                field,
                format!(
                    "no member named `{name}`; members are: {}",
                    known.join(", ")
                ),
            )
        })
    }

    fn channel(
        &self,
        channels: &Channels,
        item: &str,
        field: &str,
        name: &str,
    ) -> Result<ChannelId, SceneError> {
        channels.find(name).ok_or_else(|| {
            let known: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
            self.err(
                item,
                field,
                format!(
                    "no channel named `{name}`; channels are: {}",
                    known.join(", ")
                ),
            )
        })
    }

    fn table(
        &self,
        item: &str,
        field: &str,
        points: &[(f64, f64)],
        x_scale: f64,
    ) -> Result<Table1, SceneError> {
        let scaled: Vec<(f64, f64)> = points.iter().map(|&(x, y)| (x * x_scale, y)).collect();
        Table1::new(&scaled).map_err(|e| {
            let e = match e {
                TableError::NotIncreasing { index, x_before, x } => TableError::NotIncreasing {
                    index,
                    x_before: x_before / x_scale,
                    x: x / x_scale,
                },
                other => other,
            };
            self.err(item, field, format!("{e}"))
        })
    }

    fn positive(&self, item: &str, field: &str, v: f64, what: &str) -> Result<(), SceneError> {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(self.err(item, field, format!("expected a positive {what}, got {v}")))
        }
    }

    fn coupling(&self, net: &mut Network, c: &CouplingSpec) -> Result<(), SceneError> {
        match c {
            CouplingSpec::Gear { name, a, b, ratio } => {
                let ia = self.member(net, name, "a", a)?;
                let ib = self.member(net, name, "b", b)?;
                if !(ratio.is_finite() && *ratio != 0.0) {
                    return Err(self.err(
                        name,
                        "ratio",
                        format!("expected a finite non-zero ratio, got {ratio}"),
                    ));
                }
                net.constraints.push(Constraint::gear(name, ia, ib, *ratio));
            }
            CouplingSpec::Planetary {
                name,
                sun,
                ring,
                carrier,
                sun_teeth,
                ring_teeth,
            } => {
                let s = self.member(net, name, "sun", sun)?;
                let r = self.member(net, name, "ring", ring)?;
                let c = self.member(net, name, "carrier", carrier)?;
                self.positive(name, "sun_teeth", *sun_teeth, "tooth count")?;
                if !(ring_teeth > sun_teeth) {
                    return Err(self.err(name, "ring_teeth", format!("expected more ring teeth than sun teeth, got {ring_teeth} <= {sun_teeth}")));
                }
                net.constraints.push(Constraint::planetary(
                    name,
                    s,
                    r,
                    c,
                    *sun_teeth,
                    *ring_teeth,
                ));
            }
            CouplingSpec::Lever { name, members } => {
                if members.len() < 3 {
                    return Err(self.err(name, "members", "a lever needs at least three (member, position) entries: two fix it, the rest are coupled".into()));
                }
                let resolve = |m: &str| -> Result<Option<usize>, SceneError> {
                    if m == "ground" {
                        Ok(None)
                    } else {
                        self.member(net, name, "members", m).map(Some)
                    }
                };
                let (m0, p0) = (&members[0].0, members[0].1);
                let (m1, p1) = (&members[1].0, members[1].1);
                if p1 == p0 {
                    return Err(self.err(
                        name,
                        "members",
                        "the first two lever positions must differ".into(),
                    ));
                }
                let (i0, i1) = (resolve(m0)?, resolve(m1)?);
                let rest: Vec<(Option<usize>, f64)> = members[2..]
                    .iter()
                    .map(|(m, p)| resolve(m).map(|i| (i, *p)))
                    .collect::<Result<_, _>>()?;
                for (i, p) in rest {
                    // ω − (1 − x)·ω_0 − x·ω_1 = 0 with x = (p − p0)/(p1 − p0).
                    let x = (p - p0) / (p1 - p0);
                    let mut terms = Vec::new();
                    if let Some(i) = i {
                        terms.push((i, 1.0));
                    }
                    if let Some(i0) = i0 {
                        terms.push((i0, -(1.0 - x)));
                    }
                    if let Some(i1) = i1 {
                        terms.push((i1, -x));
                    }
                    if terms.is_empty() {
                        return Err(self.err(
                            name,
                            "members",
                            "a lever of the housing alone couples nothing".into(),
                        ));
                    }
                    net.constraints.push(Constraint {
                        name: name.clone(),
                        terms,
                    });
                }
            }
            CouplingSpec::Ground { name, member } => {
                let m = self.member(net, name, "member", member)?;
                net.constraints.push(Constraint::ground(name, m));
            }
        }
        Ok(())
    }

    fn part(
        &self,
        net: &mut Network,
        ch: &Channels,
        p: &PartSpec,
        grade: f64,
    ) -> Result<(), SceneError> {
        let name = p.name();
        if net.force(name).is_some() || net.friction(name).is_some() {
            return Err(self.err(
                name,
                "name",
                format!("a part named `{name}` exists already: part names must be unique"),
            ));
        }
        match p {
            PartSpec::Engine {
                name,
                member,
                throttle,
                spark_cut,
                full_load_Nm_vs_rpm,
                friction_Nm_vs_rpm,
                part_load,
                dead_time_s,
                torque_lag_s,
                initial_throttle,
                spark_cut_max,
                idle,
            } => {
                let m = self.member(net, name, "member", member)?;
                let thr = self.channel(ch, name, "throttle", throttle)?;
                let cut = spark_cut
                    .as_ref()
                    .map(|c| self.channel(ch, name, "spark_cut", c))
                    .transpose()?;
                let full = self.table(name, "full_load_Nm_vs_rpm", full_load_Nm_vs_rpm, RPM)?;
                let fric = self.table(name, "friction_Nm_vs_rpm", friction_Nm_vs_rpm, RPM)?;
                let mut levels = Vec::new();
                for (level, curve) in part_load {
                    if !(0.0..=1.0).contains(level) {
                        return Err(self.err(
                            name,
                            "part_load",
                            format!("throttle levels must lie in 0..1, got {level}"),
                        ));
                    }
                    levels.push((*level, self.table(name, "part_load", curve, RPM)?));
                }
                let map = LevelTable::new(levels)
                    .map_err(|e| self.err(name, "part_load", format!("throttle levels: {e}")))?;
                if *dead_time_s < 0.0 || *torque_lag_s < 0.0 {
                    return Err(self.err(
                        name,
                        "dead_time_s",
                        "dead time and torque lag must not be negative".into(),
                    ));
                }
                if !(0.0..=1.0).contains(spark_cut_max) {
                    return Err(self.err(
                        name,
                        "spark_cut_max",
                        format!("expected a fraction in 0..1, got {spark_cut_max}"),
                    ));
                }
                let idle = idle.as_ref().map(|i| IdleControl {
                    speed_rad_s: i.speed_rpm * RPM,
                    gain: i.gain,
                    max_throttle: i.max_throttle,
                });
                net.forces.push(Box::new(Engine::new(
                    name.clone(),
                    m,
                    full,
                    fric,
                    map,
                    thr,
                    cut,
                    *spark_cut_max,
                    *dead_time_s,
                    *torque_lag_s,
                    *initial_throttle,
                    idle,
                )));
            }
            PartSpec::TorqueConverter {
                name,
                pump,
                turbine,
                capacity_factor,
                torque_ratio,
            } => {
                let p = self.member(net, name, "pump", pump)?;
                let t = self.member(net, name, "turbine", turbine)?;
                let cap = self.table(name, "capacity_factor", capacity_factor, 1.0)?;
                let tr = self.table(name, "torque_ratio", torque_ratio, 1.0)?;
                for (field, table) in [("capacity_factor", &cap), ("torque_ratio", &tr)] {
                    let (lo, hi) = table.x_range();
                    if lo > 0.0 || hi < 1.0 {
                        return Err(self.err(
                            name,
                            field,
                            format!("the table must cover speed ratio 0..1, it covers {lo}..{hi}"),
                        ));
                    }
                }
                if cap.points().any(|(_, y)| y <= 0.0) {
                    return Err(self.err(
                        name,
                        "capacity_factor",
                        "capacity factors must be positive".into(),
                    ));
                }
                net.forces.push(Box::new(TorqueConverter {
                    name: name.clone(),
                    pump: p,
                    turbine: t,
                    capacity: cap,
                    torque_ratio: tr,
                }));
            }
            PartSpec::WetClutch {
                name,
                a,
                b,
                pressure,
                area_radius_faces_m3,
                mu1,
                mu2_s_per_rad,
                mu_max,
                mu_static,
                kiss_pressure_Pa,
            } => {
                let ia = self.member(net, name, "a", a)?;
                let ib = b
                    .as_ref()
                    .map(|b| self.member(net, name, "b", b))
                    .transpose()?;
                let pc = self.channel(ch, name, "pressure", pressure)?;
                self.positive(
                    name,
                    "area_radius_faces_m3",
                    *area_radius_faces_m3,
                    "area × radius × faces in m³",
                )?;
                self.positive(name, "mu1", *mu1, "friction coefficient")?;
                self.positive(name, "mu_static", *mu_static, "friction coefficient")?;
                if mu_max < mu1 {
                    return Err(self.err(
                        name,
                        "mu_max",
                        format!("mu_max = {mu_max} is below mu1 = {mu1}"),
                    ));
                }
                if *kiss_pressure_Pa < 0.0 {
                    return Err(self.err(
                        name,
                        "kiss_pressure_Pa",
                        "expected a pressure >= 0 Pa".into(),
                    ));
                }
                net.frictions.push(FrictionElement {
                    name: name.clone(),
                    a: ia,
                    b: ib,
                    law: FrictionLaw::Wet {
                        area_radius_faces_m3: *area_radius_faces_m3,
                        mu1: *mu1,
                        mu2_s_per_rad: *mu2_s_per_rad,
                        mu_max: *mu_max,
                        mu_static: *mu_static,
                        kiss_pressure_pa: *kiss_pressure_Pa,
                        pressure: pc,
                    },
                });
            }
            PartSpec::Clutch {
                name,
                a,
                b,
                engagement,
                mu,
                peak,
                geometry_m,
                normal_force_max_N,
            } => {
                let ia = self.member(net, name, "a", a)?;
                let ib = b
                    .as_ref()
                    .map(|b| self.member(net, name, "b", b))
                    .transpose()?;
                let e = self.channel(ch, name, "engagement", engagement)?;
                self.positive(name, "mu", *mu, "friction coefficient")?;
                if *peak < 1.0 {
                    return Err(self.err(
                        name,
                        "peak",
                        format!("expected a break-away/sliding ratio >= 1, got {peak}"),
                    ));
                }
                self.positive(
                    name,
                    "normal_force_max_N",
                    *normal_force_max_N,
                    "force in N",
                )?;
                net.frictions.push(FrictionElement {
                    name: name.clone(),
                    a: ia,
                    b: ib,
                    law: FrictionLaw::Normalised {
                        mu: *mu,
                        peak: *peak,
                        geometry_m: *geometry_m,
                        normal_force_max_n: *normal_force_max_N,
                        engagement: e,
                    },
                });
            }
            PartSpec::OneWayClutch { name, a, b } => {
                let ia = self.member(net, name, "a", a)?;
                let ib = self.member(net, name, "b", b)?;
                net.frictions.push(FrictionElement {
                    name: name.clone(),
                    a: ia,
                    b: Some(ib),
                    law: FrictionLaw::OneWay,
                });
            }
            PartSpec::ElasticShaft {
                name,
                a,
                b,
                stiffness_Nm_per_rad,
                damping_Nms_per_rad,
                ratio,
            } => {
                let ia = self.member(net, name, "a", a)?;
                let ib = self.member(net, name, "b", b)?;
                self.positive(
                    name,
                    "stiffness_Nm_per_rad",
                    *stiffness_Nm_per_rad,
                    "stiffness in N·m/rad",
                )?;
                if *damping_Nms_per_rad < 0.0 {
                    return Err(self.err(
                        name,
                        "damping_Nms_per_rad",
                        "expected a damping >= 0 N·m·s/rad".into(),
                    ));
                }
                net.forces.push(Box::new(ElasticShaft {
                    name: name.clone(),
                    a: ia,
                    b: ib,
                    ratio: *ratio,
                    stiffness: *stiffness_Nm_per_rad,
                    damping: *damping_Nms_per_rad,
                    initial_twist_rad: 0.0,
                }));
            }
            PartSpec::Tyre {
                name,
                wheel,
                body,
                radius_m,
                slip_slope,
                mu_max,
                slip_speed_floor_m_s,
            } => {
                let w = self.member(net, name, "wheel", wheel)?;
                let bd = self.body(net, name, "body", body)?;
                self.positive(name, "radius_m", *radius_m, "radius in m")?;
                self.positive(name, "slip_slope", *slip_slope, "slip slope")?;
                self.positive(name, "mu_max", *mu_max, "force coefficient")?;
                self.positive(
                    name,
                    "slip_speed_floor_m_s",
                    *slip_speed_floor_m_s,
                    "speed in m/s",
                )?;
                let mass = net.members[bd].inertia;
                net.forces.push(Box::new(Tyre {
                    name: name.clone(),
                    wheel: w,
                    body: bd,
                    radius_m: *radius_m,
                    slip_slope: *slip_slope,
                    mu_max: *mu_max,
                    normal_load_n: mass * GRAVITY * grade.cos(),
                    slip_speed_floor_m_s: *slip_speed_floor_m_s,
                }));
            }
            PartSpec::RoadLoad {
                name,
                body,
                drag_coefficient,
                frontal_area_m2,
                air_density_kg_m3,
                rolling_resistance,
                rolling_speed_floor_m_s,
            } => {
                let bd = self.body(net, name, "body", body)?;
                for (field, v) in [
                    ("drag_coefficient", drag_coefficient),
                    ("frontal_area_m2", frontal_area_m2),
                    ("air_density_kg_m3", air_density_kg_m3),
                    ("rolling_resistance", rolling_resistance),
                ] {
                    if *v < 0.0 {
                        return Err(self.err(
                            name,
                            field,
                            format!("expected a value >= 0, got {v}"),
                        ));
                    }
                }
                self.positive(
                    name,
                    "rolling_speed_floor_m_s",
                    *rolling_speed_floor_m_s,
                    "speed in m/s",
                )?;
                net.forces.push(Box::new(RoadLoad {
                    name: name.clone(),
                    body: bd,
                    mass_kg: net.members[bd].inertia,
                    air_density: *air_density_kg_m3,
                    drag_coefficient: *drag_coefficient,
                    frontal_area_m2: *frontal_area_m2,
                    rolling_resistance: *rolling_resistance,
                    grade_rad: grade,
                    rolling_speed_floor_m_s: *rolling_speed_floor_m_s,
                }));
            }
            PartSpec::TorqueSource {
                name,
                member,
                reaction,
                torque,
            } => {
                let m = self.member(net, name, "member", member)?;
                let r = reaction
                    .as_ref()
                    .map(|r| self.member(net, name, "reaction", r))
                    .transpose()?;
                let t = self.channel(ch, name, "torque", torque)?;
                net.forces.push(Box::new(TorqueSource {
                    name: name.clone(),
                    member: m,
                    reaction: r,
                    torque: t,
                }));
            }
            PartSpec::QuadraticLoad {
                name,
                member,
                c0_Nm,
                c1_Nms,
                c2_Nms2,
                speed_floor_rad_s,
            } => {
                let m = self.member(net, name, "member", member)?;
                self.positive(
                    name,
                    "speed_floor_rad_s",
                    *speed_floor_rad_s,
                    "speed in rad/s",
                )?;
                net.forces.push(Box::new(QuadraticLoad {
                    name: name.clone(),
                    member: m,
                    c0: *c0_Nm,
                    c1: *c1_Nms,
                    c2: *c2_Nms2,
                    speed_floor_rad_s: *speed_floor_rad_s,
                }));
            }
        }
        Ok(())
    }

    fn body(
        &self,
        net: &Network,
        item: &str,
        field: &str,
        name: &str,
    ) -> Result<usize, SceneError> {
        let i = self.member(net, item, field, name)?;
        if !net.members[i].translating {
            return Err(self.err(
                item,
                field,
                format!("`{name}` is a rotating member; expected a body from `bodies`"),
            ));
        }
        Ok(i)
    }
}

fn coupling_name(c: &CouplingSpec) -> &str {
    match c {
        CouplingSpec::Gear { name, .. }
        | CouplingSpec::Planetary { name, .. }
        | CouplingSpec::Lever { name, .. }
        | CouplingSpec::Ground { name, .. } => name,
    }
}
