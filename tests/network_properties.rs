//! Properties of the network's mode matrices (`ModeMatrices`) on random networks built by hand.
//!
//! A mode solves `M·ω̇ = τ + Gᵀλ, G·ω̇ = 0`, with G the rigid couplings plus one row `e_a − e_b`
//! (`e_a` for a brake) per locked friction element. Everything below follows from that system and
//! M being diagonal and positive:
//!
//! * the accelerations are admissible (`G·ω̇ = 0`) and the constraint torques `Gᵀλ = M·ω̇ − τ` lie in
//!   the row space of G, i.e. they are orthogonal to every admissible speed: they do no work, and
//!   the power balance `ω·(M·ω̇) = ω·τ` holds for every admissible ω;
//! * a torque pattern that is itself a combination of constraint rows, `τ = Gᵀv` (an internal
//!   torque pair across a locked clutch, a gear mesh's reaction pair, ...), is absorbed entirely
//!   by the constraints: `ω̇ = 0`, `λ` changes by `−v`. For the admissible directions N (G·N = 0)
//!   the generalised momentum `p = Nᵀ M ω` obeys `ṗ = Nᵀ M ω̇ = Nᵀ τ`, so internal torques conserve
//!   it. For a network of clutches only (no gear, no brake) the all-ones vector is admissible in
//!   every mode, so the plain angular momentum obeys `Σ I ω̇ = Σ τ` in every mode;
//! * the M-orthogonal projection onto a mode with more locked elements keeps `Nᵀ M ω` (for a
//!   clutch-only chain: `Σ I ω` of every locked group, which then turns at one speed), satisfies
//!   the new constraints, is idempotent, and loses exactly the kinetic energy of the removed part
//!   (Pythagoras in the M inner product), so it never creates energy.
//!
//! The reference quantities (rank, null-space basis, the saddle-point solve) are computed here with
//! nalgebra directly, independently of the crate's own factorisation.
//!
//! Random networks: 2–6 members with inertias log-uniform in [0.01, 10]; candidate gears (ratio
//! ±[0.25, 4]), planetary sets and ground constraints between random members, each accepted only
//! if it removes one more independent degree of freedom, keeps at least one, and keeps G well
//! conditioned (σ_min/σ_max ≥ 1e-3); 0–4 friction elements between random members or to the
//! housing. Locking them can make rows redundant or freeze members: that is allowed and covered.
//! Modes whose G has a singular value in the grey zone between "zero" and "clearly non-zero"
//! (1e-9 < σ/σ_max < 1e-4: the rank itself is a matter of tolerance there) are discarded.
//!
//! The proptest runner uses a fixed seed and no failure persistence, so the suite is reproducible
//! and writes no files; change `SEED` to explore other cases.

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use shiftlab::network::{Constraint, LockSet, Member, ModeMatrices, Network};
use shiftlab::plant::{ChannelId, FrictionElement, FrictionLaw, NormalisedClutchLaw, OneWayLaw};

const SEED: u64 = 0x5eed_2024_0001;
/// Samples of τ and ω drawn per generated network.
const DRAWS: usize = 8;

fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(SEED),
        max_global_rejects: 10 * cases,
        ..Config::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Random networks
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone)]
enum Coupling {
    Gear {
        a: usize,
        b: usize,
        ratio: f64,
    },
    Planetary {
        sun: usize,
        ring: usize,
        carrier: usize,
        z_sun: f64,
        z_ring: f64,
    },
    Ground {
        m: usize,
    },
}

#[derive(Debug, Clone)]
struct Friction {
    a: usize,
    /// `None`: a brake to the housing.
    b: Option<usize>,
    one_way: bool,
}

#[derive(Debug, Clone)]
struct Recipe {
    inertias: Vec<f64>,
    couplings: Vec<Coupling>,
    frictions: Vec<Friction>,
    /// Raw bits for choosing modes.
    mask_a: u64,
    mask_b: u64,
    /// Seed of the τ and ω samples.
    seed: u64,
}

fn coupling(n: usize) -> BoxedStrategy<Coupling> {
    let gear =
        (0..n, 1..n, 0.25f64..4.0, any::<bool>()).prop_map(move |(a, d, r, neg)| Coupling::Gear {
            a,
            b: (a + d) % n,
            ratio: if neg { -r } else { r },
        });
    let ground = (0..n).prop_map(|m| Coupling::Ground { m });
    if n >= 3 {
        let planetary = (
            proptest::sample::subsequence((0..n).collect::<Vec<_>>(), 3).prop_shuffle(),
            12u32..40,
            40u32..100,
        )
            .prop_map(|(m, zs, zr)| Coupling::Planetary {
                sun: m[0],
                ring: m[1],
                carrier: m[2],
                z_sun: zs as f64,
                z_ring: zr as f64,
            });
        prop_oneof![4 => gear, 2 => planetary, 1 => ground].boxed()
    } else {
        prop_oneof![4 => gear, 1 => ground].boxed()
    }
}

