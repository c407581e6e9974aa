use nalgebra::Vector3;
use neuromotor_robot::*;

use crate::common::*;

#[test]
fn every_built_in_model_round_trips_through_urdf() {
    let mut r = rng(30);
    for m in all_models() {
        let text = to_urdf(&m.chain);
        let back = parse_urdf(&text, m.name, &UrdfOptions::default())
            .unwrap_or_else(|e| panic!("{}: {e}\n{text}", m.name));
        assert_eq!(back.dof(), m.chain.dof());
        for (a, b) in m.chain.joints().iter().zip(back.joints()) {
            assert_eq!(a.name, b.name);
            assert_eq!(a.kind, b.kind);
            assert_eq!(a.flexibility, b.flexibility, "{}", a.name);
            assert_eq!(a.gear_ratio, b.gear_ratio);
            assert_eq!(a.rotor_inertia, b.rotor_inertia);
            assert_eq!(a.friction, b.friction);
        }
        let mut wa = Workspace::new(&m.chain);
        let mut wb = Workspace::new(&back);
        let n = m.chain.dof();
        for _ in 0..10 {
            let (q, qd, qdd) = random_state(&m.chain, &mut r);
            let (mut ta, mut tb) = (vec![0.0; n], vec![0.0; n]);
            rnea(&m.chain, &mut wa, &q, &qd, &qdd, &m.gravity, &mut ta).unwrap();
            rnea(&back, &mut wb, &q, &qd, &qdd, &m.gravity, &mut tb).unwrap();
            assert!(max_abs_diff(&ta, &tb) < 1e-10, "{}: {ta:?} vs {tb:?}", m.name);
            let pa = tool_position(&m.chain, &mut wa, &q).unwrap();
            let pb = tool_position(&back, &mut wb, &q).unwrap();
            assert!((pa - pb).norm() < 1e-12);
        }
    }
}

const GOOD: &str = r#"<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <link name="a">
    <inertial><origin xyz="0.1 0 0"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <link name="b">
    <inertial><origin xyz="0.1 0 0"/><mass value="MASS_B"/><inertia ixx="IXX_B" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <link name="camera">
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
  <joint name="j2" type="JTYPE">
    <origin xyz="0.2 0 0"/>
    <parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    LIMIT
  </joint>
  <joint name="cam_mount" type="fixed">
    <origin xyz="0.2 0 0"/>
    <parent link="b"/><child link="camera"/>
  </joint>
</robot>
"#;

fn variant(mass: &str, ixx: &str, jtype: &str, limit: &str) -> String {
    GOOD.replace("MASS_B", mass)
        .replace("IXX_B", ixx)
        .replace("JTYPE", jtype)
        .replace("LIMIT", limit)
}

const LIMIT: &str = r#"<limit lower="-2" upper="2" effort="5" velocity="3"/>"#;

fn parse(text: &str) -> Result<Chain> {
    parse_urdf(text, "arm.urdf", &UrdfOptions::default())
}

#[test]
fn fixed_joints_are_merged_into_their_parent_and_become_the_tool() {
    let c = parse(&variant("1.0", "0.01", "revolute", LIMIT)).unwrap();
    assert_eq!(c.dof(), 2);
    // The camera (0.5 kg at 0.2 m) is merged into link b: mass 1.5, com (1·0.1 + 0.5·0.2)/1.5.
    let b = &c.links()[1];
    assert!((b.mass - 1.5).abs() < 1e-12);
    assert!((b.com.x - 0.2 / 1.5).abs() < 1e-12);
    assert!((c.tool().translation.vector - Vector3::new(0.2, 0.0, 0.0)).norm() < 1e-12);
}

fn err_text(text: &str) -> String {
    parse(text).unwrap_err().to_string()
}

#[test]
fn unparsable_xml_is_reported_with_the_file() {
    let e = err_text("<robot name='x'><link name='a'></robot>");
    assert!(e.starts_with("arm.urdf:") && e.contains("not a valid URDF"), "{e}");
}

