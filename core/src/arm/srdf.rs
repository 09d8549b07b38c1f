//! The part of an SRDF (MoveIt's semantic robot description) the arm model uses: its
//! `<disable_collisions link1="…" link2="…" reason="…"/>` entries, the link pairs the
//! self-collision check leaves out ([`super::self_collision::SelfPairs::exclude`]). Every other
//! element (groups, end effectors, virtual joints, passive joints) is read past. A file that is
//! not well-formed XML, has another root than `<robot>`, or a `disable_collisions` without
//! `link1`/`link2`, with an empty or repeated link, or with an attribute it does not know is
//! refused, naming the file, the line and the attribute ([`SrdfError`]).

use std::path::Path;

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

/// One `<disable_collisions>` entry: two links, the reason given (empty when none), the line.
#[derive(Clone, Debug, PartialEq)]
pub struct DisabledPair {
    pub link1: String,
    pub link2: String,
    pub reason: String,
    pub line: usize,
}

/// Why an SRDF cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SrdfError {
    #[error("SRDF {file}: cannot be read: {message}")]
    Read { file: String, message: String },
    #[error("SRDF {file}, line {line}: not well-formed XML: {message}")]
    Xml { file: String, line: usize, message: String },
    #[error("SRDF {file}, line {line}: the root element is <{found}>, not <robot>")]
    Root { file: String, line: usize, found: String },
    #[error("SRDF {file}, line {line}: <disable_collisions> attribute `{attribute}` {problem}")]
    Attribute { file: String, line: usize, attribute: String, problem: String },
}

/// The `disable_collisions` entries of the SRDF file `path`.
pub fn read(path: &Path) -> Result<Vec<DisabledPair>, SrdfError> {
    let file = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|e| SrdfError::Read { file: file.clone(), message: e.to_string() })?;
    parse(&text, &file)
}

/// Line (1-based) of byte `offset` of `text`.
fn line_of(text: &str, offset: usize) -> usize {
    let offset = offset.min(text.len());
    text.as_bytes()[..offset].iter().filter(|&&b| b == b'\n').count() + 1
}

/// The `disable_collisions` entries of the SRDF text `text`; `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<Vec<DisabledPair>, SrdfError> {
    let mut reader = Reader::from_str(text);
    let mut out = Vec::new();
    let mut depth = 0usize;
    loop {
        let event = reader.read_event().map_err(|e| SrdfError::Xml {
            file: file.to_string(),
            line: line_of(text, reader.error_position() as usize),
            message: e.to_string(),
        })?;
        let end = reader.buffer_position() as usize;
        let (element, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                depth = depth.saturating_sub(1);
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        // The tag's bytes are `<` + the element's text + `>` or `/>`, ending at `end`.
        let start = end.saturating_sub(element.len() + if empty { 3 } else { 2 });
        let name = String::from_utf8_lossy(element.name().as_ref()).into_owned();
        if depth == 0 && name != "robot" {
            return Err(SrdfError::Root { file: file.to_string(), line: line_of(text, start), found: name });
        }
        if name == "disable_collisions" {
            out.push(disabled_pair(element, text, (start, end), file)?);
        }
        if !empty {
            depth += 1;
        }
    }
    Ok(out)
}

