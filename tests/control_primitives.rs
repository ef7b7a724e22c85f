//! Cross-module checks of the control primitives against independently derived numbers.

use shiftlab::control::{
    AntiWindup, BandLimitedWhiteNoise, FirstOrderLag, MovingAverage, NoiseConfig, Pid, PidConfig,
    Ramp,
};

const DT: f64 = 0.001;

/// P control of the thesis's clutch actuator lag (τ = 0.45 s, eq. 4.5): the loop
/// `y_{k+1} = y_k + (Kp·(r − y_k) − y_k)·g`, `g = 1 − e^{−dt/τ}`, settles at the
/// classical static value `y∞ = Kp/(1 + Kp)·r`.
#[test]
fn p_loop_on_actuator_lag_settles_at_static_gain() {
    let kp: f64 = 3.0;
    let r = 10.0;
    let mut pid = Pid::new(PidConfig::proportional(kp), DT);
    let mut lag = FirstOrderLag::new(FirstOrderLag::THESIS_ACTUATOR_TAU_S, 0.0);
    let mut y: f64 = 0.0;
    for _ in 0..10_000 {
        let u = pid.update(r, y);
        y = lag.step(u, DT);
    }
    assert!((y - kp / (1.0 + kp) * r).abs() < 1e-9, "{y}");
}

/// Adding integral action removes the static error; the output limit with conditional
/// integration does not prevent convergence, and the command stays inside the limits.
#[test]
fn pi_loop_with_limits_removes_static_error() {
    let cfg = PidConfig {
        ki: 4.0,
        u_min: 0.0,
        u_max: 12.0,
        anti_windup: AntiWindup::ConditionalIntegration,
        ..PidConfig::proportional(1.0)
    };
    let mut pid = Pid::new(cfg, DT);
    let mut lag = FirstOrderLag::new(0.45, 0.0);
    let mut y: f64 = 0.0;
    for _ in 0..30_000 {
        let u = pid.update(10.0, y);
        assert!((0.0..=12.0).contains(&u));
        y = lag.step(u, DT);
    }
    assert!((y - 10.0).abs() < 1e-6, "{y}");
    // At equilibrium the command equals the plant input that holds y = r: u = r.
    assert!((pid.output() - 10.0).abs() < 1e-6);
}

/// The thesis's five-sample moving average of white noise sampled at its hold rate is
/// the mean of 5 independent Gaussians: variance σ²/5.
#[test]
fn five_sample_average_divides_white_variance_by_five() {
    let cfg = NoiseConfig {
        seed: 17,
        power: 2.0,
        sample_time_s: DT,
        cutoff_hz: 0.0,
    };
    let mut noise = BandLimitedWhiteNoise::new(cfg);
    let mut avg = MovingAverage::new(MovingAverage::THESIS_WINDOW);
    // Keep every 5th average so the kept values are independent.
    let mut kept = Vec::new();
    for k in 0..500_000 {
        let m = avg.push(noise.sample(k as f64 * DT));
        if k % 5 == 4 {
            kept.push(m);
        }
    }
    let n: f64 = kept.len() as f64;
    let mean = kept.iter().sum::<f64>() / n;
    let var = kept.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    let expected = cfg.power / cfg.sample_time_s / 5.0;
    let rel_se = (2.0 / n).sqrt();
    assert!(
        (var / expected - 1.0).abs() < 5.0 * rel_se,
        "{var} vs {expected}"
    );
}

/// Inertia-phase reference: start at the filtered measured torque, ramp towards the
/// second-gear level and stay there.
#[test]
fn inertia_ramp_from_filtered_measurement() {
    let mut avg = MovingAverage::new(5);
    for torque in [612.0, 598.0, 605.0, 590.0, 595.0] {
        avg.push(torque);
    }
    let start = avg.value().unwrap(); // 3000/5 = 600
    assert_eq!(start, 600.0);
    let ramp = Ramp::towards(2.4, start, 800.0, 440.0);
    assert_eq!(ramp.value(2.4), 600.0);
    assert!((ramp.value(2.5) - 520.0).abs() < 1e-9);
    assert!((ramp.target_reached_at().unwrap() - 2.6).abs() < 1e-12);
    assert_eq!(ramp.value(2.61), 440.0);
    assert_eq!(ramp.value(4.0), 440.0);
}
