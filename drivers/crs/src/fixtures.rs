//! The controller's replies as captured in the protocol note
//! (`docs/crs-protocol.md` §3.1, §5.2, §5.3), shared by the golden tests, the
//! simulated controller and the fuzz seeds, so that the driver and the
//! simulator cannot drift into a private dialect.
//!
//! Where the note marks a behaviour unknown, the simulator's choice is
//! listed here too, marked **assumption**: confirm each on hardware.

/// `W2` on a 6-axis RAPL-II v2.60 controller (S4 `Robot.cpp`): the lines
/// after the echo, as printed. Axis 6 wraps onto a continuation line.
pub const W2_G3000: &[&str] = &[
    "",
    "CURRENT ACTUAL POSITION :",
    "NAME       AX#1/6      AX#2/7      AX#3/8      AX#4        AX#5",
    "PULSES   -0000000001 -0000000001 -0000000001 -0000000001 -0000000001",
    "         -0000000114",
    "NAME       JT#1/6    JT#2/7    JT#3/8    JT#4      JT#5",
    "JOINTS   +000.0150 +000.0150 +000.0150 +000.0071 +000.0036",
    "         +000.8126",
    "WORLD     +000.0198 +000.0149 -076.1849 +000.0000 +089.9964 +000.8198",
];

/// `STATUS` on RAPL-II v2.60 (S4 `Robot.cpp`): the lines after the echo.
pub const STATUS_G3000: &[&str] = &[
    "RAPL-II Version 2.60     G3000 Robot",
    "LAST ERROR CODE: 012-COMMAND ERROR.",
    "SPEED (% OF FULL) :    +50",
    "MAX LINEAR SPEED: +990.6000",
    "CURRENT PROGRAM EXECUTING:",
    "[00]AUTOEXEC#00005 :019-LINE NOT FOUND.",
    "JOINT LIMIT CHECK IS OFF",
    "CONTROLLER IS NOT HOMED",
    "TOOL TRANSFORM",
    "NULL      +000.0000 +000.0000 +000.0000 +000.0000 +000.0000 +000.0000",
    "GRIPPER TYPE:  SERVO",
    "AXIS#        1 2 3 4 5 6",
    "LOCK         N N N N N N",
    "DONE         Y Y Y Y Y Y",
    "LIMP         Y Y Y Y Y Y",
    "HOMED        N N N N N N",
    "REQUESTED ROBOT CONFIG : UPRIGHT/REACH FORWARD/ELBOW UP/WRIST FREE",
    "CURRENT ROBOT CONFIG : UPRIGHT/REACH FORWARD/ELBOW DOWN/WRIST FREE",
    "MANUAL MODE STATUS IS OFF",
    "METRIC UNITS.",
];

/// ACI → terminal handshake, host side, as sent by S4 (G3000, C++).
pub mod aci_s4 {
    /// `R!` ENQ.
    pub const ENQ: &[u8] = &[0x52, 0x21, 0x05];
    /// The write-`H` header packet (master id 0x21, byte 7 = 0, LRC 0x8A).
    pub const HEADER: &[u8] = &[
        0x01, 0x21, 0x21, 0x00, 0x48, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x03, 0x8A,
    ];
    /// The controller's reply S4 expects to the header.
    pub const HEADER_REPLY: &[u8] = &[0x06, 0x02, 0x03, 0x00];
    /// What the host sends after the controller's EOT.
    pub const FINISH: &[u8] = &[0x04];
}

/// ACI → terminal handshake, host side, as sent by S5 (A465, MATLAB).
pub mod aci_s5 {
    /// `R!` ENQ.
    pub const ENQ: &[u8] = &[0x52, 0x21, 0x05];
    /// The write-`H` header packet (master id 0xFF, byte 7 = 1, LRC 0x69).
    pub const HEADER: &[u8] = &[
        0x01, 0x21, 0xFF, 0x00, 0x48, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x03, 0x69,
    ];
    /// The controller's reply in S5's transcript: ACK STX NUL ETX NUL.
    pub const HEADER_REPLY: &[u8] = &[0x06, 0x02, 0x00, 0x03, 0x00];
    /// What the host sends after the controller's EOT: ACK, then ETX twice.
    pub const FINISH: &[u8] = &[0x06, 0x03, 0x03];
}

/// Both captures: the controller answers ENQ with `R!` ACK, the host's ACK
/// with EOT, and the switch with a CR LF and the prompt.
pub const ACI_ENQ_REPLY: &[u8] = &[0x52, 0x21, 0x06];
/// The host's acknowledgement of the header reply.
pub const ACI_HOST_ACK: u8 = 0x06;
/// The controller's end of transmission.
pub const ACI_EOT: u8 = 0x04;
/// What the controller prints once in terminal mode (S5).
pub const TERMINAL_GREETING: &[u8] = b"\r\n>>";

/// Error lines: the format `NNN-TEXT.` is captured (`012-COMMAND ERROR.`,
/// `019-LINE NOT FOUND.`); the other codes and texts are the simulator's
/// **assumption** (invented; RAPL-II's real numbers are unknown).
pub mod errors {
    /// Captured: an unknown or malformed command.
    pub const COMMAND: (u16, &str) = (12, "COMMAND ERROR");
    /// Assumption: motion asked of an arm that has not been homed.
    pub const NOT_HOMED: (u16, &str) = (53, "ROBOT NOT HOMED");
    /// Assumption: motion asked of a limp (unpowered) arm.
    pub const ARM_POWER: (u16, &str) = (54, "ARM POWER IS OFF");
    /// Assumption: a target outside the controller's joint limits.
    pub const JOINT_LIMIT: (u16, &str) = (61, "JOINT LIMIT EXCEEDED");
    /// Assumption: `MOVE` to a precision point never defined with `POINT`.
    pub const NO_POINT: (u16, &str) = (62, "POINT NOT DEFINED");
    /// Assumption: the emergency stop was pressed (printed unsolicited
    /// when the simulator is configured to print it).
    pub const ESTOP: (u16, &str) = (99, "EMERGENCY STOP");
    /// Assumption: what `LAST ERROR CODE:` shows before any error.
    pub const NONE: (u16, &str) = (0, "NO ERROR");
}
