//! Identified parameters written back into a URDF: each moving link's `<inertial>` (mass,
//! centre of mass, inertia about it in the link's axes), each joint's `<dynamics damping
//! friction>` and its armature as the `<neuromotor rotor_inertia>` drive element — with every
//! other byte of the file kept (visuals, meshes, limits, comments). The bodies lumped into a
//! moving link through fixed joints lose their own `<inertial>`, so that loading the copy lumps
//! to the identified values again.
//!
//! The edits are byte ranges of the original text (roxmltree keeps them), applied from the
//! end so that earlier ranges stay valid.

use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::ops::Range;

use nalgebra::{Matrix3, Vector3};

use crate::chain::{Chain, Joint, Link};
use crate::error::{Result, RobotError};

/// One link's or joint's parameters before and after a write-back.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterChange {
    /// The link's or joint's name.
    pub name: String,
    /// Whether it is a link (mass, centre of mass, principal inertia about it) or a joint
    /// (viscous, Coulomb, armature).
    pub link: bool,
    /// The values before.
    pub old: Vec<f64>,
    /// The values written.
    pub new: Vec<f64>,
}

fn num(v: f64) -> String {
    format!("{v:?}")
}

/// The URDF text with edits collected as byte ranges.
struct Editor<'t, 'd> {
    text: &'t str,
    file: &'t str,
    root: roxmltree::Node<'d, 't>,
    edits: Vec<(Range<usize>, String)>,
    changes: Vec<ParameterChange>,
    /// `<neuromotor>` drive elements to add before `</robot>`.
    drive: String,
}

impl<'t, 'd> Editor<'t, 'd> {
    fn error(&self, message: String) -> RobotError {
        RobotError::Xml { file: self.file.to_string(), message }
    }

    fn find(&self, tag: &str, name: &str) -> Option<roxmltree::Node<'d, 't>> {
        self.root.children().find(|n| n.has_tag_name(tag) && n.attribute("name") == Some(name))
    }

    /// The whitespace that indents `node`'s line.
    fn indent(&self, node: roxmltree::Node<'_, '_>) -> String {
        let start = node.range().start;
        let line = self.text[..start].rfind('\n').map_or(0, |i| i + 1);
        self.text[line..start].chars().take_while(|c| c.is_whitespace()).collect()
    }

    /// Fixed-joint children of every link, to clear the bodies that lump into a moving link.
    fn fixed_children(&self) -> BTreeMap<&'d str, Vec<&'d str>> {
        let mut out: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
        for j in self.root.children().filter(|n| n.has_tag_name("joint")) {
            if j.attribute("type") != Some("fixed") {
                continue;
            }
            let end = |tag: &str| {
                j.children().find(|c| c.has_tag_name(tag)).and_then(|c| c.attribute("link"))
            };
            if let (Some(p), Some(c)) = (end("parent"), end("child")) {
                out.entry(p).or_default().push(c);
            }
        }
        out
    }

    /// Replaces `node`'s child `<child_tag>` by `element`, or inserts it before the closing
    /// tag (`pad` the indentation of what follows it).
    fn put(
        &mut self,
        node: roxmltree::Node<'_, '_>,
        tag: &str,
        child_tag: &str,
        element: String,
    ) -> Result<()> {
        match node.children().find(|c| c.has_tag_name(child_tag)) {
            Some(old) => self.edits.push((old.range(), element)),
            None => {
                let pad = self.indent(node);
                let at = insertion(self.text, node, tag).map_err(|m| self.error(m))?;
                self.edits.push((at, format!("{pad}  {element}\n{pad}")));
            }
        }
        Ok(())
    }

