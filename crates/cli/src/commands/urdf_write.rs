//! `fit --write-urdf B.urdf`: the identified standard parameters written into a copy of the
//! URDF — each moving link's `<inertial>` (mass, centre of mass, inertia about it in the link's
//! axes), each joint's `<dynamics damping friction>` and its armature as the `<neuromotor
//! rotor_inertia>` drive element — with every other byte of the file kept (visuals, meshes,
//! limits, comments). The bodies lumped into a moving link through fixed joints lose their
//! own `<inertial>`, so that loading the copy lumps to the identified values again.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;

use anyhow::{bail, Context as _};
use nalgebra::{Matrix3, Vector3};
use neuromotor_robot::Chain;

/// One link's or joint's parameters before and after.
pub(crate) struct Change {
    pub(crate) name: String,
    pub(crate) old: Vec<f64>,
    pub(crate) new: Vec<f64>,
}

fn num(v: f64) -> String {
    format!("{v:?}")
}

/// The identified values by name (`link.m`, `link.mx` …, `link.Izz`, `joint.viscous` …).
fn by_name<'a>(names: &'a [String], values: &'a [f64]) -> HashMap<&'a str, f64> {
    names.iter().map(String::as_str).zip(values.iter().copied()).collect()
}

/// The copy of `text` (the URDF `file`) with the identified parameters, and the per-link and
/// per-joint table of old against new values.
///
/// # Errors
/// The text is not XML; a link's identified mass is not positive or its inertia about the
/// centre of mass not positive definite (a physically invalid link cannot be written: fit
/// with `--tying consistent`); a moving link or joint of the chain is missing from the file.
pub(crate) fn write_back(
    text: &str,
    file: &str,
    chain: &Chain,
    names: &[String],
    values: &[f64],
) -> anyhow::Result<(String, Vec<Change>)> {
    let doc = roxmltree::Document::parse(text).with_context(|| format!("{file}: not XML"))?;
    let root = doc.root_element();
    let find = |tag: &str, name: &str| {
        root.children().find(|n| n.has_tag_name(tag) && n.attribute("name") == Some(name))
    };
    let p = by_name(names, values);
    let get = |key: String| p.get(key.as_str()).copied();
    // Fixed-joint children of every link, to clear the bodies that lump into a moving link.
    let mut fixed_children: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for j in root.children().filter(|n| n.has_tag_name("joint")) {
        if j.attribute("type") == Some("fixed") {
            let parent =
                j.children().find(|c| c.has_tag_name("parent")).and_then(|c| c.attribute("link"));
            let child =
                j.children().find(|c| c.has_tag_name("child")).and_then(|c| c.attribute("link"));
            if let (Some(p), Some(c)) = (parent, child) {
                fixed_children.entry(p).or_default().push(c);
            }
        }
    }
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    let mut changes = Vec::new();
    let indent = |node: roxmltree::Node<'_, '_>| -> String {
        let start = node.range().start;
        let line = text[..start].rfind('\n').map_or(0, |i| i + 1);
        text[line..start].chars().take_while(|c| c.is_whitespace()).collect()
    };
    for l in chain.links() {
        let n = &l.name;
        let (Some(m), Some(hx), Some(hy), Some(hz)) = (
            get(format!("{n}.m")),
            get(format!("{n}.mx")),
            get(format!("{n}.my")),
            get(format!("{n}.mz")),
        ) else {
            continue;
        };
        let i = ["Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz"].map(|k| get(format!("{n}.{k}")));
        let [Some(ixx), Some(ixy), Some(ixz), Some(iyy), Some(iyz), Some(izz)] = i else {
            bail!("{file}: the identified parameters of link '{n}' are incomplete");
        };
        if !(m > 0.0) {
            bail!("link '{n}': identified mass {m} is not positive; a physically invalid link cannot be written (fit with --tying consistent)");
        }
        let c = Vector3::new(hx, hy, hz) / m;
        let io = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let ic = io - m * (c.norm_squared() * Matrix3::identity() - c * c.transpose());
        if ic.cholesky().is_none() {
            bail!("link '{n}': the identified inertia about the centre of mass is not positive definite; a physically invalid link cannot be written (fit with --tying consistent)");
        }
        let Some(node) = find("link", n) else {
            bail!("{file}: no <link name=\"{n}\"> for the chain's link '{n}'");
        };
        let pad = indent(node);
        let inner = format!("{pad}  ");
        let inertial = format!(
            "<inertial>\n{inner}  <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>\n{inner}  <mass value=\"{}\"/>\n{inner}  <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n{inner}</inertial>",
            num(c.x), num(c.y), num(c.z), num(m),
            num(ic[(0, 0)]), num(ic[(0, 1)]), num(ic[(0, 2)]), num(ic[(1, 1)]), num(ic[(1, 2)]), num(ic[(2, 2)])
        );
        match node.children().find(|c| c.has_tag_name("inertial")) {
            Some(old) => edits.push((old.range(), inertial)),
            None => {
                edits.push((insertion(text, node, "link")?, format!("{inner}{inertial}\n{pad}")))
            }
        }
        changes.push(Change {
            name: n.clone(),
            old: vec![
                l.mass,
                l.com.x,
                l.com.y,
                l.com.z,
                l.inertia[(0, 0)],
                l.inertia[(1, 1)],
                l.inertia[(2, 2)],
            ],
            new: vec![m, c.x, c.y, c.z, ic[(0, 0)], ic[(1, 1)], ic[(2, 2)]],
        });
        // The bodies lumped into this link lose theirs.
        let mut stack: Vec<&str> = fixed_children.get(n.as_str()).cloned().unwrap_or_default();
        while let Some(child) = stack.pop() {
            if let Some(cn) = find("link", child) {
                if let Some(inertial) = cn.children().find(|c| c.has_tag_name("inertial")) {
                    edits.push((whole_lines(text, inertial.range()), String::new()));
                }
            }
            stack.extend(fixed_children.get(child).cloned().unwrap_or_default());
        }
    }
    let mut drive = String::new();
    for j in chain.joints() {
        let n = &j.name;
        let (visc, coul, arm) = (
            get(format!("{n}.viscous")),
            get(format!("{n}.coulomb")),
            get(format!("{n}.armature")),
        );
        if visc.is_none() && coul.is_none() && arm.is_none() {
            continue;
        }
        let Some(node) = find("joint", n) else {
            bail!("{file}: no <joint name=\"{n}\"> for the chain's joint '{n}'");
        };
        // Round-off below zero (an unidentified zero comes back as −1e-16) is zero.
        let clip = |v: f64| if v < 0.0 && v > -1e-9 { 0.0 } else { v };
        let (b, fc) =
            (clip(visc.unwrap_or(j.friction.viscous)), clip(coul.unwrap_or(j.friction.coulomb)));
        if b < 0.0 || fc < 0.0 {
            bail!("joint '{n}': identified friction (viscous {b}, Coulomb {fc}) is negative; it cannot be written as URDF <dynamics>");
        }
        let pad = indent(node);
        let dynamics = format!("<dynamics damping=\"{}\" friction=\"{}\"/>", num(b), num(fc));
        match node.children().find(|c| c.has_tag_name("dynamics")) {
            Some(old) => edits.push((old.range(), dynamics)),
            None => {
                edits.push((insertion(text, node, "joint")?, format!("{pad}  {dynamics}\n{pad}")))
            }
        }
        let armature = clip(arm.unwrap_or_else(|| j.armature()));
        if armature < 0.0 {
            bail!("joint '{n}': identified armature {armature} is negative");
        }
        changes.push(Change {
            name: n.clone(),
            old: vec![j.friction.viscous, j.friction.coulomb, j.armature()],
            new: vec![b, fc, armature],
        });
        if arm.is_some() {
            // The drive element: rotor inertia on the motor side, so armature = gear² · rotor.
            let rotor = armature / (j.gear_ratio * j.gear_ratio);
            match root
                .children()
                .find(|c| c.has_tag_name("neuromotor") && c.attribute("joint") == Some(n.as_str()))
            {
                Some(old) => {
                    let mut attrs: Vec<String> = old
                        .attributes()
                        .filter(|a| a.name() != "rotor_inertia")
                        .map(|a| format!("{}=\"{}\"", a.name(), a.value()))
                        .collect();
                    attrs.push(format!("rotor_inertia=\"{}\"", num(rotor)));
                    edits.push((old.range(), format!("<neuromotor {}/>", attrs.join(" "))));
                }
                None => {
                    let gear = if j.gear_ratio != 1.0 {
                        format!(" gear_ratio=\"{}\"", num(j.gear_ratio))
                    } else {
                        String::new()
                    };
                    let _ = writeln!(
                        drive,
                        "  <neuromotor joint=\"{n}\"{gear} rotor_inertia=\"{}\"/>",
                        num(rotor)
                    );
                }
            }
        }
    }
    if !drive.is_empty() {
        let end = root.range().end;
        let close = text[..end].rfind("</").context("the root element is not closed")?;
        edits.push((close..close, drive));
    }
    edits.sort_by_key(|e| std::cmp::Reverse(e.0.start));
    let mut out = text.to_string();
    for (range, with) in edits {
        out.replace_range(range, &with);
    }
    Ok((out, changes))
}