fn friction(n: usize) -> impl Strategy<Value = Friction> {
    (0..n, 1..n, 0u8..5, any::<bool>()).prop_map(move |(a, d, kind, one_way)| Friction {
        a,
        // One in five is a brake.
        b: if kind == 0 { None } else { Some((a + d) % n) },
        one_way,
    })
}

fn recipe() -> impl Strategy<Value = Recipe> {
    (2usize..=6).prop_flat_map(|n| {
        (
            proptest::collection::vec((-2.0f64..1.0).prop_map(|e| 10f64.powf(e)), n),
            proptest::collection::vec(coupling(n), 0..=7),
            proptest::collection::vec(friction(n), 0..=4),
            any::<u64>(),
            any::<u64>(),
            any::<u64>(),
        )
            .prop_map(
                |(inertias, couplings, frictions, mask_a, mask_b, seed)| Recipe {
                    inertias,
                    couplings,
                    frictions,
                    mask_a,
                    mask_b,
                    seed,
                },
            )
    })
}

/// A network of clutches only: no gear, no brake, no ground.
fn clutch_recipe() -> impl Strategy<Value = Recipe> {
    (2usize..=6).prop_flat_map(|n| {
        (
            proptest::collection::vec((-2.0f64..1.0).prop_map(|e| 10f64.powf(e)), n),
            proptest::collection::vec(
                (0..n, 1..n).prop_map(move |(a, d)| Friction {
                    a,
                    b: Some((a + d) % n),
                    one_way: false,
                }),
                1..=6,
            ),
            any::<u64>(),
            any::<u64>(),
            any::<u64>(),
        )
            .prop_map(|(inertias, frictions, mask_a, mask_b, seed)| Recipe {
                inertias,
                couplings: Vec::new(),
                frictions,
                mask_a,
                mask_b,
                seed,
            })
    })
}

fn constraint_of(c: &Coupling) -> Constraint {
    match *c {
        Coupling::Gear { a, b, ratio } => Constraint::gear("gear", a, b, ratio),
        Coupling::Planetary {
            sun,
            ring,
            carrier,
            z_sun,
            z_ring,
        } => Constraint::planetary("planetary", sun, ring, carrier, z_sun, z_ring),
        Coupling::Ground { m } => Constraint::ground("ground", m),
    }
}

/// Builds the network: couplings are accepted in order while each removes one more independent
/// degree of freedom, at least one is left, and G stays well conditioned. All friction elements
/// are kept, whatever locking them does.
fn build(r: &Recipe) -> Network {
    build_with(r, false)
}

/// As [`build`], but a friction element is kept only if the network with all kept elements locked
/// still has a degree of freedom and a clear rank (it may be redundant: a second clutch across a
/// locked pair).
fn build_keeping_dof(r: &Recipe) -> Network {
    build_with(r, true)
}

fn build_with(r: &Recipe, keep_dof: bool) -> Network {
    let n = r.inertias.len();
    let mut net = Network {
        members: r
            .inertias
            .iter()
            .enumerate()
            .map(|(i, &inertia)| Member {
                name: format!("m{i}"),
                inertia,
                translating: false,
            })
            .collect(),
        ..Network::default()
    };
    for c in &r.couplings {
        if net.constraints.len() + 1 >= n {
            break;
        }
        let candidate = constraint_of(c);
        let mut trial = net.constraints.clone();
        trial.push(candidate.clone());
        let g = rows_to_matrix(&coupling_rows(&trial, n), n);
        let s = singular_values(&g);
        let s_max = s.iter().cloned().fold(0.0, f64::max);
        let s_min = s
            .iter()
            .take(trial.len())
            .cloned()
            .fold(f64::INFINITY, f64::min);
        if s_min >= 1e-3 * s_max {
            net.constraints.push(candidate);
        }
    }
    for (i, f) in r.frictions.iter().enumerate() {
        let law: Box<dyn FrictionLaw> = if f.one_way && f.b.is_some() {
            Box::new(OneWayLaw)
        } else {
            brake_law()
        };
        net.frictions.push(FrictionElement {
            name: format!("f{i}"),
            a: f.a,
            b: f.b,
            law,
        });
        if keep_dof {
            let rf = reference(&net, all_locked(&net));
            if rf.grey || rf.rank >= n {
                net.frictions.pop();
            }
        }
    }
    net
}

