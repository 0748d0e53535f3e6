//! `docs/hardware.md` against the code. Each table of figures in the
//! contract is found by its heading, its rows are parsed, and every number
//! and name is compared with the constant, function or file it documents:
//! the device gains and efforts, the command limits, the status bits, the
//! order and scope of the validation checks (run on `validate_command` and
//! `validate_state`), the fall thresholds, the walk's frame and the
//! initial postures. A failure names the table and the row.

use std::path::{Path, PathBuf};

use rehab_core::gait::{periodic_cycle, WalkSchedule};
use rehab_core::kinematics::{
    mirror_configuration, Model, JOINT_NAMES, STANDING_PELVIS_FORWARD_M, STANDING_PELVIS_LOWERING_M,
};
use rehab_hal::device::{DEVICE_EFFORT_NM, DEVICE_KD, DEVICE_KP};
use rehab_hal::exec::{detect_fall, device_limits, FallLimits};
use rehab_hal::gait_gen::GaitPhase;
use rehab_hal::msg::{
    status, validate_command, validate_state, CommandLimits, ControlKind, JointCommand, JointState,
    MessageError, Mode, RejectCounters, SequenceCheck, JOINTS,
};
use rehab_hal::NominalGait;

const DOC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/hardware.md");
/// Relative tolerance for figures the doc prints rounded or computed.
const REL: f64 = 1e-9;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn doc() -> String {
    std::fs::read_to_string(DOC).unwrap_or_else(|e| panic!("{DOC}: {e}"))
}