#[test]
fn unknown_joint_type_names_the_joint_and_line() {
    let e = err_text(&variant("1.0", "0.01", "hinge", LIMIT));
    assert!(
        e.contains("arm.urdf:17") && e.contains("'j2'") && e.contains("unknown joint type 'hinge'"),
        "{e}"
    );
    let e = err_text(&variant("1.0", "0.01", "floating", LIMIT));
    assert!(e.contains("'j2'") && e.contains("not supported"), "{e}");
}

#[test]
fn missing_limits_on_a_revolute_joint_are_an_error() {
    let e = err_text(&variant("1.0", "0.01", "revolute", ""));
    assert!(e.contains("'j2'") && e.contains("needs a <limit"), "{e}");
    // A continuous joint needs none.
    assert!(parse(&variant("1.0", "0.01", "continuous", "")).is_ok());
}

#[test]
fn non_positive_mass_names_the_link() {
    let e = err_text(&variant("-1.0", "0.01", "revolute", LIMIT));
    assert!(e.contains("link 'b'") && e.contains("mass"), "{e}");
    let e = err_text(
        &variant("0", "0.01", "revolute", LIMIT)
            .replace(r#"<mass value="0.5"/>"#, r#"<mass value="0"/>"#),
    );
    assert!(e.contains("link 'b'") && e.contains("positive mass"), "{e}");
}

#[test]
fn inertia_not_positive_definite_names_the_link() {
    let e = err_text(&variant("1.0", "-0.01", "revolute", LIMIT));
    assert!(e.contains("link 'b'") && e.contains("not positive definite"), "{e}");
}

#[test]
fn inertia_breaking_the_triangle_inequality_names_the_link() {
    let e = err_text(&variant("1.0", "0.5", "revolute", LIMIT));
    assert!(e.contains("link 'b'") && e.contains("triangle inequality"), "{e}");
}

#[test]
fn a_branching_tree_loads_whole_and_a_tip_locks_the_other_branch() {
    let text = variant("1.0", "0.01", "revolute", LIMIT).replace(
        "</robot>",
        r#"<link name="c"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j3" type="revolute"><parent link="a"/><child link="c"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#,
    );
    // The whole tree, depth-first: j2 and j3 both hang from a's body.
    let (c, notes) = parse_urdf_with_notes(&text, "arm.urdf", &UrdfOptions::default()).unwrap();
    assert_eq!(c.joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), ["j1", "j2", "j3"]);
    assert_eq!(c.parents(), [None, Some(0), Some(0)]);
    assert!(!c.is_serial() && notes.is_empty());
    // A tip keeps the joints on the way to it and locks the other branch, saying so; its mass
    // stays in the model.
    let tip = UrdfOptions { tip: Some("c".into()), ..UrdfOptions::default() };
    let (t, notes) = parse_urdf_with_notes(&text, "arm.urdf", &tip).unwrap();
    assert_eq!(t.joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), ["j1", "j3"]);
    assert!(t.is_serial());
    let total = |c: &Chain| c.links().iter().map(|l| l.mass).sum::<f64>();
    assert!((total(&t) - total(&c)).abs() < 1e-12, "no mass dropped");
    let [UrdfNote::Locked { joint, value, into, mass }] = notes.as_slice() else {
        panic!("{notes:?}")
    };
    assert_eq!((joint.as_str(), *value, into.as_deref()), ("j2", 0.0, Some("a")));
    assert!((mass - c.links()[1].mass).abs() < 1e-12, "{mass}: all of what j2 carried");
    // A lock does the same by name; locking a fixed or unknown joint is an error.
    let lock = UrdfOptions { lock: vec![("j2".into(), 0.3)], ..UrdfOptions::default() };
    let l = parse_urdf(&text, "arm.urdf", &lock).unwrap();
    assert_eq!(l.joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), ["j1", "j3"]);
    let bad = UrdfOptions { lock: vec![("zz".into(), 0.0)], ..UrdfOptions::default() };
    assert!(parse_urdf(&text, "arm.urdf", &bad).unwrap_err().to_string().contains("no such joint"));
    let nope = UrdfOptions { tip: Some("nope".into()), ..UrdfOptions::default() };
    let e = parse_urdf(&text, "arm.urdf", &nope).unwrap_err().to_string();
    assert!(e.contains("'nope' does not exist"), "{e}");
}

