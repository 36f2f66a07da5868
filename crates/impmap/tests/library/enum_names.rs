//! The names of the core's enums in files are their serde names: `name()` (what summaries,
//! messages and column names print) and serde (what scenario and experiment files are read
//! with) agree for every variant, and a name that is none of them is refused.

use impmap::integrate::Solver;
use impmap::mapping::Method;
use impmap::plant::{PlantKind, PositionLaw};
use serde::de::DeserializeOwned;
use serde::Serialize;

fn agrees<T: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug + Copy>(
    all: &[T],
    name: impl Fn(T) -> &'static str,
) {
    for &v in all {
        let written = serde_json::to_value(v).unwrap();
        assert_eq!(written, serde_json::Value::String(name(v).into()), "{v:?}");
        let read: T = serde_json::from_value(serde_json::Value::String(name(v).into())).unwrap();
        assert_eq!(read, v);
    }
    let mut names: Vec<&str> = all.iter().map(|&v| name(v)).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), all.len(), "two variants share a name");
    let refused = serde_json::from_value::<T>(serde_json::Value::String("no-such-name".into()));
    let message = refused.unwrap_err().to_string();
    assert!(message.contains("unknown variant `no-such-name`"), "{message}");
    for n in names {
        assert!(message.contains(&format!("`{n}`")), "{message} lacks {n}");
    }
}

#[test]
fn solver_names_are_serde_names() {
    agrees(&Solver::ALL, Solver::name);
    let labels: Vec<&str> = Solver::ALL.iter().map(|s| s.label()).collect();
    assert_eq!(
        labels,
        ["Euler", "Heun", "Bogacki–Shampine", "RK4", "Dormand–Prince"]
    );
}

#[test]
fn method_names_are_serde_names() {
    agrees(&Method::ALL, Method::name);
}

#[test]
fn plant_kind_names_are_serde_names() {
    agrees(&PlantKind::ALL, PlantKind::name);
    assert_eq!(PlantKind::ALL[0], PlantKind::default());
}

#[test]
fn position_law_names_are_serde_names() {
    agrees(&PositionLaw::ALL, PositionLaw::name);
    assert_eq!(PositionLaw::ALL[0], PositionLaw::default());
}