fn model() -> Model {
    let path = root().join("assets/atalante.urdf");
    rehab_hal::load_model_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn gait() -> NominalGait {
    let path = root().join("assets/gait/nominal.csv");
    NominalGait::read_csv(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A table of the doc: the heading above it, its header and its rows.
struct Table {
    heading: String,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn column(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| {
                panic!(
                    "docs/hardware.md, table under `{}`: no column `{name}` (columns: {:?})",
                    self.heading, self.header
                )
            })
    }

    /// "table under `heading`, row k (first cell)" for messages.
    fn at(&self, row: usize) -> String {
        let first = self.rows[row].first().map(String::as_str).unwrap_or("");
        let second = self.rows[row].get(1).map(String::as_str).unwrap_or("");
        format!(
            "docs/hardware.md, table under `{}`, row {} ({first} {second})",
            self.heading,
            row + 1
        )
    }
}

fn cells(line: &str) -> Vec<String> {
    let inner = line.trim();
    let inner = inner.strip_prefix('|').unwrap_or(inner);
    let inner = inner.strip_suffix('|').unwrap_or(inner);
    inner.split('|').map(|c| c.trim().to_string()).collect()
}

/// The first table after the line `heading` (which must occur once),
/// before any other heading.
fn table(doc: &str, heading: &str) -> Table {
    let lines: Vec<&str> = doc.lines().collect();
    let at: Vec<usize> = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.trim_end() == heading)
        .map(|(i, _)| i)
        .collect();
    assert_eq!(
        at.len(),
        1,
        "docs/hardware.md: expected the heading `{heading}` exactly once, found it {} times",
        at.len()
    );
    let mut i = at[0] + 1;
    while i < lines.len() && !lines[i].trim_start().starts_with('|') {
        assert!(
            !lines[i].starts_with('#'),
            "docs/hardware.md: no table under `{heading}` before the heading `{}`",
            lines[i]
        );
        i += 1;
    }
    let mut block = Vec::new();
    while i < lines.len() && lines[i].trim_start().starts_with('|') {
        block.push(cells(lines[i]));
        i += 1;
    }
    assert!(
        block.len() >= 3,
        "docs/hardware.md: the table under `{heading}` needs a header, a separator and rows"
    );
    let header = block.remove(0);
    let separator = block.remove(0);
    assert!(
        separator
            .iter()
            .all(|c| !c.is_empty() && c.chars().all(|ch| ch == '-' || ch == ':')),
        "docs/hardware.md: the table under `{heading}` has no separator line under its header"
    );
    for (k, row) in block.iter().enumerate() {
        assert_eq!(
            row.len(),
            header.len(),
            "docs/hardware.md, table under `{heading}`, row {}: {} cells for {} columns",
            k + 1,
            row.len(),
            header.len()
        );
    }
    Table {
        heading: heading.to_string(),
        header,
        rows: block,
    }
}

/// The `code spans` of a cell.
fn spans(cell: &str) -> Vec<&str> {
    cell.split('`').skip(1).step_by(2).collect()
}

/// The first code span of a cell, or the cell.
fn name(cell: &str) -> &str {
    spans(cell).first().copied().unwrap_or(cell.trim())
}

/// The number a cell starts with.
fn number(cell: &str, at: &str) -> f64 {
    let token = cell
        .trim()
        .trim_matches('`')
        .split_whitespace()
        .next()
        .unwrap_or("");
    token
        .parse::<f64>()
        .unwrap_or_else(|e| panic!("{at}: `{cell}` does not start with a number ({e})"))
}

/// The number of a cell, `None` for `-`.
fn optional_number(cell: &str, at: &str) -> Option<f64> {
    (cell.trim() != "-").then(|| number(cell, at))
}

fn integer(cell: &str, at: &str) -> u64 {
    cell.trim()
        .parse::<u64>()
        .unwrap_or_else(|e| panic!("{at}: `{cell}` is not a whole number ({e})"))
}

fn assert_exact(doc: f64, code: f64, what: &str) {
    assert!(
        doc == code,
        "{what}: the doc says {doc}, the code has {code}"
    );
}

fn assert_close(doc: f64, code: f64, what: &str) {
    let close = doc == code || (doc - code).abs() <= REL * doc.abs().max(code.abs());
    assert!(
        close,
        "{what}: the doc says {doc}, the code has {code} (relative tolerance {REL})"
    );
}

#[test]
fn device_gains_and_efforts_are_the_device_module() {
    let t = table(&doc(), "### Device gains and efforts");
    assert_eq!(t.rows.len(), JOINTS, "{}: one row per joint", t.heading);
    let (c_index, c_joint) = (t.column("#"), t.column("joint"));
    let (c_kp, c_kd, c_effort) = (
        t.column("Kp (N m/rad)"),
        t.column("Kd (N m s/rad)"),
        t.column("effort (N m)"),
    );
    let limits = device_limits(&model());
    for (j, row) in t.rows.iter().enumerate() {
        let at = t.at(j);
        assert_eq!(integer(&row[c_index], &at), j as u64, "{at}: joint index");
        assert_eq!(name(&row[c_joint]), JOINT_NAMES[j], "{at}: joint name");
        let kp = number(&row[c_kp], &at);
        assert_exact(
            kp,
            DEVICE_KP[j],
            &format!("{at}: rehab_hal::device::DEVICE_KP[{j}]"),
        );
        let kd = number(&row[c_kd], &at);
        assert_exact(
            kd,
            DEVICE_KD[j],
            &format!("{at}: rehab_hal::device::DEVICE_KD[{j}]"),
        );
        let effort = number(&row[c_effort], &at);
        assert_exact(
            effort,
            DEVICE_EFFORT_NM[j],
            &format!("{at}: rehab_hal::device::DEVICE_EFFORT_NM[{j}]"),
        );
        assert_exact(
            effort,
            limits.effort_nm[j],
            &format!("{at}: the URDF's effort, device_limits(..).effort_nm[{j}]"),
        );
    }
}

#[test]
fn command_limits_are_device_limits_of_the_urdf() {
    let t = table(&doc(), "### Command limits");
    assert_eq!(t.rows.len(), JOINTS, "{}: one row per joint", t.heading);
    let (c_index, c_joint) = (t.column("#"), t.column("joint"));
    let (c_lower, c_upper, c_rate) = (
        t.column("lower (rad)"),
        t.column("upper (rad)"),
        t.column("rate limit (rad/s)"),
    );
    let (c_kp, c_kd, c_ff) = (
        t.column("Kp max (N m/rad)"),
        t.column("Kd max (N m s/rad)"),
        t.column("feed-forward refused beyond (N m)"),
    );
    let limits = device_limits(&model());
    for (j, row) in t.rows.iter().enumerate() {
        let at = t.at(j);
        assert_eq!(integer(&row[c_index], &at), j as u64, "{at}: joint index");
        assert_eq!(name(&row[c_joint]), JOINT_NAMES[j], "{at}: joint name");
        assert_close(
            number(&row[c_lower], &at),
            limits.position_min_rad[j],
            &format!("{at}: device_limits(..).position_min_rad[{j}]"),
        );
        assert_close(
            number(&row[c_upper], &at),
            limits.position_max_rad[j],
            &format!("{at}: device_limits(..).position_max_rad[{j}]"),
        );
        assert_close(
            number(&row[c_rate], &at),
            limits.velocity_max_rad_s[j],
            &format!("{at}: device_limits(..).velocity_max_rad_s[{j}]"),
        );
        let kp_max = number(&row[c_kp], &at);
        assert_exact(
            kp_max,
            limits.kp_max_nm_rad[j],
            &format!("{at}: device_limits(..).kp_max_nm_rad[{j}]"),
        );
        assert_exact(
            kp_max,
            4.0 * DEVICE_KP[j],
            &format!("{at}: 4x DEVICE_KP[{j}]"),
        );
        let kd_max = number(&row[c_kd], &at);
        assert_exact(
            kd_max,
            limits.kd_max_nm_s_rad[j],
            &format!("{at}: device_limits(..).kd_max_nm_s_rad[{j}]"),
        );
        assert_exact(
            kd_max,
            4.0 * DEVICE_KD[j],
            &format!("{at}: 4x DEVICE_KD[{j}]"),
        );
        let ff = number(&row[c_ff], &at);
        assert_exact(
            ff,
            2.0 * limits.effort_nm[j],
            &format!("{at}: twice device_limits(..).effort_nm[{j}]"),
        );
        // The plant's check refuses exactly beyond it, on a torque command.
        let mut c = JointCommand::passive(1, Mode::Run);
        c.feedforward_nm[j] = ff;
        let accepted = validate_command(&c, 1, &limits, &mut SequenceCheck::new());
        assert!(
            accepted.is_ok(),
            "{at}: a feed-forward of {ff} N m is refused: {accepted:?}"
        );
        c.feedforward_nm[j] = -ff * (1.0 + REL);
        let refused = validate_command(&c, 1, &limits, &mut SequenceCheck::new());
        assert!(
            matches!(
                refused,
                Err(MessageError::OutOfRange { field: "feedforward_nm", index, .. }) if index == j
            ),
            "{at}: a feed-forward just beyond -{ff} N m gives {refused:?}"
        );
    }
}

fn status_bit(name: &str, at: &str) -> u32 {
    match name {
        "DAMPING" => status::DAMPING,
        "HOLDING" => status::HOLDING,
        "STOPPED" => status::STOPPED,
        "FALLEN" => status::FALLEN,
        "DEADLINE_MISSED" => status::DEADLINE_MISSED,
        "JOINT_LIMIT" => status::JOINT_LIMIT,
        "TORQUE_LIMIT" => status::TORQUE_LIMIT,
        "COMMAND_REJECTED" => status::COMMAND_REJECTED,
        "SUPPORTED" => status::SUPPORTED,
        other => panic!("{at}: `{other}` is not a bit of rehab_hal::msg::status"),
    }
}

#[test]
fn status_bits_are_the_status_module() {
    let t = table(&doc(), "### Status bits");
    let (c_bit, c_value, c_name) = (t.column("bit"), t.column("value"), t.column("name"));
    let mut union = 0u32;
    for (k, row) in t.rows.iter().enumerate() {
        let at = t.at(k);
        let bit = integer(&row[c_bit], &at);
        let value = integer(&row[c_value], &at);
        let code = status_bit(name(&row[c_name]), &at);
        assert_eq!(
            value,
            u64::from(code),
            "{at}: the doc says {value}, rehab_hal::msg::status::{} is {code}",
            name(&row[c_name])
        );
        assert!(bit < 32, "{at}: bit {bit} does not fit a u32");
        assert_eq!(value, 1u64 << bit, "{at}: value {value} is not bit {bit}");
        assert_eq!(union & code, 0, "{at}: the bit is listed twice");
        union |= code;
    }
    assert_eq!(
        union,
        status::ALL,
        "{}: the rows' bits are {union:#x}, rehab_hal::msg::status::ALL is {:#x}",
        t.heading,
        status::ALL
    );
}

/// A check of `validate_command`, as the doc names it.
#[derive(Clone, Debug, PartialEq)]
enum CommandRule {
    Mode,
    Control,
    Request,
    NonFinite,
    Range(String),
    Duplicate,
    OutOfOrder,
    Stale,
    Unsolicited,
}

const COMMAND_RANGES: [&str; 5] = [
    "position_rad",
    "velocity_rad_s",
    "kp_nm_rad",
    "kd_nm_s_rad",
    "feedforward_nm",
];

fn command_rule(cell: &str, at: &str) -> CommandRule {
    match spans(cell).as_slice() {
        ["UnknownMode"] => CommandRule::Mode,
        ["UnknownControl"] => CommandRule::Control,
        ["UnknownRequest"] => CommandRule::Request,
        ["NonFinite"] => CommandRule::NonFinite,
        ["OutOfRange", field] if COMMAND_RANGES.contains(field) => {
            CommandRule::Range((*field).to_string())
        }
        ["Duplicate"] => CommandRule::Duplicate,
        ["OutOfOrder"] => CommandRule::OutOfOrder,
        ["Stale"] => CommandRule::Stale,
        ["Unsolicited"] => CommandRule::Unsolicited,
        other => panic!("{at}: `{cell}` names no check of validate_command ({other:?})"),
    }
}

fn command_rule_of(e: &MessageError) -> CommandRule {
    match e {
        MessageError::UnknownMode { .. } => CommandRule::Mode,
        MessageError::UnknownControl { .. } => CommandRule::Control,
        MessageError::UnknownRequest { .. } => CommandRule::Request,
        MessageError::NonFinite { .. } => CommandRule::NonFinite,
        MessageError::OutOfRange { field, .. } => CommandRule::Range((*field).to_string()),
        MessageError::Duplicate { .. } => CommandRule::Duplicate,
        MessageError::OutOfOrder { .. } => CommandRule::OutOfOrder,
        MessageError::Stale { .. } => CommandRule::Stale,
        MessageError::Unsolicited { .. } => CommandRule::Unsolicited,
    }
}

/// The `RejectCounters` field a refusal is counted in.
fn counter_of(e: &MessageError) -> &'static str {
    let mut n = RejectCounters::default();
    n.record(e);
    match (
        n.non_finite,
        n.out_of_range,
        n.duplicate,
        n.out_of_order,
        n.late,
    ) {
        (1, 0, 0, 0, 0) => "non_finite",
        (0, 1, 0, 0, 0) => "out_of_range",
        (0, 0, 1, 0, 0) => "duplicate",
        (0, 0, 0, 1, 0) => "out_of_order",
        (0, 0, 0, 0, 1) => "late",
        other => panic!("RejectCounters::record counted {e:?} as {other:?}"),
    }
}