// ---------------------------------------------------------------------------------------------
// Independent reference computations
// ---------------------------------------------------------------------------------------------

fn coupling_rows(constraints: &[Constraint], n: usize) -> Vec<Vec<f64>> {
    constraints
        .iter()
        .map(|c| {
            let mut row = vec![0.0; n];
            for &(m, k) in &c.terms {
                row[m] += k;
            }
            row
        })
        .collect()
}

/// The lock row of a friction element: `e_a − e_b` (`e_a` for a brake).
fn lock_row(f: &FrictionElement, n: usize) -> Vec<f64> {
    let mut row = vec![0.0; n];
    row[f.a] += 1.0;
    if let Some(b) = f.b {
        row[b] -= 1.0;
    }
    row
}

/// Rows of G for a mode: couplings first, then one per locked element (in element order).
fn mode_rows(net: &Network, locked: LockSet) -> Vec<Vec<f64>> {
    let n = net.members.len();
    let mut rows = coupling_rows(&net.constraints, n);
    for (i, f) in net.frictions.iter().enumerate() {
        if locked & (1 << i) != 0 {
            rows.push(lock_row(f, n));
        }
    }
    rows
}

fn rows_to_matrix(rows: &[Vec<f64>], n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), n, |i, j| rows[i][j])
}

/// Singular values of `g` padded with zero rows to at least n rows (so there are n of them).
fn singular_values(g: &DMatrix<f64>) -> Vec<f64> {
    padded_svd(g).0
}

/// SVD of G padded to max(r, n) × n: n singular values (descending) and the full n × n Vᵀ.
fn padded_svd(g: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let n = g.ncols();
    let r = g.nrows().max(n);
    let padded = DMatrix::from_fn(r, n, |i, j| if i < g.nrows() { g[(i, j)] } else { 0.0 });
    let svd = padded.svd(false, true);
    let v_t = svd.v_t.expect("V computed");
    let s: Vec<f64> = svd.singular_values.iter().cloned().collect();
    // nalgebra sorts singular values in descending order; keep Vᵀ rows aligned with them.
    (s, v_t)
}

/// Reference analysis of a mode.
struct Reference {
    g: DMatrix<f64>,
    rank: usize,
    /// Orthonormal basis of the admissible speeds, n × (n − rank).
    null: DMatrix<f64>,
    /// A singular value lies in the grey zone, where the rank is a matter of tolerance.
    grey: bool,
}

fn reference(net: &Network, locked: LockSet) -> Reference {
    let n = net.members.len();
    let rows = mode_rows(net, locked);
    let g = rows_to_matrix(&rows, n);
    if rows.is_empty() {
        return Reference {
            g,
            rank: 0,
            null: DMatrix::identity(n, n),
            grey: false,
        };
    }
    let (s, v_t) = padded_svd(&g);
    let s_max = s.iter().cloned().fold(0.0, f64::max);
    let zero: Vec<usize> = (0..n).filter(|&i| s[i] <= 1e-9 * s_max).collect();
    let grey = s.iter().any(|&x| x > 1e-9 * s_max && x < 1e-4 * s_max);
    let mut null = DMatrix::zeros(n, zero.len());
    for (c, &i) in zero.iter().enumerate() {
        for j in 0..n {
            null[(j, c)] = v_t[(i, j)];
        }
    }
    Reference {
        g,
        rank: n - zero.len(),
        null,
        grey,
    }
}

fn mass(net: &Network) -> DMatrix<f64> {
    let n = net.members.len();
    DMatrix::from_fn(
        n,
        n,
        |i, j| if i == j { net.members[i].inertia } else { 0.0 },
    )
}

/// Solves the saddle-point system `[M Gᵀ; G 0]·[ω̇; −λ] = [τ; 0]` directly (G of full row rank).
fn kkt_solve(m: &DMatrix<f64>, g: &DMatrix<f64>, tau: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (n, r) = (m.nrows(), g.nrows());
    let mut k = DMatrix::zeros(n + r, n + r);
    k.view_mut((0, 0), (n, n)).copy_from(m);
    k.view_mut((0, n), (n, r)).copy_from(&g.transpose());
    k.view_mut((n, 0), (r, n)).copy_from(g);
    let mut rhs = DVector::zeros(n + r);
    for i in 0..n {
        rhs[i] = tau[i];
    }
    let x = k
        .lu()
        .solve(&rhs)
        .expect("non-singular saddle-point system");
    let acc = (0..n).map(|i| x[i]).collect();
    let lambda = (0..r).map(|i| -x[n + i]).collect();
    (acc, lambda)
}

