//! docs/nodes.md is the output of `mocaman nodes` (generated from the manifests): keep it fresh.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[test]
fn nodes_reference_is_fresh() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/nodes.md");
    let on_disk = std::fs::read_to_string(path).unwrap_or_default();
    let fresh = mocaman_behaviours::reference() + "\n";
    assert!(
        on_disk == fresh,
        "docs/nodes.md is stale: regenerate it with `cargo run --quiet -- nodes > docs/nodes.md`"
    );
}

#[test]
fn every_manifest_is_complete_and_consistent() {
    use mocaman_tree::manifest::{Default, ParamType};
    let mut names = std::collections::BTreeSet::new();
    for m in mocaman_behaviours::MANIFESTS {
        assert!(names.insert(m.name), "two leaves are called {}", m.name);
        assert!(!m.summary.is_empty(), "{}", m.name);
        assert!(
            m.outcomes.success || m.outcomes.failure || m.outcomes.running,
            "{}",
            m.name
        );
        assert_eq!(
            m.outcomes.failure,
            !m.failure_reasons.is_empty(),
            "{}: failure outcome and reasons disagree",
            m.name
        );
        for r in m.resources {
            assert!(
                mocaman_behaviours::resource::ALL.contains(r),
                "{}: unknown resource {r}",
                m.name
            );
        }
        for p in m.params {
            assert!(!p.doc.is_empty(), "{}.{}", m.name, p.name);
            // The unit is in the name (SI suffixes) for every physical quantity.
            if let ParamType::Float { unit, min, max } = p.ty {
                let suffix = match unit {
                    "s" => "_s",
                    "m" => "_m",
                    "m/s" => "_m_per_s",
                    "m/s^2" => "_m_per_s2",
                    "rad/s" => "_rad_per_s",
                    "N/m" => "_n_per_m",
                    other => panic!("{}.{}: unit {other} has no naming rule", m.name, p.name),
                };
                assert!(
                    p.name.ends_with(suffix),
                    "{}.{} should end with {suffix}",
                    m.name,
                    p.name
                );
                assert!(min <= max);
                if let Default::Float(d) = p.default {
                    assert!(
                        (min..=max).contains(&d),
                        "{}.{} default out of range",
                        m.name,
                        p.name
                    );
                }
            }
            if let (ParamType::Enum(names), Default::Enum(d)) = (p.ty, p.default) {
                assert!(names.contains(&d), "{}.{}", m.name, p.name);
            }
        }
        // Every leaf is constructible from its defaults (with ports bound when required).
        let mut fields: Vec<String> = Vec::new();
        for p in m.params {
            if p.default == Default::Required {
                fields.push(match p.ty {
                    ParamType::Enum(n) => format!("{}: {}", p.name, n[0]),
                    ParamType::Bool => format!("{}: true", p.name),
                    ParamType::Statuses => format!("{}: [Success]", p.name),
                    ParamType::Float { min, .. } => format!("{}: {min:?}", p.name),
                    ParamType::Int { min, .. } => format!("{}: {min}", p.name),
                    ParamType::Vec3 { min, .. } => {
                        format!("{}: ({min:?}, {min:?}, {min:?})", p.name)
                    }
                });
            }
        }
        for p in m.ports {
            if p.required {
                let dir = if p.dir == mocaman_tree::Direction::In {
                    "in"
                } else {
                    "out"
                };
                fields.push(format!("{}: \"{dir}_{}\"", p.name, p.ty.name()));
            }
        }
        let src = format!(
            "Tree(blackboard: {{\"in_Pose\": Pose(external: \"human_wrist\"), \"out_Pose\": Pose, \"in_Bool\": Bool(init: true), \"out_Bool\": Bool}}, root: {}({}))",
            m.name,
            fields.join(", ")
        );
        let spec = mocaman_tree::load_str(
            "t.ron",
            &src,
            std::path::Path::new("."),
            &mocaman_behaviours::Registry,
        )
        .map_err(|d| format!("{}: {}", m.name, d[0]))
        .unwrap();
        mocaman_behaviours::build(&spec)
            .map_err(|e| e.join("\n"))
            .unwrap();
    }
}