    /// A link's identified inertial; the bodies lumped into it lose theirs.
    fn link(
        &mut self,
        l: &Link,
        p: &Identified<'_>,
        fixed: &BTreeMap<&str, Vec<&str>>,
    ) -> Result<()> {
        let n = &l.name;
        let Some(body) = p.body(n).map_err(|m| self.error(m))? else { return Ok(()) };
        let Some(node) = self.find("link", n) else {
            return Err(self.error(format!("no <link name=\"{n}\"> for the chain's link '{n}'")));
        };
        let inner = format!("{}  ", self.indent(node));
        let (c, ic) = (body.com, body.inertia_com);
        let inertial = format!(
            "<inertial>\n{inner}  <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>\n{inner}  <mass value=\"{}\"/>\n{inner}  <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n{inner}</inertial>",
            num(c.x), num(c.y), num(c.z), num(body.mass),
            num(ic[(0, 0)]), num(ic[(0, 1)]), num(ic[(0, 2)]), num(ic[(1, 1)]), num(ic[(1, 2)]), num(ic[(2, 2)])
        );
        self.put(node, "link", "inertial", inertial)?;
        self.changes.push(ParameterChange {
            name: n.clone(),
            link: true,
            old: vec![
                l.mass,
                l.com.x,
                l.com.y,
                l.com.z,
                l.inertia[(0, 0)],
                l.inertia[(1, 1)],
                l.inertia[(2, 2)],
            ],
            new: vec![body.mass, c.x, c.y, c.z, ic[(0, 0)], ic[(1, 1)], ic[(2, 2)]],
        });
        let mut stack: Vec<&str> = fixed.get(n.as_str()).cloned().unwrap_or_default();
        while let Some(child) = stack.pop() {
            if let Some(inertial) = self
                .find("link", child)
                .and_then(|cn| cn.children().find(|c| c.has_tag_name("inertial")))
            {
                self.edits.push((whole_lines(self.text, inertial.range()), String::new()));
            }
            stack.extend(fixed.get(child).cloned().unwrap_or_default());
        }
        Ok(())
    }

    /// A joint's identified friction and armature.
    fn joint(&mut self, j: &Joint, p: &Identified<'_>) -> Result<()> {
        let n = &j.name;
        let (visc, coul, arm) = (p.get(n, "viscous"), p.get(n, "coulomb"), p.get(n, "armature"));
        if visc.is_none() && coul.is_none() && arm.is_none() {
            return Ok(());
        }
        let Some(node) = self.find("joint", n) else {
            return Err(self.error(format!("no <joint name=\"{n}\"> for the chain's joint '{n}'")));
        };
        // Round-off below zero (an unidentified zero comes back as −1e-16) is zero.
        let clip = |v: f64| if v < 0.0 && v > -1e-9 { 0.0 } else { v };
        let (b, fc) =
            (clip(visc.unwrap_or(j.friction.viscous)), clip(coul.unwrap_or(j.friction.coulomb)));
        if b < 0.0 || fc < 0.0 {
            return Err(self.error(format!("joint '{n}': identified friction (viscous {b}, Coulomb {fc}) is negative; it cannot be written as URDF <dynamics>")));
        }
        let dynamics = format!("<dynamics damping=\"{}\" friction=\"{}\"/>", num(b), num(fc));
        self.put(node, "joint", "dynamics", dynamics)?;
        let armature = clip(arm.unwrap_or_else(|| j.armature()));
        if armature < 0.0 {
            return Err(
                self.error(format!("joint '{n}': identified armature {armature} is negative"))
            );
        }
        self.changes.push(ParameterChange {
            name: n.clone(),
            link: false,
            old: vec![j.friction.viscous, j.friction.coulomb, j.armature()],
            new: vec![b, fc, armature],
        });
        if arm.is_some() {
            self.rotor(j, armature);
        }
        Ok(())
    }

    /// The drive element: rotor inertia on the motor side, so armature = gear² · rotor.
    fn rotor(&mut self, j: &Joint, armature: f64) {
        let n = &j.name;
        let rotor = armature / (j.gear_ratio * j.gear_ratio);
        let existing = self
            .root
            .children()
            .find(|c| c.has_tag_name("neuromotor") && c.attribute("joint") == Some(n.as_str()));
        match existing {
            Some(old) => {
                let mut attrs: Vec<String> = old
                    .attributes()
                    .filter(|a| a.name() != "rotor_inertia")
                    .map(|a| format!("{}=\"{}\"", a.name(), a.value()))
                    .collect();
                attrs.push(format!("rotor_inertia=\"{}\"", num(rotor)));
                self.edits.push((old.range(), format!("<neuromotor {}/>", attrs.join(" "))));
            }
            None => {
                let gear = if j.gear_ratio != 1.0 {
                    format!(" gear_ratio=\"{}\"", num(j.gear_ratio))
                } else {
                    String::new()
                };
                let _ = writeln!(
                    self.drive,
                    "  <neuromotor joint=\"{n}\"{gear} rotor_inertia=\"{}\"/>",
                    num(rotor)
                );
            }
        }
    }

    /// The text with every edit applied (the drive elements before `</robot>`).
    fn finish(mut self) -> Result<(String, Vec<ParameterChange>)> {
        if !self.drive.is_empty() {
            let end = self.root.range().end;
            let close = self.text[..end]
                .rfind("</")
                .ok_or_else(|| self.error("the root element is not closed".into()))?;
            self.edits.push((close..close, std::mem::take(&mut self.drive)));
        }
        self.edits.sort_by_key(|e| std::cmp::Reverse(e.0.start));
        let mut out = self.text.to_string();
        for (range, with) in self.edits {
            out.replace_range(range, &with);
        }
        Ok((out, self.changes))
    }
}