fn locked_mask(net: &Network, raw: u64) -> LockSet {
    let nf = net.frictions.len();
    if nf == 0 { 0 } else { raw & ((1u64 << nf) - 1) }
}

fn all_locked(net: &Network) -> LockSet {
    locked_mask(net, u64::MAX)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn abs_dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x * y).abs()).sum()
}

fn inf_norm(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, x| m.max(x.abs()))
}

fn mat_vec(a: &DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    (a * DVector::from_column_slice(x))
        .iter()
        .cloned()
        .collect()
}

fn mat_t_vec(a: &DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    (a.transpose() * DVector::from_column_slice(x))
        .iter()
        .cloned()
        .collect()
}

/// Largest |coefficient| of G (1 without rows).
fn g_scale(g: &DMatrix<f64>) -> f64 {
    g.iter().fold(1.0, |m, x| m.max(x.abs()))
}

fn random_vec(rng: &mut ChaCha8Rng, n: usize, amp: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-amp..amp)).collect()
}

fn accelerations(mode: &ModeMatrices, tau: &[f64]) -> Vec<f64> {
    let mut acc = vec![0.0; tau.len()];
    mode.accelerations(tau, &mut acc);
    acc
}

fn projected(mode: &ModeMatrices, omega: &[f64]) -> Vec<f64> {
    let mut w = omega.to_vec();
    mode.project(&mut w);
    w
}