/// A valid PD command: targets mid-range, device gains.
fn base_command(limits: &CommandLimits) -> JointCommand {
    let mut q = [0.0; JOINTS];
    for (j, qj) in q.iter_mut().enumerate() {
        *qj = 0.5 * (limits.position_min_rad[j] + limits.position_max_rad[j]);
    }
    JointCommand::pd(0, q, [0.0; JOINTS], DEVICE_KP, DEVICE_KD, [0.0; JOINTS])
}

/// Breaks the field checks in `c` (the sequence checks: [`command_sequence`]).
fn break_command(rule: &CommandRule, c: &mut JointCommand, limits: &CommandLimits) {
    match rule {
        CommandRule::Mode => c.mode = 9,
        CommandRule::Control => c.control = 7,
        CommandRule::Request => c.request = 1 << 5,
        CommandRule::NonFinite => c.kd_nm_s_rad[JOINTS - 1] = f64::NAN,
        CommandRule::Range(field) => match field.as_str() {
            "position_rad" => c.position_rad[0] = limits.position_max_rad[0] + 0.1,
            "velocity_rad_s" => c.velocity_rad_s[0] = 2.0 * limits.velocity_max_rad_s[0],
            "kp_nm_rad" => c.kp_nm_rad[0] = -1.0,
            "kd_nm_s_rad" => c.kd_nm_s_rad[0] = -1.0,
            "feedforward_nm" => c.feedforward_nm[0] = 3.0 * limits.effort_nm[0],
            other => panic!("no way to break the range of `{other}`"),
        },
        CommandRule::Duplicate
        | CommandRule::OutOfOrder
        | CommandRule::Stale
        | CommandRule::Unsolicited => {}
    }
}

