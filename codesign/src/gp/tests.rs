use nalgebra::{DMatrix, DVector};

use super::*;

fn correlation(b: &[f64], t: usize, i: usize, j: usize) -> f64 {
    b[i * t + j] / (b[i * t + i] * b[j * t + j]).sqrt()
}

#[test]
fn posterior_equals_the_closed_form_on_tiny_data() {
    let x = vec![
        vec![0.1, 0.7],
        vec![0.4, 0.2],
        vec![0.9, 0.5],
        vec![0.3, 0.3],
    ];
    let task = vec![0, 1, 0, 1];
    let y = vec![1.0, -0.5, 0.3, 2.0];
    let hyper = Hyper {
        log_lengths: vec![0.4f64.ln(), 0.7f64.ln()],
        w: vec![0.8, -0.3],
        log_kappa: vec![0.2f64.ln(), 0.5f64.ln()],
        log_noise: 0.05f64.ln(),
    };
    let gp = Gp::with_hyper(&x, &task, &y, hyper.clone()).unwrap();
    // The closed form, written out: standardise (each task by its own mean and, with
    // fewer than MIN_TASK_OBSERVATIONS each, the pooled spread), build K,
    // mean = m_h + s_h k*^T K^{-1} y_s, variance = s_h^2 (k** - k*^T K^{-1} k*).
    let stats = |t: usize| {
        let m = y.iter().sum::<f64>() / 4.0;
        let spread = (y.iter().map(|v| (v - m).powi(2)).sum::<f64>() / 4.0).sqrt();
        let own: Vec<f64> = (0..4).filter(|i| task[*i] == t).map(|i| y[i]).collect();
        ((own[0] + own[1]) / 2.0, spread)
    };
    let b = |i: usize, j: usize| {
        let w = [0.8, -0.3];
        w[i] * w[j] + if i == j { [0.2, 0.5][i] } else { 0.0 }
    };
    let k = |a: &[f64], c: &[f64]| {
        let r = (((a[0] - c[0]) / 0.4).powi(2) + ((a[1] - c[1]) / 0.7).powi(2)).sqrt();
        (1.0 + 5f64.sqrt() * r + 5.0 / 3.0 * r * r) * (-(5f64.sqrt()) * r).exp()
    };
    let kmat = DMatrix::from_fn(4, 4, |i, j| {
        b(task[i], task[j]) * k(&x[i], &x[j]) + if i == j { 0.05 } else { 0.0 }
    });
    let kinv = kmat.try_inverse().unwrap();
    let ys = DVector::from_fn(4, |i, _| {
        let (m, s) = stats(task[i]);
        (y[i] - m) / s
    });
    for (xs, h) in [
        (vec![0.5, 0.5], 0),
        (vec![0.15, 0.65], 1),
        (vec![0.9, 0.5], 0),
    ] {
        let kstar = DVector::from_fn(4, |i, _| b(h, task[i]) * k(&xs, &x[i]));
        let (m, s) = stats(h);
        let mean = m + s * (kstar.transpose() * &kinv * &ys)[(0, 0)];
        let var = s * s * (b(h, h) - (kstar.transpose() * &kinv * &kstar)[(0, 0)]);
        let (pm, pv) = gp.predict(&xs, h);
        assert!((pm - mean).abs() < 1e-10, "mean {pm} vs {mean}");
        assert!((pv - var).abs() < 1e-10, "variance {pv} vs {var}");
    }
    let xs = [0.25, 0.6];
    let mean = (gp.predict(&xs, 0).0 + gp.predict(&xs, 1).0) / 2.0;
    assert!((gp.mean_over_tasks(&xs) - mean).abs() < 1e-12);
}

#[test]
fn likelihood_gradient_matches_central_differences() {
    let mut rng = Rng::new(3);
    let x: Vec<Vec<f64>> = (0..14).map(|_| vec![rng.unit(), rng.unit()]).collect();
    let task: Vec<usize> = (0..14).map(|i| i % 3).collect();
    let y: Vec<f64> = x
        .iter()
        .zip(&task)
        .map(|(v, t)| (4.0 * v[0]).sin() + 0.5 * *t as f64 * v[1] + 0.1 * rng.standard_normal())
        .collect();
    let h = Hyper {
        log_lengths: vec![0.35f64.ln(), 0.8f64.ln()],
        w: vec![0.9, 0.2, -0.4, 0.6, 0.3, -0.7],
        log_kappa: vec![0.1f64.ln(), 0.3f64.ln(), 0.05f64.ln()],
        log_noise: 0.02f64.ln(),
    };
    let (_, grad) = log_marginal_likelihood(&x, &task, &y, &h).unwrap();
    let theta = h.pack();
    for (p, g) in grad.iter().enumerate() {
        let eps = 1e-5;
        let at = |delta: f64| {
            let mut v = theta.clone();
            v[p] += delta;
            log_marginal_likelihood(&x, &task, &y, &Hyper::unpack(&v, 2, 3, 2))
                .unwrap()
                .0
        };
        let fd = (at(eps) - at(-eps)) / (2.0 * eps);
        let rel = (g - fd).abs() / fd.abs().max(1e-3);
        assert!(
            rel < 1e-5,
            "parameter {p}: analytic {g}, central difference {fd}"
        );
    }
}