/// `r` widened to whole lines when only whitespace shares them (a removed element leaves no
/// blank line).
fn whole_lines(text: &str, r: std::ops::Range<usize>) -> std::ops::Range<usize> {
    let line = text[..r.start].rfind('\n').map_or(0, |i| i + 1);
    let start = if text[line..r.start].trim().is_empty() { line } else { r.start };
    let rest = &text[r.end..];
    let eol = rest.find('\n').unwrap_or(rest.len());
    let end = if rest[..eol].trim().is_empty() { r.end + (eol + 1).min(rest.len()) } else { r.end };
    start..end
}

/// Where a child goes in an element: before its closing tag (a self-closing element is an
/// error: it would need rewriting whole).
fn insertion(
    text: &str,
    node: roxmltree::Node<'_, '_>,
    tag: &str,
) -> anyhow::Result<std::ops::Range<usize>> {
    let r = node.range();
    let body = &text[r.clone()];
    let close = format!("</{tag}>");
    match body.rfind(&close) {
        Some(i) => Ok(r.start + i..r.start + i),
        None => bail!(
            "<{tag} name=\"{}\"> is self-closing; give it a closing tag to receive parameters",
            node.attribute("name").unwrap_or("")
        ),
    }
}

/// The per-link and per-joint table, as CSV.
pub(crate) fn table(changes: &[Change]) -> String {
    let mut t = String::from("name,quantity,old,new\n");
    let link = ["mass", "com_x", "com_y", "com_z", "ixx_com", "iyy_com", "izz_com"];
    let joint = ["viscous", "coulomb", "armature"];
    for c in changes {
        let labels: &[&str] = if c.old.len() == link.len() { &link } else { &joint };
        for (k, l) in labels.iter().enumerate() {
            let _ = writeln!(
                t,
                "\"{}\",{l},{},{}",
                c.name.replace('"', "'"),
                num(c.old[k]),
                num(c.new[k])
            );
        }
    }
    t
}