/// `(last accepted command, latest published state, state answered)`
/// breaking the sequence checks among `rules`.
fn command_sequence(rules: &[&CommandRule]) -> (Option<u64>, u64, u64) {
    let has = |r: CommandRule| rules.contains(&&r);
    let (dup, ooo) = (has(CommandRule::Duplicate), has(CommandRule::OutOfOrder));
    let (stale, unsolicited) = (has(CommandRule::Stale), has(CommandRule::Unsolicited));
    match (dup, ooo, stale, unsolicited) {
        (false, false, false, false) => (None, 5, 5),
        (true, false, false, false) => (Some(5), 5, 5),
        (false, true, false, false) => (Some(5), 4, 4),
        (false, false, true, false) => (None, 6, 5),
        (false, false, false, true) => (None, 4, 5),
        (true, false, true, false) => (Some(5), 6, 5),
        (true, false, false, true) => (Some(5), 4, 5),
        (false, true, true, false) => (Some(5), 6, 4),
        (false, true, false, true) => (Some(5), 3, 4),
        _ => panic!("the sequence checks {rules:?} cannot all fail at once"),
    }
}

fn compatible_commands(a: &CommandRule, b: &CommandRule) -> bool {
    use CommandRule::{Duplicate, OutOfOrder, Stale, Unsolicited};
    let pair = |x: &CommandRule, y: &CommandRule| (a == x && b == y) || (a == y && b == x);
    a != b && !pair(&Duplicate, &OutOfOrder) && !pair(&Stale, &Unsolicited)
}

fn check_command(
    rules: &[&CommandRule],
    mode: Option<Mode>,
    control: Option<ControlKind>,
    limits: &CommandLimits,
) -> Result<(), MessageError> {
    let mut c = base_command(limits);
    if let Some(m) = mode {
        c.mode = m.code();
    }
    if let Some(k) = control {
        c.control = k.code();
    }
    for rule in rules {
        break_command(rule, &mut c, limits);
    }
    let (accepted, latest, answers) = command_sequence(rules);
    let mut sequence = SequenceCheck::new();
    if let Some(a) = accepted {
        sequence
            .accept(a)
            .expect("a fresh SequenceCheck accepts its first number");
    }
    c.state_sequence = answers;
    validate_command(&c, latest, limits, &mut sequence).map(|_| ())
}