/// Observations of two tasks at different inputs (each task sees its own 12 points).
fn two_task_data(second: impl Fn(f64) -> f64) -> (Vec<Vec<f64>>, Vec<usize>, Vec<f64>) {
    let mut rng = Rng::new(11);
    let (mut x, mut task, mut y) = (Vec::new(), Vec::new(), Vec::new());
    for t in 0..2 {
        for _ in 0..12 {
            let u = rng.unit();
            x.push(vec![u]);
            task.push(t);
            y.push(if t == 0 { (6.0 * u).sin() } else { second(u) });
        }
    }
    (x, task, y)
}

#[test]
fn fitted_coregionalisation_shows_the_correlation_of_the_tasks() {
    let config = GpConfig::default();
    let (x, task, y) = two_task_data(|u| 3.0 * (6.0 * u).sin() + 2.0);
    let gp = Gp::fit(&x, &task, &y, 2, &config, None, 1).unwrap();
    let rho = correlation(gp.coregionalisation(), 2, 0, 1);
    assert!(rho > 0.9, "correlated tasks: rho = {rho}");
    let (x, task, y) = two_task_data(|u| -(6.0 * u).sin());
    let gp = Gp::fit(&x, &task, &y, 2, &config, None, 1).unwrap();
    let rho = correlation(gp.coregionalisation(), 2, 0, 1);
    assert!(rho < -0.9, "anti-correlated tasks: rho = {rho}");
    let (x, task, y) = two_task_data(|u| (17.0 * u + 1.0).cos());
    let gp = Gp::fit(&x, &task, &y, 2, &config, None, 1).unwrap();
    let rho = correlation(gp.coregionalisation(), 2, 0, 1);
    assert!(rho.abs() < 0.5, "unrelated tasks: rho = {rho}");
}

#[test]
fn correlation_lets_one_task_predict_the_other() {
    // Task 1 has only three points, spread over the domain; its correlation with task 0 carries
    // task 0's shape over to the rest of it.
    let truth = |u: f64| 3.0 * (6.0 * u).sin() + 2.0;
    let (mut x, mut task, mut y) = two_task_data(truth);
    x.truncate(12);
    task.truncate(12);
    y.truncate(12);
    for u in [0.15, 0.5, 0.85] {
        x.push(vec![u]);
        task.push(1);
        y.push(truth(u));
    }
    let gp = Gp::fit(&x, &task, &y, 2, &GpConfig::default(), None, 1).unwrap();
    let err: f64 = (0..50)
        .map(|i| {
            let u = i as f64 / 49.0;
            (gp.predict(&[u], 1).0 - truth(u)).abs()
        })
        .fold(0.0, f64::max);
    assert!(
        err < 0.6,
        "max error on the sparse task {err} (its range is 6)"
    );
    // A GP of task 1 alone, from the same three points, cannot know the shape.
    let alone = Gp::fit(
        &x[12..],
        &task[12..],
        &y[12..],
        2,
        &GpConfig::default(),
        None,
        1,
    )
    .unwrap();
    let err_alone: f64 = (0..50)
        .map(|i| {
            let u = i as f64 / 49.0;
            (alone.predict(&[u], 1).0 - truth(u)).abs()
        })
        .fold(0.0, f64::max);
    assert!(
        err_alone > 2.0 * err,
        "alone {err_alone} vs with task 0 {err}"
    );
}

#[test]
fn fitting_is_deterministic_and_rejects_malformed_data() {
    let (x, task, y) = two_task_data(|u| u * u);
    let a = Gp::fit(&x, &task, &y, 2, &GpConfig::default(), None, 5).unwrap();
    let b = Gp::fit(&x, &task, &y, 2, &GpConfig::default(), None, 5).unwrap();
    assert_eq!(a.hyper(), b.hyper());
    assert_eq!(a.predict(&[0.3], 1), b.predict(&[0.3], 1));
    assert_eq!(
        Gp::fit(&[], &[], &[], 2, &GpConfig::default(), None, 0).unwrap_err(),
        GpError::Empty
    );
    let err = Gp::fit(&x, &task, &y, 1, &GpConfig::default(), None, 0).unwrap_err();
    assert!(matches!(err, GpError::Malformed { index: 12, .. }), "{err}");
    let mut bad = y.clone();
    bad[3] = f64::NAN;
    let err = Gp::fit(&x, &task, &bad, 2, &GpConfig::default(), None, 0).unwrap_err();
    assert!(matches!(err, GpError::Malformed { index: 3, .. }), "{err}");
}

#[test]
fn duplicate_inputs_without_noise_factorise_with_jitter() {
    let x = vec![vec![0.5]; 4];
    let hyper = Hyper {
        log_noise: f64::NEG_INFINITY,
        ..Hyper::initial(1, 1, 1)
    };
    let gp = Gp::with_hyper(&x, &[0; 4], &[1.0, 1.0, 1.0, 1.0], hyper).unwrap();
    assert!(gp.jitter() > 0.0);
    assert!((gp.predict(&[0.5], 0).0 - 1.0).abs() < 1e-6);
}
