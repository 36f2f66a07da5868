//! `impmap replay LOG.csv --config <URDF experiment>`: a six-axis log written here — the
//! sensor's reading of the Panda's 1 kg tool and bias at rest, then with a push along −y —
//! goes through the Panda experiment's controller: at rest the tool's weight and the bias are
//! compensated and the command does not move; LDMM's command stays on its twin; the push moves
//! the hand along −y; `commands.csv` has the seven joints and the pose; extra and reordered
//! columns are ignored, `--columns` maps renamed ones, to the same bytes; a missing column is
//! refused on line 1; `--method cic` replays through the controller's CIC mode.

use crate::common;
use common::*;
use impmap::control::wrench::SensorMount;
use impmap::robot::{chain_from_urdf_file, so3, Chain, ChainSelection, GRAVITY};
use impmap::Vector;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const Q0: [f64; 7] = [0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8];

/// The shipped Panda experiment in `dir`, its URDF path made absolute.
fn config(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("scenarios/panda-experiment.toml")).unwrap();
    assert!(
        text.contains("joints = [0.1, -0.4, 0.2, -2.0, 0.1, 1.7, 0.8]"),
        "θ₀ changed"
    );
    let text = text.replace("\"../robots/", &format!("\"{}/", repo().join("robots").display()));
    let p = dir.join("panda.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The rows `[t, fx, fy, fz, mx, my, mz]` of the log: the sensor (mount, 1 kg tool and bias of
/// the shipped file, no noise) on the hand at θ₀, at rest for 0.5 s, then pushed with 20 N
/// along −y (base axes, at the tip) until 2 s.
fn rows() -> Vec<[f64; 7]> {
    let sel = ChainSelection {
        base: None,
        tip: "panda_hand_tcp".into(),
        lock: vec![
            ("panda_finger_joint1".into(), 0.0),
            ("panda_finger_joint2".into(), 0.0),
        ],
    };
    let spec = chain_from_urdf_file(&repo().join("robots/panda/panda.urdf"), &sel).unwrap();
    let chain = Chain::<7>::new(&spec).unwrap();
    let tip = chain.pose(&Vector::<7>::from_column_slice(&Q0));
    let mount = SensorMount {
        rotation: so3::from_rpy(0.0, 0.0, (-45.0_f64).to_radians()),
        offset: Vector::<3>::new(0.0, 0.0, -0.05),
    };
    let com = Vector::<3>::new(0.0, 0.01, 0.08);
    let com_base = tip.rotation * (mount.offset + mount.rotation * com);
    let weight = GRAVITY * 1.0;
    let m = com_base.cross(&weight);
    let tool = Vector::<6>::new(weight[0], weight[1], weight[2], m[0], m[1], m[2]);
    let bias = Vector::<6>::new(0.8, -1.1, 2.4, 0.03, 0.02, -0.04);
    (0..=2000)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let push = if t >= 0.5 {
                Vector::<6>::new(0.0, -20.0, 0.0, 0.0, 0.0, 0.0)
            } else {
                Vector::zeros()
            };
            let r = mount.from_tip_in_base(&(tool + push), &tip.rotation) + bias;
            [t, r[0], r[1], r[2], r[3], r[4], r[5]]
        })
        .collect()
}