#[test]
fn command_validation_runs_in_the_documented_order_and_scope() {
    let t = table(&doc(), "### Command validation, in order");
    let (c_index, c_applies, c_refused, c_counted) = (
        t.column("#"),
        t.column("applies to"),
        t.column("refused as"),
        t.column("counted as"),
    );
    let limits = device_limits(&model());
    assert!(
        check_command(&[], None, None, &limits).is_ok(),
        "the valid command of this test is refused"
    );
    let mut rules = Vec::new();
    for (k, row) in t.rows.iter().enumerate() {
        let at = t.at(k);
        assert_eq!(
            integer(&row[c_index], &at),
            k as u64 + 1,
            "{at}: row number"
        );
        let rule = command_rule(&row[c_refused], &at);
        let pd_only = row[c_applies].starts_with("`Pd` only");
        assert!(
            pd_only || row[c_applies] == "every command",
            "{at}: `applies to` is neither `every command` nor `Pd` only"
        );
        // The check alone: its refusal and its counter.
        let alone = check_command(&[&rule], None, None, &limits);
        let Err(e) = alone else {
            panic!("{at}: breaking `{rule:?}` alone is accepted");
        };
        assert_eq!(
            command_rule_of(&e),
            rule,
            "{at}: breaking it alone gives {e:?}"
        );
        assert_eq!(
            name(&row[c_counted]),
            counter_of(&e),
            "{at}: RejectCounters::record counts {e:?} elsewhere"
        );
        // Its scope.
        if pd_only {
            let torque = check_command(
                &[&rule],
                Some(Mode::Run),
                Some(ControlKind::Torque),
                &limits,
            );
            assert!(
                torque.is_ok(),
                "{at}: `Pd` only, yet a `Torque` command breaking it gives {torque:?}"
            );
            let damp = check_command(&[&rule], Some(Mode::Damp), Some(ControlKind::Pd), &limits);
            assert!(
                matches!(&damp, Err(e) if command_rule_of(e) == rule),
                "{at}: a `Damp` command with `control` = `Pd` breaking it gives {damp:?}"
            );
        } else {
            for mode in [Mode::Run, Mode::Damp, Mode::Hold, Mode::Stop] {
                let got = check_command(&[&rule], Some(mode), Some(ControlKind::Torque), &limits);
                assert!(
                    matches!(&got, Err(e) if command_rule_of(e) == rule),
                    "{at}: every command, yet a {mode:?} `Torque` command breaking it gives {got:?}"
                );
            }
        }
        assert!(!rules.contains(&rule), "{at}: `{rule:?}` is listed twice");
        rules.push(rule);
    }
    let mut expected = vec![
        CommandRule::Mode,
        CommandRule::Control,
        CommandRule::Request,
        CommandRule::NonFinite,
        CommandRule::Duplicate,
        CommandRule::OutOfOrder,
        CommandRule::Stale,
        CommandRule::Unsolicited,
    ];
    expected.extend(
        COMMAND_RANGES
            .iter()
            .map(|f| CommandRule::Range((*f).to_string())),
    );
    for rule in &expected {
        assert!(
            rules.contains(rule),
            "{}: the check `{rule:?}` of validate_command is missing",
            t.heading
        );
    }
    // The order: with two checks broken, the earlier row's refusal wins.
    for i in 0..rules.len() {
        for j in i + 1..rules.len() {
            if !compatible_commands(&rules[i], &rules[j]) {
                continue;
            }
            let got = check_command(&[&rules[i], &rules[j]], None, None, &limits);
            assert!(
                matches!(&got, Err(e) if command_rule_of(e) == rules[i]),
                "{}: row {} (`{:?}`) comes before row {} (`{:?}`), but with both broken \
                 validate_command gives {got:?}",
                t.heading,
                i + 1,
                rules[i],
                j + 1,
                rules[j]
            );
        }
    }
}

/// A check of `validate_state`, as the doc names it.
#[derive(Clone, Debug, PartialEq)]
enum StateRule {
    NonFinite,
    NonFiniteCop,
    Range(String),
    Duplicate,
    OutOfOrder,
}

const STATE_RANGES: [&str; 6] = [
    "position_rad",
    "velocity_rad_s",
    "foot_force_n",
    "imu_quaternion_wxyz",
    "status",
    "sequence",
];

fn state_rule(cell: &str, at: &str) -> StateRule {
    match spans(cell).as_slice() {
        ["NonFinite"] => StateRule::NonFinite,
        ["NonFinite", "foot_cop_m"] => StateRule::NonFiniteCop,
        ["OutOfRange", field] if STATE_RANGES.contains(field) => {
            StateRule::Range((*field).to_string())
        }
        ["Duplicate"] => StateRule::Duplicate,
        ["OutOfOrder"] => StateRule::OutOfOrder,
        other => panic!("{at}: `{cell}` names no check of validate_state ({other:?})"),
    }
}

fn state_rule_of(e: &MessageError) -> StateRule {
    match e {
        MessageError::NonFinite {
            field: "foot_cop_m",
        } => StateRule::NonFiniteCop,
        MessageError::NonFinite { .. } => StateRule::NonFinite,
        MessageError::OutOfRange { field, .. } => StateRule::Range((*field).to_string()),
        MessageError::Duplicate { .. } => StateRule::Duplicate,
        MessageError::OutOfOrder { .. } => StateRule::OutOfOrder,
        other => panic!("validate_state refused a state with a command's error: {other:?}"),
    }
}

/// A valid state: the left foot loaded, the right one unloaded with NaN CoP.
fn base_state() -> JointState {
    JointState {
        sequence: 5,
        foot_force_n: [700.0, 0.0],
        foot_cop_m: [[0.1, 0.1], [f64::NAN, f64::NAN]],
        ..JointState::default()
    }
}

fn break_state(rule: &StateRule, s: &mut JointState) {
    match rule {
        StateRule::NonFinite => s.torque_nm[0] = f64::NAN,
        StateRule::NonFiniteCop => s.foot_cop_m[0][0] = f64::NAN,
        StateRule::Range(field) => match field.as_str() {
            "position_rad" => s.position_rad[0] = 7.0,
            "velocity_rad_s" => s.velocity_rad_s[0] = 200.0,
            "foot_force_n" => s.foot_force_n[1] = -1.0,
            "imu_quaternion_wxyz" => s.imu_quaternion_wxyz = [0.5, 0.0, 0.0, 0.0],
            "status" => s.status = status::ALL + 1,
            // Set by `state_sequence`.
            "sequence" => {}
            other => panic!("no way to break the range of `{other}`"),
        },
        StateRule::Duplicate | StateRule::OutOfOrder => {}
    }
}

/// `(last accepted state, sequence)` breaking the sequence checks among `rules`.
fn state_sequence(rules: &[&StateRule]) -> (Option<u64>, u64) {
    let has = |r: StateRule| rules.contains(&&r);
    let zero = has(StateRule::Range("sequence".into()));
    match (zero, has(StateRule::Duplicate), has(StateRule::OutOfOrder)) {
        (false, false, false) => (None, 5),
        (true, false, false) => (None, 0),
        (false, true, false) => (Some(5), 5),
        (false, false, true) => (Some(5), 4),
        (true, true, false) => (Some(0), 0),
        (true, false, true) => (Some(5), 0),
        _ => panic!("the sequence checks {rules:?} cannot all fail at once"),
    }
}

