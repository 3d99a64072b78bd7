//! `terminalsAndIcons/terminalsAndIcons.xml` of the FMI 3.0 archive (FMI
//! 3.0, 2.4.9): the FMU's icon, and terminals that group the variables a
//! system builder connects together: the driver's commands, the side wind,
//! and the vehicle's motion.
//!
//! The terminals name variables of the model description; each name is
//! looked up there, with the causality its terminal needs, so that a renamed
//! or removed variable fails the packaging naming the terminal.

use std::fmt::Write as _;

use crate::model_description::ModelDescription;

/// One terminal: a group of variables connected together.
pub struct Terminal {
    pub name: &'static str,
    /// The vendor-specific kind (FMI 3.0: starting with `_` and the tool's
    /// name), which lets an importer connect only terminals of one kind.
    pub kind: &'static str,
    pub description: &'static str,
    /// The causality every member has: the driver's commands are the FMU's
    /// inputs, the motion its outputs.
    pub causality: &'static str,
    /// The members' variable names. With the flat naming convention FMI 3.0
    /// suggests the variable's name as the member name, which is what the
    /// `bus` matching rule matches on.
    pub members: &'static [&'static str],
}

/// The terminals, in the order they are listed.
pub const TERMINALS: [Terminal; 3] = [
    Terminal {
        name: "driver",
        kind: "_SingleTrack_DriverCommands",
        description: "The driver's commands: steering angle, accelerator pedal, brake force and gear",
        causality: "input",
        members: &["delta", "phi", "F_B", "gear"],
    },
    Terminal {
        name: "wind",
        kind: "_SingleTrack_SideWind",
        description: "The lateral air velocity of a side wind",
        causality: "input",
        members: &["v_wind"],
    },
    Terminal {
        name: "motion",
        kind: "_SingleTrack_VehicleMotion",
        description: "The vehicle's motion: position, heading, speed, side slip angle, yaw rate and the accelerations in the body frame",
        causality: "output",
        members: &["x", "y", "psi", "v", "beta", "w_z", "a_x", "a_y"],
    },
];

/// How members are matched when two terminals are connected (FMI 3.0,
/// table "Predefined matching rules"): by member name, and a partner that has
/// only some of them (a driver model without a gear, say) may still be
/// connected.
const MATCHING_RULE: &str = "bus";

/// The icon's file in the archive, a square PNG (FMI 3.0, 2.4.9.1.3).
pub const ICON_PATH: &str = "terminalsAndIcons/icon.png";
/// The file itself, in the archive.
pub const XML_PATH: &str = "terminalsAndIcons/terminalsAndIcons.xml";

/// The XML, with every member checked against `description`.
pub fn terminals_and_icons(description: &ModelDescription) -> Result<String, String> {
    check_members(description)?;
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    out.push_str("<fmiTerminalsAndIcons fmiVersion=\"3.0\">\n");
    // The default coordinate system, 20 mm by 20 mm, filled by the square icon.
    out.push_str("  <GraphicalRepresentation>\n");
    out.push_str(
        "    <CoordinateSystem x1=\"-100\" y1=\"-100\" x2=\"100\" y2=\"100\" \
         suggestedScalingFactorTo_mm=\"0.1\"/>\n",
    );
    out.push_str("    <Icon x1=\"-100\" y1=\"-100\" x2=\"100\" y2=\"100\"/>\n");
    out.push_str("  </GraphicalRepresentation>\n");
    out.push_str("  <Terminals>\n");
    for terminal in &TERMINALS {
        writeln!(
            out,
            "    <Terminal name=\"{}\" matchingRule=\"{MATCHING_RULE}\" terminalKind=\"{}\" \
             description=\"{}\">",
            terminal.name, terminal.kind, terminal.description
        )
        .unwrap();
        for member in terminal.members {
            writeln!(
                out,
                "      <TerminalMemberVariable variableName=\"{member}\" memberName=\"{member}\" \
                 variableKind=\"signal\"/>"
            )
            .unwrap();
        }
        out.push_str("    </Terminal>\n");
    }
    out.push_str("  </Terminals>\n");
    out.push_str("</fmiTerminalsAndIcons>\n");
    Ok(out)
}

/// Every member is a variable of the model description with its terminal's
/// causality, and no variable is in two terminals.
fn check_members(description: &ModelDescription) -> Result<(), String> {
    let mut seen: Vec<&str> = Vec::new();
    for terminal in &TERMINALS {
        for &member in terminal.members {
            let Some(variable) = description.variables.iter().find(|v| v.name == member) else {
                return Err(format!(
                    "the terminal `{}` of terminalsAndIcons.xml has the member `{member}`, but \
                     the model description has no variable of that name: rename the member in \
                     TERMINALS of xtask/src/terminals.rs",
                    terminal.name
                ));
            };
            if variable.causality != terminal.causality {
                return Err(format!(
                    "the terminal `{}` groups {}s, but its member `{member}` has causality=\"{}\"",
                    terminal.name, terminal.causality, variable.causality
                ));
            }
            if seen.contains(&member) {
                return Err(format!(
                    "`{member}` is a member of two terminals; a variable belongs to one"
                ));
            }
            seen.push(member);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn project() -> ModelDescription {
        let xml = include_str!("../../modelDescription/modelDescription.xml");
        ModelDescription::parse(xml).expect("the model description parses")
    }

    #[test]
    fn the_terminals_group_the_commands_the_wind_and_the_motion() {
        let xml = terminals_and_icons(&project()).expect("every member exists");
        for expected in [
            r#"<fmiTerminalsAndIcons fmiVersion="3.0">"#,
            r#"<Terminal name="driver" matchingRule="bus""#,
            r#"<TerminalMemberVariable variableName="delta" memberName="delta" variableKind="signal"/>"#,
            r#"<TerminalMemberVariable variableName="gear" memberName="gear" variableKind="signal"/>"#,
            r#"<Terminal name="motion" matchingRule="bus""#,
            r#"<TerminalMemberVariable variableName="w_z" memberName="w_z" variableKind="signal"/>"#,
            r#"<Icon x1="-100" y1="-100" x2="100" y2="100"/>"#,
        ] {
            assert!(xml.contains(expected), "{expected} in\n{xml}");
        }
        let members = xml.matches("<TerminalMemberVariable ").count();
        assert_eq!(members, 4 + 1 + 8);
    }

    #[test]
    fn a_renamed_variable_fails_naming_its_terminal() {
        let xml = include_str!("../../modelDescription/modelDescription.xml")
            .replace(r#"name="w_z""#, r#"name="r""#)
            .replace("der(w_z)", "der(r)");
        let description = ModelDescription::parse(&xml).expect("still valid");
        let error = terminals_and_icons(&description).expect_err("w_z is gone");
        assert!(
            error.contains("terminal `motion`") && error.contains("`w_z`"),
            "{error}"
        );
    }

    #[test]
    fn a_member_of_the_wrong_causality_is_refused() {
        let xml = include_str!("../../modelDescription/modelDescription.xml").replace(
            r#"name="phi" valueReference="3" causality="input""#,
            r#"name="phi" valueReference="3" causality="output""#,
        );
        let description = ModelDescription::parse(&xml).expect("still valid XML");
        let error = terminals_and_icons(&description).expect_err("phi is no input");
        assert!(
            error.contains("`driver` groups inputs, but its member `phi` has causality=\"output\""),
            "{error}"
        );
    }
}