/// Members of each group of members joined by locked clutches (union–find).
fn locked_groups(net: &Network, locked: LockSet) -> Vec<Vec<usize>> {
    let n = net.members.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for (i, f) in net.frictions.iter().enumerate() {
        if locked & (1 << i) != 0 {
            let (ra, rb) = (root(&mut parent, f.a), root(&mut parent, f.b.unwrap()));
            parent[ra] = rb;
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut index = vec![usize::MAX; n];
    for j in 0..n {
        let r = root(&mut parent, j);
        if index[r] == usize::MAX {
            index[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[index[r]].push(j);
    }
    groups
}

// ---------------------------------------------------------------------------------------------
// Properties
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(config(128))]

    /// The generator keeps what it promises, and the mode's degrees of freedom and redundancy
    /// agree with an independent rank computation.
    #[test]
    fn dof_and_redundancy_match_an_independent_rank(r in recipe()) {
        let net = build(&r);
        let n = net.members.len();
        let base = reference(&net, 0);
        prop_assert_eq!(base.rank, net.constraints.len());
        prop_assert!(n - base.rank >= 1);
        for locked in [0, locked_mask(&net, r.mask_a), all_locked(&net)] {
            let rf = reference(&net, locked);
            prop_assume!(!rf.grey);
            let mode = ModeMatrices::new(&net, locked);
            prop_assert_eq!(mode.dof, n - rf.rank, "locked {:b}", locked);
            prop_assert_eq!(mode.redundant, rf.rank < rf.g.nrows(), "locked {:b}", locked);
        }
    }

    /// Property 1, general form (on networks that keep a degree of freedom with everything locked,
    /// so that there is a momentum to conserve). With every friction element locked, any torque pattern made of
    /// constraint rows (`τ = Gᵀv`: equal and opposite torques across a locked clutch, a brake
    /// reaction, a gear mesh's reaction pair) is carried by the constraints alone: it changes no
    /// acceleration, so it cannot change the generalised momentum `Nᵀ M ω`; and `Nᵀ M ω̇ = Nᵀ τ`
    /// for any τ (generalised momentum balance, Lagrange's equation in the admissible
    /// coordinates). Where λ is unique, each locked element's λ shifts by exactly −v_k.
    #[test]
    fn locked_network_conserves_generalised_momentum_under_internal_torques(r in recipe()) {
        let net = build_keeping_dof(&r);
        let n = net.members.len();
        let locked = all_locked(&net);
        let rf = reference(&net, locked);
        prop_assume!(!rf.grey);
        let mode = ModeMatrices::new(&net, locked);
        let m = mass(&net);
        let mut rng = ChaCha8Rng::seed_from_u64(r.seed);
        let rows = rf.g.nrows();
        let n_couplings = net.constraints.len();
        for _ in 0..DRAWS {
            let tau_ext = random_vec(&mut rng, n, 100.0);
            let v = random_vec(&mut rng, rows, 100.0);
            let tau_int = mat_t_vec(&rf.g, &v);
            let tau: Vec<f64> = tau_ext.iter().zip(&tau_int).map(|(a, b)| a + b).collect();
            let acc_ext = accelerations(&mode, &tau_ext);
            let acc = accelerations(&mode, &tau);
            let acc_int = accelerations(&mode, &tau_int);
            // Scale of an acceleration: |τ| over the smallest inertia.
            let i_min = r.inertias.iter().cloned().fold(f64::INFINITY, f64::min);
            let scale = (inf_norm(&tau_ext) + inf_norm(&tau_int)) / i_min;
            for j in 0..n {
                prop_assert!((acc[j] - acc_ext[j]).abs() <= 1e-9 * scale,
                    "member {}: {} vs {}", j, acc[j], acc_ext[j]);
                prop_assert!(acc_int[j].abs() <= 1e-9 * scale,
                    "internal torques accelerate member {}: {}", j, acc_int[j]);
            }
            // ṗ = Nᵀ M ω̇ = Nᵀ τ.
            let m_acc = mat_vec(&m, &acc_ext);
            for c in 0..rf.null.ncols() {
                let col: Vec<f64> = rf.null.column(c).iter().cloned().collect();
                let lhs = dot(&col, &m_acc);
                let rhs = dot(&col, &tau_ext);
                let s = abs_dot(&col, &tau_ext) + abs_dot(&col, &m_acc);
                prop_assert!((lhs - rhs).abs() <= 1e-10 * s.max(1e-300),
                    "generalised momentum balance, direction {}: {} vs {}", c, lhs, rhs);
            }
            if rf.rank == rows {
                for k in 0..net.frictions.len() {
                    // Every element is locked: its row follows the couplings, in element order.
                    let row = n_couplings + k;
                    let before = mode.lock_torque(k, &tau_ext).expect("locked");
                    let after = mode.lock_torque(k, &tau).expect("locked");
                    let s = before.abs() + v[row].abs() + inf_norm(&tau) * g_scale(&rf.g);
                    prop_assert!((after - (before - v[row])).abs() <= 1e-9 * s,
                        "element {}: λ {} → {}, v {}", k, before, after, v[row]);
                }
            }
        }
    }

    /// Property 1, plain form. With clutches only (no gear, no brake) the all-ones speed is
    /// admissible in every mode, so `Σ I ω̇ = Σ τ` whatever is locked, and an internal pair
    /// (+u on one member, −u on another, locked between them or not) leaves `Σ I ω̇ = 0`.
    #[test]
    fn clutch_network_conserves_angular_momentum(r in clutch_recipe()) {
        let net = build(&r);
        let n = net.members.len();
        let mut rng = ChaCha8Rng::seed_from_u64(r.seed);
        for locked in [0, locked_mask(&net, r.mask_a), all_locked(&net)] {
            let rf = reference(&net, locked);
            prop_assume!(!rf.grey);
            let mode = ModeMatrices::new(&net, locked);
            for _ in 0..DRAWS {
                let tau = random_vec(&mut rng, n, 100.0);
                let acc = accelerations(&mode, &tau);
                let p_dot: f64 = r.inertias.iter().zip(&acc).map(|(i, a)| i * a).sum();
                let s: f64 = tau.iter().map(|t| t.abs()).sum();
                prop_assert!((p_dot - tau.iter().sum::<f64>()).abs() <= 1e-10 * s,
                    "Σ I ω̇ = {} but Σ τ = {}", p_dot, tau.iter().sum::<f64>());

                let a = rng.random_range(0..n);
                let b = (a + rng.random_range(1..n)) % n;
                let u = rng.random_range(-100.0..100.0);
                let mut pair = vec![0.0; n];
                pair[a] = u;
                pair[b] = -u;
                let acc = accelerations(&mode, &pair);
                let p_dot: f64 = r.inertias.iter().zip(&acc).map(|(i, a)| i * a).sum();
                prop_assert!(p_dot.abs() <= 1e-10 * 2.0 * u.abs(),
                    "internal pair {}→{} changes the momentum at {}", a, b, p_dot);
            }
        }
    }

    /// Property 2, general form: projecting onto a mode with more locked elements.
    #[test]
    fn projection_onto_more_locks_keeps_momentum_and_never_creates_energy(r in recipe()) {
        let net = build(&r);
        let n = net.members.len();
        let locked_a = locked_mask(&net, r.mask_a);
        let locked_b = locked_a | locked_mask(&net, r.mask_b);
        let (rf_a, rf_b) = (reference(&net, locked_a), reference(&net, locked_b));
        prop_assume!(!rf_a.grey && !rf_b.grey);
        let (mode_a, mode_b) = (ModeMatrices::new(&net, locked_a), ModeMatrices::new(&net, locked_b));
        let m = mass(&net);
        let mut rng = ChaCha8Rng::seed_from_u64(r.seed);
        for _ in 0..DRAWS {
            let raw = random_vec(&mut rng, n, 100.0);
            let w_a = projected(&mode_a, &raw);
            let w_b = projected(&mode_b, &w_a);
            let w_scale = inf_norm(&raw).max(1.0) * g_scale(&rf_b.g);
            // Admissible in their modes.
            for (name, rf, w) in [("A", &rf_a, &w_a), ("B", &rf_b, &w_b)] {
                let res = mat_vec(&rf.g, w);
                prop_assert!(inf_norm(&res) <= 1e-9 * w_scale,
                    "projection onto mode {} violates G·ω = 0 by {:e}", name, inf_norm(&res));
            }
            // Idempotent.
            let again = projected(&mode_b, &w_b);
            for j in 0..n {
                prop_assert!((again[j] - w_b[j]).abs() <= 1e-9 * inf_norm(&raw).max(1.0));
            }
            // Energy: never created, and the loss is exactly the energy of the removed part.
            let (e_a, e_b) = (net.kinetic_energy(&w_a), net.kinetic_energy(&w_b));
            let diff: Vec<f64> = w_a.iter().zip(&w_b).map(|(a, b)| a - b).collect();
            let e_raw = net.kinetic_energy(&raw);
            prop_assert!(e_a <= e_raw * (1.0 + 1e-12) + 1e-300, "{} > {}", e_a, e_raw);
            prop_assert!(e_b <= e_a * (1.0 + 1e-12) + 1e-300, "{} > {}", e_b, e_a);
            prop_assert!((e_a - e_b - net.kinetic_energy(&diff)).abs() <= 1e-9 * e_raw.max(1e-300),
                "Pythagoras: {} − {} ≠ {}", e_a, e_b, net.kinetic_energy(&diff));
            // Generalised momentum along B's admissible directions is kept.
            let (p_a, p_b) = (mat_vec(&m, &w_a), mat_vec(&m, &w_b));
            for c in 0..rf_b.null.ncols() {
                let col: Vec<f64> = rf_b.null.column(c).iter().cloned().collect();
                let s = abs_dot(&col, &p_a) + abs_dot(&col, &p_b);
                prop_assert!((dot(&col, &p_a) - dot(&col, &p_b)).abs() <= 1e-9 * s.max(1e-300),
                    "momentum along direction {}: {} → {}", c, dot(&col, &p_a), dot(&col, &p_b));
            }
        }
    }

    /// Property 2, clutch-only chains: every group of members joined by locked clutches keeps its
    /// `Σ I ω` and turns at its momentum-weighted mean speed; members in no locked group keep
    /// their speed.
    #[test]
    fn projection_of_clutch_chains_keeps_each_groups_momentum(r in clutch_recipe()) {
        let net = build(&r);
        let n = net.members.len();
        let locked = locked_mask(&net, r.mask_a) | locked_mask(&net, r.mask_b);
        let rf = reference(&net, locked);
        prop_assume!(!rf.grey);
        let mode = ModeMatrices::new(&net, locked);
        let mut rng = ChaCha8Rng::seed_from_u64(r.seed);
        for _ in 0..DRAWS {
            let raw = random_vec(&mut rng, n, 100.0);
            let w = projected(&mode, &raw);
            prop_assert!(net.kinetic_energy(&w) <= net.kinetic_energy(&raw) * (1.0 + 1e-12));
            for (i, f) in net.frictions.iter().enumerate() {
                if locked & (1 << i) != 0 {
                    prop_assert!(f.slip(&w).abs() <= 1e-9 * inf_norm(&raw), "element {} slips", i);
                }
            }
            for group in locked_groups(&net, locked) {
                let p0: f64 = group.iter().map(|&j| r.inertias[j] * raw[j]).sum();
                let p1: f64 = group.iter().map(|&j| r.inertias[j] * w[j]).sum();
                let s: f64 = group.iter().map(|&j| (r.inertias[j] * raw[j]).abs()).sum();
                prop_assert!((p0 - p1).abs() <= 1e-10 * s, "group {:?}: {} → {}", group, p0, p1);
                let i_sum: f64 = group.iter().map(|&j| r.inertias[j]).sum();
                for &j in &group {
                    prop_assert!((w[j] - p0 / i_sum).abs() <= 1e-9 * inf_norm(&raw),
                        "member {} of {:?}: {} vs {}", j, group, w[j], p0 / i_sum);
                }
            }
        }
    }

    /// Property 3: the accelerations satisfy the constraints, the constraint torques
    /// `Gᵀλ = M ω̇ − τ` do no work on any admissible speed (`λᵀ G ω = 0`), and where G has full
    /// row rank both ω̇ and the lock torques agree with a direct saddle-point solve.
    #[test]
    fn accelerations_are_admissible_and_constraint_torques_do_no_work(r in recipe()) {
        let net = build(&r);
        let n = net.members.len();
        let m = mass(&net);
        let mut rng = ChaCha8Rng::seed_from_u64(r.seed);
        for locked in [0, locked_mask(&net, r.mask_a), all_locked(&net)] {
            let rf = reference(&net, locked);
            prop_assume!(!rf.grey);
            let mode = ModeMatrices::new(&net, locked);
            let i_min = r.inertias.iter().cloned().fold(f64::INFINITY, f64::min);
            for _ in 0..DRAWS {
                let tau = random_vec(&mut rng, n, 100.0);
                let acc = accelerations(&mode, &tau);
                let a_scale = inf_norm(&tau) / i_min * g_scale(&rf.g);
                let res = mat_vec(&rf.g, &acc);
                prop_assert!(inf_norm(&res) <= 1e-9 * a_scale,
                    "G·ω̇ = {:?} (locked {:b})", res, locked);

                // Constraint torques Gᵀλ = M ω̇ − τ against admissible speeds.
                let m_acc = mat_vec(&m, &acc);
                let reaction: Vec<f64> = m_acc.iter().zip(&tau).map(|(a, t)| a - t).collect();
                let w = projected(&mode, &random_vec(&mut rng, n, 100.0));
                let s = abs_dot(&m_acc, &w) + abs_dot(&tau, &w);
                prop_assert!(dot(&reaction, &w).abs() <= 1e-9 * s.max(1e-300),
                    "constraint torques do work {} on an admissible speed", dot(&reaction, &w));
                for c in 0..rf.null.ncols() {
                    let col: Vec<f64> = rf.null.column(c).iter().cloned().collect();
                    let s = abs_dot(&col, &m_acc) + abs_dot(&col, &tau);
                    prop_assert!(dot(&col, &reaction).abs() <= 1e-10 * s.max(1e-300));
                }

                for k in 0..net.frictions.len() {
                    let is_locked = locked & (1 << k) != 0;
                    prop_assert_eq!(mode.lock_torque(k, &tau).is_some(), is_locked);
                }
                if rf.rank == rf.g.nrows() {
                    let (acc_ref, lambda_ref) = kkt_solve(&m, &rf.g, &tau);
                    for j in 0..n {
                        prop_assert!((acc[j] - acc_ref[j]).abs() <= 1e-9 * a_scale,
                            "member {}: {} vs saddle-point {}", j, acc[j], acc_ref[j]);
                    }
                    let mut row = net.constraints.len();
                    for k in 0..net.frictions.len() {
                        if locked & (1 << k) != 0 {
                            let lam = mode.lock_torque(k, &tau).unwrap();
                            let s = lambda_ref.iter().fold(inf_norm(&tau), |a, x| a.max(x.abs()));
                            prop_assert!((lam - lambda_ref[row]).abs() <= 1e-9 * s,
                                "element {}: λ {} vs saddle-point {}", k, lam, lambda_ref[row]);
                            row += 1;
                        }
                    }
                }
            }
        }
    }

    /// Property 4: power balance. For an admissible ω, the kinetic energy changes at the power of
    /// the applied torques alone: `ω·(M ω̇) = ω·τ`.
    #[test]
    fn power_balance_holds_for_admissible_speeds(r in recipe()) {
        let net = build(&r);
        let n = net.members.len();
        let m = mass(&net);
        let mut rng = ChaCha8Rng::seed_from_u64(r.seed);
        for locked in [0, locked_mask(&net, r.mask_a), all_locked(&net)] {
            let rf = reference(&net, locked);
            prop_assume!(!rf.grey);
            let mode = ModeMatrices::new(&net, locked);
            for _ in 0..DRAWS {
                let tau = random_vec(&mut rng, n, 100.0);
                let w = projected(&mode, &random_vec(&mut rng, n, 100.0));
                let m_acc = mat_vec(&m, &accelerations(&mode, &tau));
                let (p_kin, p_in) = (dot(&w, &m_acc), dot(&w, &tau));
                let s = abs_dot(&w, &m_acc) + abs_dot(&w, &tau);
                prop_assert!((p_kin - p_in).abs() <= 1e-10 * s.max(1e-300),
                    "dE/dt = {} but applied power = {} (locked {:b})", p_kin, p_in, locked);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Hand-made cases
// ---------------------------------------------------------------------------------------------

/// Two members coupled by a clutch, with a third geared to the second: the internal pair across
/// the locked clutch is carried by it (λ = −u on member a), and the network does not move.
#[test]
fn internal_pair_across_a_locked_clutch_is_its_lock_torque() {
    let mut net = Network {
        members: [0.5, 0.2, 0.1]
            .iter()
            .enumerate()
            .map(|(i, &inertia)| Member {
                name: format!("m{i}"),
                inertia,
                translating: false,
            })
            .collect(),
        ..Network::default()
    };
    net.constraints.push(Constraint::gear("g", 1, 2, -2.5));
    net.frictions.push(FrictionElement {
        name: "c".into(),
        a: 0,
        b: Some(1),
        law: Box::new(OneWayLaw),
    });
    let mode = ModeMatrices::new(&net, 1);
    let tau = [7.0, -7.0, 0.0];
    let acc = accelerations(&mode, &tau);
    for a in acc {
        assert!(a.abs() < 1e-12, "{a}");
    }
    // Member a gets τ_a + λ = 0 from the pair and the clutch.
    approx::assert_relative_eq!(
        mode.lock_torque(0, &tau).unwrap(),
        -7.0,
        max_relative = 1e-12
    );
}

/// Two clutches in parallel, both locked: the second row repeats the first, the mode is flagged
/// redundant, and the pair's torque is split evenly (the documented minimum-norm split).
#[test]
fn parallel_locked_clutches_share_the_torque_evenly() {
    let mut net = Network {
        members: [0.3, 0.7]
            .iter()
            .enumerate()
            .map(|(i, &inertia)| Member {
                name: format!("m{i}"),
                inertia,
                translating: false,
            })
            .collect(),
        ..Network::default()
    };
    for name in ["c1", "c2"] {
        net.frictions.push(FrictionElement {
            name: name.into(),
            a: 0,
            b: Some(1),
            law: brake_law(),
        });
    }
    let mode = ModeMatrices::new(&net, 0b11);
    assert!(mode.redundant);
    assert_eq!(mode.dof, 1);
    let tau = [10.0, 0.0];
    // One body of 1.0 kg·m²: ω̇ = 10; member 0 needs 0.3·10 = 3 N·m, so the clutches take −7
    // from it in total, −3.5 each.
    let acc = accelerations(&mode, &tau);
    approx::assert_relative_eq!(acc[0], 10.0, max_relative = 1e-12);
    approx::assert_relative_eq!(acc[1], 10.0, max_relative = 1e-12);
    for k in 0..2 {
        approx::assert_relative_eq!(
            mode.lock_torque(k, &tau).unwrap(),
            -3.5,
            max_relative = 1e-12
        );
    }
}

/// A locked brake grounds its member: the mode is legitimate (the member is held by the housing,
/// just as a `Constraint::ground` would hold it), so `frozen` must be empty; a brake that could
/// not be chosen locked would chatter at zero speed.
#[test]
fn a_locked_brake_is_not_a_frozen_member() {
    let mut net = Network {
        members: vec![
            Member {
                name: "held".into(),
                inertia: 0.1,
                translating: false,
            },
            Member {
                name: "free".into(),
                inertia: 0.2,
                translating: false,
            },
        ],
        ..Network::default()
    };
    net.frictions.push(FrictionElement {
        name: "brake".into(),
        a: 0,
        b: None,
        law: brake_law(),
    });
    net.frictions.push(FrictionElement {
        name: "other".into(),
        a: 1,
        b: None,
        law: brake_law(),
    });
    let mode = ModeMatrices::new(&net, 0b01);
    assert_eq!(mode.dof, 1);
    assert!(mode.frozen.is_empty(), "frozen: {:?}", mode.frozen);
}

fn brake_law() -> Box<dyn FrictionLaw> {
    Box::new(NormalisedClutchLaw {
        mu: 0.5,
        peak: 1.1,
        geometry_m: 1.0,
        normal_force_max_n: 20.0,
        engagement: ChannelId(0),
    })
}