/// One `disable_collisions` element, bytes `start..end` of `text`.
fn disabled_pair(
    element: &BytesStart,
    text: &str,
    (start, end): (usize, usize),
    file: &str,
) -> Result<DisabledPair, SrdfError> {
    let tag = text.get(start..end).unwrap_or_default();
    let line_at = |attribute: &str| {
        let offset = tag.find(&format!("{attribute}=")).unwrap_or(0);
        line_of(text, start + offset)
    };
    let fail = |attribute: &str, problem: &str| SrdfError::Attribute {
        file: file.to_string(),
        line: line_at(attribute),
        attribute: attribute.to_string(),
        problem: problem.to_string(),
    };
    let (mut link1, mut link2, mut reason) = (None, None, None);
    for attribute in element.attributes() {
        let attribute = attribute.map_err(|e| SrdfError::Xml {
            file: file.to_string(),
            line: line_of(text, start),
            message: e.to_string(),
        })?;
        let key = String::from_utf8_lossy(attribute.key.as_ref()).into_owned();
        let value = attribute.unescape_value().map_err(|e| fail(&key, &format!("cannot be read: {e}")))?.into_owned();
        let slot = match key.as_str() {
            "link1" => &mut link1,
            "link2" => &mut link2,
            "reason" => &mut reason,
            _ => return Err(fail(&key, "is not one of link1, link2, reason")),
        };
        *slot = Some(value);
    }
    let link1 = link1.ok_or_else(|| fail("link1", "is missing"))?;
    let link2 = link2.ok_or_else(|| fail("link2", "is missing"))?;
    for (key, value) in [("link1", &link1), ("link2", &link2)] {
        if value.trim().is_empty() {
            return Err(fail(key, "is empty"));
        }
    }
    if link1 == link2 {
        return Err(fail("link2", &format!("names the same link as link1 (`{link1}`)")));
    }
    Ok(DisabledPair { link1, link2, reason: reason.unwrap_or_default(), line: line_of(text, start) })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shape of the SRDFs the MoveIt Setup Assistant writes (motoman_motomini_moveit_config).
    const UPSTREAM: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<!--This does not replace URDF, and is not an extension of URDF.-->
<robot name="motoman_motomini">
    <group name="manipulator">
        <chain base_link="base_link" tip_link="tool0" />
    </group>
    <group_state name="home" group="manipulator">
        <joint name="joint_1_s" value="0" />
    </group_state>
    <virtual_joint name="fixed_base" type="fixed" parent_frame="world" child_link="base_link" />
    <!--DISABLE COLLISIONS: By default it is assumed that any link of the robot could potentially come into collision with any other link in the robot. This tag disables collision checking between a specified pair of links. -->
    <disable_collisions link1="base_link" link2="link_1_s" reason="Adjacent" />
    <disable_collisions link1="base_link" link2="link_2_l" reason="Never" />
    <disable_collisions
        link1="link_4_r"
        link2="link_6_t" reason="Never" />
    <disable_collisions link1="link_5_b" link2="link_6_t" reason="Adjacent"></disable_collisions>
</robot>
"#;

    #[test]
    fn an_upstream_srdf_gives_its_pairs_and_lines() {
        let pairs = parse(UPSTREAM, "motomini.srdf").unwrap();
        assert_eq!(pairs.len(), 4);
        assert_eq!(
            pairs[0],
            DisabledPair { link1: "base_link".into(), link2: "link_1_s".into(), reason: "Adjacent".into(), line: 12 }
        );
        assert_eq!((pairs[2].link1.as_str(), pairs[2].link2.as_str(), pairs[2].line), ("link_4_r", "link_6_t", 14));
        assert_eq!(pairs[3].reason, "Adjacent");
    }

    #[test]
    fn a_bad_srdf_is_refused_naming_file_line_and_attribute() {
        let missing = UPSTREAM.replace(r#"link2="link_2_l" "#, "");
        let e = parse(&missing, "cfg/arm.srdf").unwrap_err();
        assert_eq!(e.to_string(), "SRDF cfg/arm.srdf, line 13: <disable_collisions> attribute `link2` is missing");
        let unknown = UPSTREAM.replace("\n        link2=\"link_6_t\"", "\n        lnk2=\"link_6_t\"");
        match parse(&unknown, "a.srdf").unwrap_err() {
            SrdfError::Attribute { line: 16, attribute, .. } => assert_eq!(attribute, "lnk2"),
            other => panic!("{other:?}"),
        }
        let empty = UPSTREAM.replace(r#"link1="base_link" link2="link_2_l""#, r#"link1=" " link2="link_2_l""#);
        assert!(parse(&empty, "a.srdf")
            .unwrap_err()
            .to_string()
            .contains("line 13: <disable_collisions> attribute `link1` is empty"));
        let broken = UPSTREAM.replace("</group>", "</grp>");
        assert!(matches!(parse(&broken, "a.srdf").unwrap_err(), SrdfError::Xml { line: 6, .. }));
        let root = parse("<?xml version=\"1.0\"?>\n<robt name=\"x\"/>\n", "a.srdf").unwrap_err();
        assert_eq!(root, SrdfError::Root { file: "a.srdf".into(), line: 2, found: "robt".into() });
        let missing_file = read(Path::new("/nonexistent/arm.srdf")).unwrap_err();
        assert!(missing_file.to_string().starts_with("SRDF /nonexistent/arm.srdf: cannot be read"), "{missing_file}");
    }
}