/// A link's identified body, about its centre of mass.
struct Body {
    mass: f64,
    com: Vector3<f64>,
    inertia_com: Matrix3<f64>,
}

/// The identified values by name (`link.m`, `link.mx` …, `link.Izz`, `joint.viscous` …).
struct Identified<'a>(HashMap<&'a str, f64>);

impl Identified<'_> {
    fn get(&self, element: &str, quantity: &str) -> Option<f64> {
        self.0.get(format!("{element}.{quantity}").as_str()).copied()
    }

    /// Link `n`'s body (`None` when it was not identified), checked to be physical.
    fn body(&self, n: &str) -> std::result::Result<Option<Body>, String> {
        let first = ["m", "mx", "my", "mz"].map(|k| self.get(n, k));
        let [Some(m), Some(hx), Some(hy), Some(hz)] = first else { return Ok(None) };
        let i = ["Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz"].map(|k| self.get(n, k));
        let [Some(ixx), Some(ixy), Some(ixz), Some(iyy), Some(iyz), Some(izz)] = i else {
            return Err(format!("the identified parameters of link '{n}' are incomplete"));
        };
        if !(m > 0.0) {
            return Err(format!("link '{n}': identified mass {m} is not positive; a physically invalid link cannot be written (fit with --tying consistent)"));
        }
        let c = Vector3::new(hx, hy, hz) / m;
        let io = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        let ic = io - m * (c.norm_squared() * Matrix3::identity() - c * c.transpose());
        if ic.cholesky().is_none() {
            return Err(format!("link '{n}': the identified inertia about the centre of mass is not positive definite; a physically invalid link cannot be written (fit with --tying consistent)"));
        }
        Ok(Some(Body { mass: m, com: c, inertia_com: ic }))
    }
}

/// The copy of `text` (the URDF `file`, which `chain` was loaded from) with the identified
/// standard parameters `values` (named as an identification regressor names them: `link.m`,
/// `link.mx` …, `joint.viscous`, `joint.coulomb`, `joint.armature`), and the per-link and
/// per-joint table of old against new values.
///
/// # Errors
/// [`RobotError::Xml`] naming the file: the text is not XML; a link's identified mass is not
/// positive or its inertia about the centre of mass not positive definite (a physically
/// invalid link cannot be written); identified friction or armature is negative; a moving
/// link or joint of the chain is missing from the file, or is self-closing where an element
/// must be inserted.
pub fn write_parameters(
    text: &str,
    file: &str,
    chain: &Chain,
    names: &[String],
    values: &[f64],
) -> Result<(String, Vec<ParameterChange>)> {
    let doc = roxmltree::Document::parse(text)
        .map_err(|e| RobotError::Xml { file: file.to_string(), message: e.to_string() })?;
    let mut ed = Editor {
        text,
        file,
        root: doc.root_element(),
        edits: Vec::new(),
        changes: Vec::new(),
        drive: String::new(),
    };
    let p = Identified(names.iter().map(String::as_str).zip(values.iter().copied()).collect());
    let fixed = ed.fixed_children();
    for l in chain.links() {
        ed.link(l, &p, &fixed)?;
    }
    for j in chain.joints() {
        ed.joint(j, &p)?;
    }
    ed.finish()
}

/// `r` widened to whole lines when only whitespace shares them (a removed element leaves no
/// blank line).
fn whole_lines(text: &str, r: Range<usize>) -> Range<usize> {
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
) -> std::result::Result<Range<usize>, String> {
    let r = node.range();
    let close = format!("</{tag}>");
    match text[r.clone()].rfind(&close) {
        Some(i) => Ok(r.start + i..r.start + i),
        None => Err(format!(
            "<{tag} name=\"{}\"> is self-closing; give it a closing tag to receive parameters",
            node.attribute("name").unwrap_or("")
        )),
    }
}

/// The per-link and per-joint table of a write-back, as CSV (`name,quantity,old,new`).
pub fn parameter_changes_csv(changes: &[ParameterChange]) -> String {
    let mut t = String::from("name,quantity,old,new\n");
    let link = ["mass", "com_x", "com_y", "com_z", "ixx_com", "iyy_com", "izz_com"];
    let joint = ["viscous", "coulomb", "armature"];
    for c in changes {
        let labels: &[&str] = if c.link { &link } else { &joint };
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
