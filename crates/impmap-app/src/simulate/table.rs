//! The run summary as a plain-text table for the terminal (`impmap paper`, `impmap simulate`).

pub use crate::render::text::{render, sci, sig6, tidy_numbers};
use crate::simulate::summary::Summary;

/// The terminal summary of a run: one row per joint model (max error norm, x, y against CIC,
/// min singularity measure, failure), then the CIC peak displacement and the wall times.
#[must_use]
pub fn summary_table(s: &Summary, total_seconds: f64, order: &[impmap::mapping::Method]) -> String {
    let mut rows = vec![vec![
        "model".to_string(),
        "max ‖e‖ [m]".into(),
        "max |ex| [m]".into(),
        "max |ey| [m]".into(),
        "min |sin θ2|".into(),
        "failure".into(),
    ]];
    for method in order {
        let Some(m) = s.models.get(method.label()) else {
            continue;
        };
        rows.push(vec![
            method.label().to_string(),
            sci(m.max_error_norm),
            sci(m.max_error_x),
            sci(m.max_error_y),
            format!("{:.4}", m.min_singularity_measure),
            m.failure
                .as_ref()
                .map_or_else(|| "—".to_string(), |f| format!("stopped at t = {:.4} s", f.time)),
        ]);
    }
    let mut out = format!(
        "scenario `{}`: {} steps of {} with h = {} s\n\n",
        s.scenario, s.steps, s.solver, s.step
    );
    out.push_str(&render(&rows, 1));
    out.push_str(&format!(
        "CIC peak displacement max ‖X − X0‖ = {} m{}\n",
        sci(s.cic.peak_displacement),
        s.cic.failure.as_ref().map_or_else(String::new, |f| format!(
            " (CIC failed at t = {:.4} s: {})",
            f.time, f.reason
        ))
    ));
    if let Some(t) = s.cic.left_workspace_at {
        out.push_str(&format!(
            "the CIC reference left the robot's reachable workspace at t = {t:.4} s: no joint model can follow it from then on\n"
        ));
    }
    out.push_str(&format!(
        "wall time: integration {:.3} s, total {:.3} s\n",
        s.timing.integration_seconds, total_seconds
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_numbers_in_messages_are_shortened() {
        let tiny = format!("h = {} s is too small", 1e-300);
        assert!(tiny.len() > 300);
        assert_eq!(tidy_numbers(&tiny), "h = 1e-300 s is too small");
        let huge = format!("end_time = {}; at most 1e9 steps (line 12)", 1e300);
        assert_eq!(
            tidy_numbers(&huge),
            "end_time = 1e300; at most 1e9 steps (line 12)"
        );
        let plain = "0.0001 s is not a whole multiple of h = 3e-5 s; try 0.00009 – `gains.mass`";
        assert_eq!(tidy_numbers(plain), plain);
    }

    #[test]
    fn sig6_keeps_six_significant_digits_at_any_magnitude() {
        assert_eq!(sig6(2.5), "2.50000");
        assert_eq!(sig6(1e-7), "1.00000e-7");
        assert_eq!(sig6(0.00123456789), "0.00123457");
        assert_eq!(sig6(-123456.0), "-123456");
        assert_eq!(sig6(3e9), "3.00000e9");
        assert_eq!(sig6(0.0), "0");
    }

    #[test]
    fn columns_align_by_characters() {
        let t = render(
            &[vec!["a".into(), "‖e‖".into()], vec!["long".into(), "1".into()]],
            1,
        );
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines[0], "a     ‖e‖");
        assert_eq!(lines[2], "long    1");
        assert_eq!(lines[1].chars().count(), 9);
    }
}