fn check_state(rules: &[&StateRule], edit: impl Fn(&mut JointState)) -> Result<(), MessageError> {
    let mut s = base_state();
    for rule in rules {
        break_state(rule, &mut s);
    }
    edit(&mut s);
    let (accepted, sequence_number) = state_sequence(rules);
    let mut sequence = SequenceCheck::new();
    if let Some(a) = accepted {
        sequence
            .accept(a)
            .expect("a fresh SequenceCheck accepts its first number");
    }
    s.sequence = sequence_number;
    validate_state(&s, &mut sequence)
}

/// The limit of a row, checked at the boundary: the limit itself passes,
/// a value beyond it by a relative `REL` is refused by the row's check.
fn check_state_limit(rule: &StateRule, limit: f64, at: &str) {
    let field = match rule {
        StateRule::Range(f) => f.as_str(),
        other => panic!("{at}: a limit for `{other:?}`, which has none"),
    };
    let beyond = |got: Result<(), MessageError>, what: &str| {
        assert!(
            matches!(&got, Err(e) if state_rule_of(e) == *rule),
            "{at}: {what} should be refused by this row, validate_state gives {got:?}"
        );
    };
    let within = |got: Result<(), MessageError>, what: &str| {
        assert!(
            got.is_ok(),
            "{at}: {what} should pass, validate_state gives {got:?}"
        );
    };
    match field {
        "position_rad" => {
            within(check_state(&[], |s| s.position_rad[0] = limit), "the limit");
            within(
                check_state(&[], |s| s.position_rad[0] = -limit),
                "minus the limit",
            );
            beyond(
                check_state(&[], |s| s.position_rad[0] = limit * (1.0 + REL)),
                "just beyond the limit",
            );
        }
        "velocity_rad_s" => {
            within(
                check_state(&[], |s| s.velocity_rad_s[0] = limit),
                "the limit",
            );
            within(
                check_state(&[], |s| s.velocity_rad_s[0] = -limit),
                "minus the limit",
            );
            beyond(
                check_state(&[], |s| s.velocity_rad_s[0] = -limit * (1.0 + REL)),
                "just beyond minus the limit",
            );
        }
        "foot_force_n" => {
            within(check_state(&[], |s| s.foot_force_n[1] = limit), "the limit");
            beyond(
                check_state(&[], |s| s.foot_force_n[1] = limit - REL),
                "just below the limit",
            );
        }
        "imu_quaternion_wxyz" => {
            within(
                check_state(&[], |s| {
                    s.imu_quaternion_wxyz[0] = 1.0 + limit * (1.0 - REL)
                }),
                "a norm just inside 1 + limit",
            );
            within(
                check_state(&[], |s| {
                    s.imu_quaternion_wxyz[0] = 1.0 - limit * (1.0 - REL)
                }),
                "a norm just inside 1 - limit",
            );
            beyond(
                check_state(&[], |s| {
                    s.imu_quaternion_wxyz[0] = 1.0 + limit * (1.0 + REL)
                }),
                "a norm just beyond 1 + limit",
            );
        }
        "status" => {
            assert_exact(limit, f64::from(status::ALL), &format!("{at}: status::ALL"));
            within(check_state(&[], |s| s.status = status::ALL), "status::ALL");
            beyond(
                check_state(&[], |s| s.status = status::ALL + 1),
                "the bit above status::ALL",
            );
        }
        other => panic!("{at}: a limit for `{other}`, which has none"),
    }
}

#[test]
fn state_validation_runs_in_the_documented_order_with_its_limits() {
    let t = table(&doc(), "### State validation, in order");
    let (c_index, c_limit, c_refused, c_counted) = (
        t.column("#"),
        t.column("limit"),
        t.column("refused as"),
        t.column("counted as"),
    );
    assert!(
        check_state(&[], |_| {}).is_ok(),
        "the valid state of this test is refused"
    );
    let mut rules = Vec::new();
    for (k, row) in t.rows.iter().enumerate() {
        let at = t.at(k);
        assert_eq!(
            integer(&row[c_index], &at),
            k as u64 + 1,
            "{at}: row number"
        );
        let rule = state_rule(&row[c_refused], &at);
        let alone = check_state(&[&rule], |_| {});
        let Err(e) = alone else {
            panic!("{at}: breaking `{rule:?}` alone is accepted");
        };
        assert_eq!(
            state_rule_of(&e),
            rule,
            "{at}: breaking it alone gives {e:?}"
        );
        assert_eq!(
            name(&row[c_counted]),
            counter_of(&e),
            "{at}: RejectCounters::record counts {e:?} elsewhere"
        );
        let needs_limit = matches!(&rule, StateRule::Range(f) if f != "sequence");
        match optional_number(&row[c_limit], &at) {
            Some(limit) => check_state_limit(&rule, limit, &at),
            None => assert!(
                !needs_limit,
                "{at}: the check has a limit, the doc gives none"
            ),
        }
        assert!(!rules.contains(&rule), "{at}: `{rule:?}` is listed twice");
        rules.push(rule);
    }
    let mut expected = vec![
        StateRule::NonFinite,
        StateRule::NonFiniteCop,
        StateRule::Duplicate,
        StateRule::OutOfOrder,
    ];
    expected.extend(
        STATE_RANGES
            .iter()
            .map(|f| StateRule::Range((*f).to_string())),
    );
    for rule in &expected {
        assert!(
            rules.contains(rule),
            "{}: the check `{rule:?}` of validate_state is missing",
            t.heading
        );
    }
    let exclusive = |a: &StateRule, b: &StateRule| {
        let pair = [StateRule::Duplicate, StateRule::OutOfOrder];
        pair.contains(a) && pair.contains(b)
    };
    for i in 0..rules.len() {
        for j in i + 1..rules.len() {
            if exclusive(&rules[i], &rules[j]) {
                continue;
            }
            let got = check_state(&[&rules[i], &rules[j]], |_| {});
            assert!(
                matches!(&got, Err(e) if state_rule_of(e) == rules[i]),
                "{}: row {} (`{:?}`) comes before row {} (`{:?}`), but with both broken \
                 validate_state gives {got:?}",
                t.heading,
                i + 1,
                rules[i],
                j + 1,
                rules[j]
            );
        }
    }
}