#[test]
fn names_used_twice_are_refused_as_urdfdom_refuses_them() {
    let good = variant("1.0", "0.01", "revolute", LIMIT);
    // Two joints named j2: urdf-rs would keep one and the other body would silently vanish.
    let two_joints = good.replace(r#"<joint name="cam_mount""#, r#"<joint name="j2""#);
    let e = err_text(&two_joints);
    assert!(e.contains("joint 'j2'") && e.contains("is not unique") && e.contains("line"), "{e}");
    let two_links = good.replace(r#"<link name="camera">"#, r#"<link name="a">"#);
    let e = err_text(&two_links);
    assert!(e.contains("link 'a'") && e.contains("is not unique"), "{e}");
    let two_materials = good.replace(
        "<link name=\"base\"/>",
        "<material name=\"grey\"/><material name=\"grey\"/><link name=\"base\"/>",
    );
    let e = err_text(&two_materials);
    assert!(e.contains("material 'grey'") && e.contains("is not unique"), "{e}");
}

#[test]
fn a_mimic_of_a_missing_joint_and_a_lock_outside_the_limits_are_errors() {
    let good = variant("1.0", "0.01", "revolute", LIMIT);
    let mimic = good.replace(LIMIT, &format!("{LIMIT}<mimic joint=\"j9\" multiplier=\"1\"/>"));
    let e = err_text(&mimic);
    assert!(
        e.contains("joint 'j2'") && e.contains("mimics joint 'j9', which does not exist"),
        "{e}"
    );
    // j2's limits are [−2, 2]: a lock at 2 loads, at 2.5 names the joint and its limits.
    let at = |v: f64| UrdfOptions { lock: vec![("j2".into(), v)], ..UrdfOptions::default() };
    assert!(parse_urdf(&good, "arm.urdf", &at(2.0)).is_ok());
    let e = parse_urdf(&good, "arm.urdf", &at(2.5)).unwrap_err().to_string();
    assert!(e.contains("joint 'j2'") && e.contains("outside the joint's limits [-2, 2]"), "{e}");
    // A continuous joint has no limits to leave.
    let cont = variant("1.0", "0.01", "continuous", "");
    assert!(parse_urdf(&cont, "arm.urdf", &at(7.0)).is_ok());
}

/// The test arm with link b's principal moments (about x, y, z) set.
fn with_moments(m: [&str; 3]) -> String {
    variant("1.0", m[0], "revolute", LIMIT).replace(
        r#"iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <link name="camera">"#,
        &format!(
            r#"iyy="{}" iyz="0" izz="{}"/></inertial>
  </link>
  <link name="camera">"#,
            m[1], m[2]
        ),
    )
}

/// τ₂ at rest with q̈ = (0, 1): both axes are z, so it is link b's (and the camera's) inertia
/// about joint 2's axis — where a change of izz shows one for one.
fn tau2(c: &Chain) -> f64 {
    let mut ws = Workspace::new(c);
    let mut tau = [0.0; 2];
    rnea(c, &mut ws, &[0.0, 0.0], &[0.0, 0.0], &[0.0, 1.0], &Vector3::zeros(), &mut tau).unwrap();
    tau[1]
}

#[test]
fn an_inertia_no_body_has_is_refused_kept_or_balanced_as_asked() {
    let opt = |inertia| UrdfOptions { inertia, ..UrdfOptions::default() };
    let good = parse(&with_moments(["0.01", "0.02", "0.02"])).unwrap();
    // Not positive definite (izz < 0).
    let bad = with_moments(["0.01", "0.02", "-0.05"]);
    let e = err_text(&bad);
    assert!(
        e.contains("link 'b'")
            && e.contains("not positive definite")
            && e.contains("--inertia as-is")
            && e.contains("--inertia balance"),
        "{e}"
    );
    // As is, as Pinocchio computes: the torque carries the file's izz one for one.
    let (c, notes) = parse_urdf_with_notes(&bad, "arm.urdf", &opt(InertiaPolicy::AsIs)).unwrap();
    assert!(c.inertia_as_is() && !good.inertia_as_is());
    assert!(
        (tau2(&c) - tau2(&good) - (-0.05 - 0.02)).abs() < 1e-12,
        "{} vs {}",
        tau2(&c),
        tau2(&good)
    );
    assert!(
        matches!(&notes[..], [UrdfNote::Inertia { link, balanced: None, .. }, ..] if link == "b"),
        "{notes:?}"
    );
    // It survives a round trip through the chain's serialised form.
    let back: Chain = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
    assert!(back.inertia_as_is() && (tau2(&back) - tau2(&c)).abs() < 1e-15);
    // Balanced, as MuJoCo's balanceinertia: moments 0.01, 0.01, 0.05 break the triangle
    // inequality; each becomes their mean, and the note says by how much.
    let tri = with_moments(["0.01", "0.01", "0.05"]);
    assert!(err_text(&tri).contains("triangle inequality"));
    let (c, notes) = parse_urdf_with_notes(&tri, "arm.urdf", &opt(InertiaPolicy::Balance)).unwrap();
    let mean = 0.07 / 3.0;
    assert!((tau2(&c) - tau2(&good) - (mean - 0.02)).abs() < 1e-12);
    let [UrdfNote::Inertia { link, balanced: Some(b), .. }, ..] = &notes[..] else {
        panic!("{notes:?}")
    };
    assert!(link == "b" && (b - mean).abs() < 1e-15);
    let shown = notes[0].to_string();
    assert!(shown.contains("balanced") && shown.contains("2.333e-2 each"), "{shown}");
    // A mean that is not positive cannot be balanced into a body.
    let e = parse_urdf(
        &with_moments(["-0.2", "0.01", "0.01"]),
        "arm.urdf",
        &opt(InertiaPolicy::Balance),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("link 'b'") && e.contains("mean is not positive"), "{e}");
}

#[test]
fn unreadable_file_names_the_path() {
    let e = load_urdf("/nonexistent/arm.urdf").unwrap_err().to_string();
    assert!(e.contains("/nonexistent/arm.urdf"), "{e}");
}

#[test]
fn bad_drive_extension_is_reported() {
    let text = variant("1.0", "0.01", "revolute", LIMIT)
        .replace("</robot>", r#"<neuromotor joint="j2" stiffness="abc"/></robot>"#);
    let e = err_text(&text);
    assert!(e.contains("'j2'") && e.contains("not a number"), "{e}");
    let text = variant("1.0", "0.01", "revolute", LIMIT)
        .replace("</robot>", r#"<neuromotor joint="j2" stiffness="10"/></robot>"#);
    assert!(err_text(&text).contains("needs both motor_inertia and stiffness"));
}

/// A chain loaded from an exported URDF exports again (what `learn` and `ros2 sim --plant
/// mujoco` hand MuJoCo for a user's file): the last export's tool link is one of its frames,
/// and the new tool link takes a name not yet used — MuJoCo refuses a repeated URDF name.
#[test]
fn a_re_exported_urdf_keeps_its_names_unique() {
    for m in all_models() {
        let once = parse_urdf(&to_urdf(&m.chain), m.name, &UrdfOptions::default()).unwrap();
        let text = to_urdf(&once);
        let twice = parse_urdf(&text, m.name, &UrdfOptions::default())
            .unwrap_or_else(|e| panic!("{}: {e}\n{text}", m.name));
        assert_eq!(twice.dof(), m.chain.dof());
        let links = text.matches("<link name=\"").count();
        let unique_links: std::collections::HashSet<&str> =
            text.split("<link name=\"").skip(1).filter_map(|s| s.split('"').next()).collect();
        assert_eq!(links, unique_links.len(), "{}: a link name twice", m.name);
    }
}