fn replay(dir: &Path, name: &str, log: &str, extra: &[&str]) -> std::process::Output {
    let cfg = config(dir);
    let file = dir.join(format!("{name}.csv"));
    std::fs::write(&file, log).unwrap();
    let out = dir.join(name);
    let mut args = vec![
        "replay",
        file.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    impmap(dir, &args)
}

fn log_text(header: &str, order: &[usize], extra: Option<&str>) -> String {
    let mut s = format!("{header}\n");
    for r in rows() {
        let cells: Vec<String> = order
            .iter()
            .map(|&i| {
                if i == usize::MAX {
                    extra.unwrap_or("0").to_string()
                } else {
                    format!("{:?}", r[i])
                }
            })
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

fn commands(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name).join("commands.csv")).unwrap()
}

#[test]
fn a_six_axis_log_replays_through_the_panda_controller() {
    let dir = tempfile::tempdir().unwrap();
    let plain = log_text("t,Fx,Fy,Fz,Mx,My,Mz", &[0, 1, 2, 3, 4, 5, 6], None);
    let o = replay(dir.path(), "plain", &plain, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = commands(dir.path(), "plain");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for c in [
        "q7_cmd", "qd7_cmd", "qdd7_cmd", "x_cmd", "rz_cmd", "ey_cmd", "q7", "Mz_raw", "Fy", "status", "flags",
    ] {
        assert!(header.contains(&c), "{c} missing from {header:?}");
    }
    assert!(!header.contains(&"q8_cmd"), "seven joints only");
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap_or(f64::NAN)).collect())
        .collect();
    // 2 s at 1 kHz: 2000 cycles, one row each.
    assert_eq!(rows.len(), 2000);
    let y0 = rows[0][col("y_cmd")];
    for r in &rows {
        let t = r[col("t")];
        if t <= 0.5 {
            // At rest, the tool's weight and the bias are removed: the command stays at θ₀.
            for (i, q) in Q0.iter().enumerate() {
                let d = (r[col(&format!("q{}_cmd", i + 1))] - q).abs();
                assert!(d <= 1e-9, "t = {t}: q{} moved by {d:e}", i + 1);
            }
        }
        // LDMM's command is its twin's.
        for e in ["ex_cmd", "ey_cmd", "ez_cmd", "erx_cmd", "ery_cmd", "erz_cmd"] {
            assert!(r[col(e)].abs() <= 1e-9, "t = {t}: {e} = {:e}", r[col(e)]);
        }
        assert_eq!(r[col("held")], 0.0, "t = {t}");
    }
    let y_end = rows.last().unwrap()[col("y_cmd")];
    assert!(
        y0 - y_end > 0.02,
        "the push moves the hand along −y: {y0} → {y_end}"
    );
    let s = summary(&dir.path().join("plain"));
    assert_eq!(s["plant"]["kind"], "ideal");
    assert_eq!(s["cycles"], 2000);
    assert!(s["models"]["LDMM"]["max_error_norm"].as_f64().unwrap() <= 1e-9);
    assert_eq!(s["models"]["LDMM"]["max_tracking_error"].as_f64().unwrap(), 0.0);

    // Extra and reordered columns are ignored: the same commands.
    let shuffled = log_text(
        "Mz,temperature,Fy,t,My,Fx,Mx,Fz",
        &[6, usize::MAX, 2, 0, 5, 1, 4, 3],
        Some("21.5"),
    );
    let o = replay(dir.path(), "shuffled", &shuffled, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(commands(dir.path(), "shuffled"), csv);
    // Renamed columns mapped by --columns (any case): the same commands.
    let renamed = log_text("time,a,b,c,d,e,f", &[0, 1, 2, 3, 4, 5, 6], None);
    let o = replay(
        dir.path(),
        "renamed",
        &renamed,
        &["--columns", "TIME,a,b,c,d,e,f"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(commands(dir.path(), "renamed"), csv);
    // The file's own plant on request: the arm lags its command.
    let o = replay(
        dir.path(),
        "dynamic",
        &plain,
        &["--plant", "scenario", "--method", "smm"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&dir.path().join("dynamic"));
    assert_eq!(s["plant"]["kind"], "dynamic");
    assert_eq!(s["method"], "SMM");
    let lag = s["models"]["SMM"]["max_tracking_error"].as_f64().unwrap();
    assert!(lag > 0.0 && lag < 2e-3, "{lag}");
    // SMM leaves its twin under the push.
    assert!(s["models"]["SMM"]["max_error_norm"].as_f64().unwrap() > 1e-5);
}

#[test]
fn a_log_without_a_moment_column_is_refused_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let o = replay(
        dir.path(),
        "nomz",
        "t,Fx,Fy,Fz,Mx,My\n0,0,0,0,0,0\n1,1,1,1,1,1\n",
        &[],
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("nomz.csv:1:") && e.contains("has no column `Mz`"),
        "{e}"
    );
    assert!(!dir.path().join("nomz").exists());
    let o = replay(
        dir.path(),
        "three",
        "t,Fx,Fy\n0,0,0\n1,1,1\n",
        &["--columns", "t,Fx,Fz"],
    );
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("expected seven column names"),
        "{}",
        stderr(&o)
    );
    // CIC alone is a mode like the others: its columns carry no suffix.
    let o = replay(
        dir.path(),
        "cic",
        "t,Fx,Fy,Fz,Mx,My,Mz\n0,0,0,0,0,0,0\n1,1,1,1,1,1,1\n",
        &["--method", "cic"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.path().join("cic/commands.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("t,Fx_raw,") && header.ends_with(",q7,status,held,flags"),
        "{header}"
    );
    assert_eq!(summary(&dir.path().join("cic"))["method"], "CIC");
}