/// A `pub const NAME: f64 = ...;` of the simulator's plant state
/// (`rehab-sim` is not a dependency of this crate: its source is read).
fn sim_constant(name: &str) -> f64 {
    let path = root().join("crates/rehab-sim/src/rapier/state.rs");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let prefix = format!("pub const {name}: f64 =");
    let line = text
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with(&prefix))
        .unwrap_or_else(|| panic!("{}: no `{prefix} ...;`", path.display()));
    let expr = line[prefix.len()..].trim().trim_end_matches(';').trim();
    if let Ok(v) = expr.parse::<f64>() {
        return v;
    }
    use core::f64::consts as c;
    match expr.rsplit("::").next().unwrap_or(expr) {
        "PI" => c::PI,
        "TAU" => c::TAU,
        "FRAC_PI_2" => c::FRAC_PI_2,
        "FRAC_PI_3" => c::FRAC_PI_3,
        "FRAC_PI_4" => c::FRAC_PI_4,
        "FRAC_PI_6" => c::FRAC_PI_6,
        "FRAC_PI_8" => c::FRAC_PI_8,
        _ => panic!(
            "{}: cannot evaluate `{name} = {expr}`; teach sim_constant in \
             crates/rehab-hal/tests/hardware_doc.rs",
            path.display()
        ),
    }
}

#[test]
fn fall_thresholds_are_the_plant_and_executive_constants() {
    let t = table(&doc(), "### Fall tests");
    let (c_threshold, c_item) = (t.column("threshold"), t.column("Rust item"));
    let limits = FallLimits::default();
    let mut seen = Vec::new();
    for (k, row) in t.rows.iter().enumerate() {
        let at = t.at(k);
        let item = name(&row[c_item]);
        let threshold = optional_number(&row[c_threshold], &at);
        let code = match item {
            "rehab_sim::rapier::FALL_TILT_RAD" => Some(sim_constant("FALL_TILT_RAD")),
            "rehab_sim::rapier::FALL_PELVIS_HEIGHT_M" => Some(sim_constant("FALL_PELVIS_HEIGHT_M")),
            "rehab_hal::exec::FallLimits::default().max_tilt_rad" => Some(limits.max_tilt_rad),
            "rehab_hal::exec::FallLimits::default().min_com_height_m" => {
                Some(limits.min_com_height_m)
            }
            "rehab_hal::exec::detect_fall" => {
                let fallen = JointState {
                    status: status::FALLEN,
                    ..base_state()
                };
                assert!(
                    detect_fall(&model(), &fallen, &limits).is_some(),
                    "{at}: detect_fall ignores the plant's FALLEN bit"
                );
                None
            }
            other => panic!("{at}: `{other}` is no fall threshold this test knows"),
        };
        match (threshold, code) {
            (Some(doc), Some(code)) => assert_close(doc, code, &format!("{at}: {item}")),
            (None, None) => {}
            (doc, code) => panic!("{at}: threshold {doc:?} in the doc, {code:?} in the code"),
        }
        seen.push(item.to_string());
    }
    for item in [
        "rehab_sim::rapier::FALL_TILT_RAD",
        "rehab_sim::rapier::FALL_PELVIS_HEIGHT_M",
        "rehab_hal::exec::detect_fall",
        "rehab_hal::exec::FallLimits::default().max_tilt_rad",
        "rehab_hal::exec::FallLimits::default().min_com_height_m",
    ] {
        assert!(
            seen.iter().any(|s| s == item),
            "{}: no row for `{item}`",
            t.heading
        );
    }
}

#[test]
fn standing_posture_inputs_are_the_core_constants() {
    let t = table(&doc(), "### Standing posture");
    let (c_value, c_item) = (t.column("value (m)"), t.column("Rust item"));
    let mut seen = 0;
    for (k, row) in t.rows.iter().enumerate() {
        let at = t.at(k);
        let value = number(&row[c_value], &at);
        let code = match name(&row[c_item]) {
            "rehab_core::kinematics::STANDING_PELVIS_LOWERING_M" => STANDING_PELVIS_LOWERING_M,
            "rehab_core::kinematics::STANDING_PELVIS_FORWARD_M" => STANDING_PELVIS_FORWARD_M,
            other => panic!("{at}: `{other}` is no input of the standing posture"),
        };
        assert_exact(value, code, &format!("{at}: {}", name(&row[c_item])));
        seen += 1;
    }
    assert_eq!(seen, 2, "{}: the two inputs, once each", t.heading);
}

#[test]
fn staggered_stance_is_the_committed_gaits() {
    let t = table(&doc(), "### Staggered stance");
    let (c_index, c_joint, c_value) = (t.column("#"), t.column("joint"), t.column("value"));
    let gait = gait();
    let stance = gait
        .staggered_stance()
        .expect("assets/gait/nominal.csv has no double support");
    let sample = gait
        .samples
        .iter()
        .filter(|s| s.phase == GaitPhase::Double)
        .find(|s| mirror_configuration(&s.q) == stance.q_rad)
        .expect("the staggered stance is the mirror of no double-support sample");
    let mut joints = [false; JOINTS];
    let mut others = Vec::new();
    for (k, row) in t.rows.iter().enumerate() {
        let at = t.at(k);
        let value = number(&row[c_value], &at);
        let joint = name(&row[c_joint]);
        if let Some(j) = JOINT_NAMES.iter().position(|n| *n == joint) {
            assert_eq!(integer(&row[c_index], &at), j as u64, "{at}: joint index");
            assert_exact(
                value,
                stance.q_rad[j],
                &format!("{at}: staggered_stance().q_rad[{j}]"),
            );
            assert!(!joints[j], "{at}: the joint is listed twice");
            joints[j] = true;
            continue;
        }
        let (code, what) = match joint {
            "pelvis x (m)" => (stance.pelvis_xy_m[0], "staggered_stance().pelvis_xy_m[0]"),
            "pelvis y (m)" => (stance.pelvis_xy_m[1], "staggered_stance().pelvis_xy_m[1]"),
            "pelvis pitch (rad)" => (
                stance.pelvis_pitch_rad,
                "staggered_stance().pelvis_pitch_rad",
            ),
            "gait sample time (s)" => (sample.t_s, "the stance's gait sample t_s"),
            other => panic!("{at}: `{other}` is no figure of the staggered stance"),
        };
        assert_close(value, code, &format!("{at}: {what}"));
        assert!(!others.contains(&joint), "{at}: listed twice");
        others.push(joint);
    }
    assert!(
        joints.iter().all(|j| *j),
        "{}: a joint is missing",
        t.heading
    );
    assert_eq!(
        others.len(),
        4,
        "{}: the pelvis x, y, pitch and the sample time",
        t.heading
    );
}

#[test]
fn walk_frame_figures_are_the_schedule_and_the_stance() {
    let t = table(&doc(), "### Walk frame figures");
    let (c_x, c_y, c_from) = (t.column("x (m)"), t.column("y (m)"), t.column("from"));
    let gait = gait();
    let cycle = periodic_cycle(&gait.params)
        .unwrap_or_else(|e| panic!("the committed gait's LIP cycle: {e}"));
    let schedule = WalkSchedule::staggered(&cycle, 10)
        .unwrap_or_else(|e| panic!("the staggered schedule of the committed gait: {e}"));
    let footsteps = schedule.footsteps();
    let stance = gait
        .staggered_stance()
        .expect("assets/gait/nominal.csv has no double support");
    let sample = gait
        .samples
        .iter()
        .filter(|s| s.phase == GaitPhase::Double)
        .find(|s| mirror_configuration(&s.q) == stance.q_rad)
        .expect("the staggered stance is the mirror of no double-support sample");
    let o = gait.params.cop_origin_x_m;
    // Mirrored: the gait's right (rear) foot is the stance's left one.
    let left_sole = [sample.feet_m[1][0] + o, -sample.feet_m[1][1]];
    let right_sole = [sample.feet_m[0][0] + o, -sample.feet_m[0][1]];
    let mut seen = Vec::new();
    for (k, row) in t.rows.iter().enumerate() {
        let at = t.at(k);
        let from = &row[c_from];
        let (code, what) = if from.contains("`WalkSchedule::footsteps()[0]`") {
            (footsteps[0], "WalkSchedule::staggered(..).footsteps()[0]")
        } else if from.contains("`WalkSchedule::footsteps()[1]`") {
            (footsteps[1], "WalkSchedule::staggered(..).footsteps()[1]")
        } else if from.contains("`feet_m[1]` mirrored") {
            (
                left_sole,
                "the stance sample's feet_m[1] mirrored, x + cop_origin_x_m",
            )
        } else if from.contains("`feet_m[0]` mirrored") {
            (
                right_sole,
                "the stance sample's feet_m[0] mirrored, x + cop_origin_x_m",
            )
        } else {
            panic!("{at}: `{from}` is no figure this test knows");
        };
        assert_close(
            number(&row[c_x], &at),
            code[0],
            &format!("{at}: x of {what}"),
        );
        assert_close(
            number(&row[c_y], &at),
            code[1],
            &format!("{at}: y of {what}"),
        );
        assert!(!seen.contains(&what), "{at}: listed twice");
        seen.push(what);
    }
    assert_eq!(seen.len(), 4, "{}: two footsteps and two soles", t.heading);
}
