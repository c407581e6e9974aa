//! `teleop`: Newton & Xu's Table 3 with simulated operators — five subjects time the four-mark
//! beam task under PID and under PID + NN (a teleoperated training period, pressing, before
//! each PID + NN block), beside the paper's five subjects; and the same with a shorter
//! training period.

use neuromotor_teleop::{run_subject, subjects, Arm, Mode, Protocol, SessionConfig, SubjectResult};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::context::{Context, Outcome};
use crate::report::{Better, Block, Cell, Claim, Figure, Report, Section, Series, Style, Table};
use crate::Result;

/// Registry name.
pub const NAME: &str = "teleop";
/// Registry title.
pub const TITLE: &str =
    "Newton & Xu, Table 3: teleoperated learning — simulated operators time the beam task under \
        PID and PID + NN";

/// Table 3: average task completion times (s) under PID and PID/NN, subjects 1–5.
pub const PAPER_TABLE3: [(f64, f64); 5] =
    [(31.2, 25.0), (27.5, 24.2), (32.2, 28.2), (34.6, 30.0), (26.1, 21.6)];

/// The settling pause Newton & Xu saw after each move under PID, s.
pub const PAPER_PAUSE: (f64, f64) = (0.25, 1.0);

/// The shorter training period shown beside the default, s.
pub const SHORT_TRAINING: f64 = 60.0;

/// How much longer every hand movement of the "slower hands" run is, s: enough that the PID
/// task times come near Table 3's PID row (set on other subjects than the report's, looking
/// at the PID times only).
pub const SLOWER_HANDS: f64 = 0.8;

/// Everything the experiment measured.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TeleopResults {
    /// The protocol of the main run.
    pub protocol: Protocol,
    /// The session's settings.
    pub session: SessionConfig,
    /// Each subject under the main protocol.
    pub subjects: Vec<SubjectResult>,
    /// Each subject with the shorter training period.
    pub short: Vec<SubjectResult>,
    /// The shorter training period, s.
    pub short_training: f64,
    /// The same subjects with slower hands ([`SLOWER_HANDS`]), main protocol.
    pub slow: Vec<SubjectResult>,
    /// The same subjects and protocol with the hand's targets delayed on their way to the arm
    /// (Newton & Xu §5.1): (delay s, each subject). The main run is the zero delay.
    #[serde(default)]
    pub delayed: Vec<(f64, Vec<SubjectResult>)>,
}

/// The transmission delays of the delayed runs, s (the main run is 0): the paper's loop
/// delay, and two longer.
pub const DELAYS: [f64; 3] = [0.05, 0.2, 1.0];

/// Runs both protocols for five simulated subjects (subjects in parallel; each its own seed).
///
/// # Errors
/// From the sessions.
pub fn run(ctx: &Context<'_>) -> Result<TeleopResults> {
    let protocol = ctx.scale.pick(
        Protocol::default(),
        Protocol { runs_per_block: 1, training: 10.0, ..Protocol::default() },
    );
    let short_training = ctx.scale.pick(SHORT_TRAINING, 5.0);
    let count = ctx.scale.pick(5, 2);
    let session = SessionConfig { seed: ctx.seed, ..SessionConfig::default() };
    let people = subjects(count, ctx.seed);
    let slow_people: Vec<_> = people.iter().map(|s| s.slower(SLOWER_HANDS)).collect();
    ctx.progress.stage("teleop: simulated subjects", (3 + DELAYS.len()) as u64 * count as u64);
    let go_with = |session: SessionConfig,
                   p: Protocol,
                   people: &[neuromotor_teleop::Subject]|
     -> Result<Vec<SubjectResult>> {
        people
            .par_iter()
            .map(|s| {
                let r = run_subject(Arm::builtin("sm2")?, session, s, &p)?;
                ctx.progress.advance(1);
                Ok(r)
            })
            .collect()
    };
    let go = |p: Protocol, people: &[neuromotor_teleop::Subject]| go_with(session, p, people);
    let main = go(protocol, &people)?;
    let short = go(Protocol { training: short_training, ..protocol }, &people)?;
    let slow = go(protocol, &slow_people)?;
    let delayed = DELAYS
        .iter()
        .map(|&d| Ok((d, go_with(SessionConfig { delay: d, ..session }, protocol, &people)?)))
        .collect::<Result<Vec<_>>>()?;
    Ok(TeleopResults { protocol, session, subjects: main, short, short_training, slow, delayed })
}

fn improvement(pid: f64, nn: f64) -> f64 {
    100.0 * (pid - nn) / pid
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n.max(1) as f64
}

/// A subject's mean task time under PID.
fn pid(s: &SubjectResult) -> f64 {
    s.mean_time(Mode::Pid)
}

/// A subject's mean task time under PID + NN.
fn nn(s: &SubjectResult) -> f64 {
    s.mean_time(Mode::PidNn)
}

/// A subject's improvement, %.
fn imp(s: &SubjectResult) -> f64 {
    improvement(s.mean_time(Mode::Pid), s.mean_time(Mode::PidNn))
}

/// A subject's mean settling pause under PID.
fn pause_pid(s: &SubjectResult) -> f64 {
    s.mean_pause(Mode::Pid)
}

/// A subject's mean settling pause under PID + NN.
fn pause_nn(s: &SubjectResult) -> f64 {
    s.mean_pause(Mode::PidNn)
}

/// The mean of `f` over subjects.
fn m(f: &dyn Fn(&SubjectResult) -> f64, v: &[SubjectResult]) -> f64 {
    mean(v.iter().map(f))
}

/// Subjects faster under PID + NN.
fn faster(v: &[SubjectResult]) -> usize {
    v.iter().filter(|s| imp(s) > 0.0).count()
}

/// The paper's subjects' improvements, %.
fn paper_improvements() -> Vec<f64> {
    PAPER_TABLE3.iter().map(|(p, n)| improvement(*p, *n)).collect()
}

/// The paper's mean PID and PID + NN times, s.
fn paper_means() -> (f64, f64) {
    (mean(PAPER_TABLE3.iter().map(|p| p.0)), mean(PAPER_TABLE3.iter().map(|p| p.1)))
}

/// Every delay's subjects, the main run's first at 0.
fn by_delay(r: &TeleopResults) -> Vec<(f64, &[SubjectResult])> {
    std::iter::once((0.0, &r.subjects[..]))
        .chain(r.delayed.iter().map(|(d, v)| (*d, &v[..])))
        .collect()
}

/// The beam task under each transmission delay, PID and PID + NN.
fn delay_table(r: &TeleopResults) -> Table {
    let dt = r.session.dt;
    Table {
        name: "delay".into(),
        caption: "The beam task with the hand's targets delayed on their way to the arm (means \
                  over subjects)"
            .into(),
        columns: vec![
            "delay, ms".into(),
            "as run, ms (whole ticks)".into(),
            "PID, s".into(),
            "PID + NN, s".into(),
            "improvement (%)".into(),
            "pause PID, s".into(),
            "pause PID + NN, s".into(),
            "abandoned runs".into(),
        ],
        rows: by_delay(r)
            .into_iter()
            .map(|(d, v)| {
                vec![
                    Cell::Int((1000.0 * d).round() as i64),
                    Cell::Int((1000.0 * (d / dt).round() * dt).round() as i64),
                    Cell::Num(m(&pid, v), 3),
                    Cell::Num(m(&nn, v), 3),
                    Cell::Num(m(&imp, v), 3),
                    Cell::Num(m(&pause_pid, v), 3),
                    Cell::Num(m(&pause_nn, v), 3),
                    Cell::Int(v.iter().map(|s| s.abandoned as i64).sum()),
                ]
            })
            .collect(),
    }
}

/// What the delays do, decided by the runs.
pub fn delay_text(r: &TeleopResults) -> String {
    let rows = by_delay(r);
    let Some(&(dmax, worst)) = rows.last() else { return String::new() };
    let base = rows[0].1;
    let grows = rows.windows(2).all(|w| m(&pid, w[1].1) >= m(&pid, w[0].1));
    let holds: Vec<String> = rows
        .iter()
        .filter(|(_, v)| m(&imp, v) > 0.0)
        .map(|(d, _)| format!("{:.0}", 1000.0 * d))
        .collect();
    let pause = m(&pause_pid, worst) > m(&pause_pid, base);
    format!(
        "Newton & Xu's loop had a 50 ms delay, and they describe operators falling back on \
         \"move-and-wait\" under delay. Our simulated operators move and wait by construction \
         (each move starts once the arm is seen on the last mark); with the hand's targets \
         delayed, the PID time goes from {:.1} s at 0 to {:.1} s at {:.0} ms ({}), and the \
         settling pause per move from {:.2} s to {:.2} s ({}). PID + NN is faster than PID at \
         delays of {} ms{}.",
        m(&pid, base),
        m(&pid, worst),
        1000.0 * dmax,
        if grows { "growing with every step of delay" } else { "not growing with every step" },
        m(&pause_pid, base),
        m(&pause_pid, worst),
        if pause { "the waiting grows" } else { "the waiting does not grow" },
        if holds.is_empty() { "none of".to_string() } else { holds.join(", ") },
        if holds.len() == rows.len() { " — every delay tried" } else { "" },
    )
}

/// The report: Table 3 and what it says, then how the subjects are simulated.
pub fn report(r: &TeleopResults) -> Report {
    let text = verdict_text(r);
    Report {
        name: NAME.into(),
        title: TITLE.into(),
        summary: text.clone(),
        sections: vec![
            Section {
                heading: "Table 3: task completion times".into(),
                blocks: vec![
                    Block::Text(text),
                    Block::Table(table3(r)),
                    Block::Table(summary_table(r)),
                    Block::Figure(runs_figure(r)),
                ],
            },
            Section {
                heading: "§5.1: a delayed operator".into(),
                blocks: vec![Block::Text(delay_text(r)), Block::Table(delay_table(r))],
            },
            Section {
                heading: "How the subjects are simulated".into(),
                blocks: vec![
                    Block::Text(how_text(r)),
                    Block::Table(subjects_table(r)),
                    Block::Table(training_table(r)),
                    Block::Table(hands_table(r)),
                ],
            },
        ],
        claims: claims(r),
        key_figure: None,
    }
}

/// Newton & Xu's Section 5 claims for the front page: one per row of the summary table, the
/// mean improvement with the paper's number and ours.
pub fn claims(r: &TeleopResults) -> Vec<Claim> {
    let paper_mean = mean(paper_improvements().iter().copied());
    let ours_mean = m(&imp, &r.subjects);
    summary_table(r)
        .rows
        .iter()
        .filter_map(|row| match row.as_slice() {
            [result, paper, ours, shown] => {
                let holds = shown.display() == "yes";
                let c = Claim::stated(
                    "Newton & Xu, §5 (Table 3)",
                    result.display(),
                    paper.display(),
                    ours.display(),
                    holds,
                    "Table 3: task completion times",
                );
                let c = if result.display().starts_with("mean improvement") {
                    c.with_numbers(paper_mean, ours_mean, Better::Near)
                } else {
                    c
                };
                Some(c)
            }
            _ => None,
        })
        .collect()
}

/// Table 3: the paper's subjects beside ours, and the means.
fn table3(r: &TeleopResults) -> Table {
    let paper_imp = paper_improvements();
    let mut rows = Vec::new();
    for (k, s) in r.subjects.iter().enumerate() {
        let (pp, pn) =
            PAPER_TABLE3.get(k).copied().map_or((None, None), |(a, b)| (Some(a), Some(b)));
        let num = |v: Option<f64>, d: usize| v.map_or(Cell::Empty, |x| Cell::Num(x, d));
        let (tp, tn) = (s.mean_time(Mode::Pid), s.mean_time(Mode::PidNn));
        rows.push(vec![
            Cell::text(format!("{}", k + 1)),
            num(pp, 3),
            num(pn, 3),
            num(pp.zip(pn).map(|(a, b)| improvement(a, b)), 3),
            Cell::Num(tp, 3),
            Cell::Num(tn, 3),
            Cell::Num(improvement(tp, tn), 3),
            Cell::Num(s.mean_pause(Mode::Pid), 3),
            Cell::Num(s.mean_pause(Mode::PidNn), 3),
            Cell::Int(s.abandoned as i64),
        ]);
    }
    let (paper_pid, paper_nn) = paper_means();
    rows.push(vec![
        Cell::text("mean"),
        Cell::Num(paper_pid, 3),
        Cell::Num(paper_nn, 3),
        Cell::Num(mean(paper_imp.iter().copied()), 3),
        Cell::Num(m(&pid, &r.subjects), 3),
        Cell::Num(m(&nn, &r.subjects), 3),
        Cell::Num(m(&imp, &r.subjects), 3),
        Cell::Num(m(&pause_pid, &r.subjects), 3),
        Cell::Num(m(&pause_nn, &r.subjects), 3),
        Cell::Int(r.subjects.iter().map(|s| s.abandoned as i64).sum()),
    ]);
    Table {
        name: "table3".into(),
        caption: format!(
            "Average task completion times (s) under PID and PID + NN: the paper's five subjects \
                beside five simulated ones ({} runs per block, blocks PID, PID + NN, PID + NN, \
                PID; {:.0} s of teleoperated training, pressing, before each PID + NN block); ours \
                also give each move's mean settling pause",
            r.protocol.runs_per_block, r.protocol.training
        ),
        columns: [
            "subject",
            "paper PID, s",
            "paper PID/NN, s",
            "paper improvement (%)",
            "ours PID, s",
            "ours PID + NN, s",
            "ours improvement (%)",
            "ours pause PID, s",
            "ours pause PID + NN, s",
            "runs abandoned",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    }
}

/// The training period's length: the short period beside the protocol's.
fn training_table(r: &TeleopResults) -> Table {
    let training_row = |label: f64, v: &[SubjectResult]| {
        let share = mean(v.iter().filter_map(|s| s.network_share.last().copied()));
        let err0 = mean(v.iter().filter_map(|s| s.training_error.first().copied()));
        let err1 = mean(v.iter().filter_map(|s| s.training_error.last().copied()));
        vec![
            Cell::Num(label, 3),
            Cell::Num(m(&pid, v), 3),
            Cell::Num(m(&nn, v), 3),
            Cell::Num(m(&imp, v), 3),
            Cell::text(format!("{} of {}", faster(v), v.len())),
            Cell::Num(m(&pause_pid, v), 3),
            Cell::Num(m(&pause_nn, v), 3),
            Cell::Num(share, 3),
            Cell::Num(err0, 3),
            Cell::Num(err1, 3),
            Cell::Int(v.iter().filter(|s| s.diverged).count() as i64),
        ]
    };
    Table {
        name: "training".into(),
        caption: "The length of the teleoperated training period: the same subjects and protocol \
            with the shorter period (learning rate 0.01 at full pressure, the rate of the \
            Newton–Xu runs)"
            .into(),
        columns: [
            "training per block, s",
            "PID, s",
            "PID + NN, s",
            "improvement (%)",
            "subjects faster under PID + NN",
            "pause PID, s",
            "pause PID + NN, s",
            "network share of torque, end of training",
            "RMS tracking error, 1st training (rad)",
            "2nd training (rad)",
            "divergence guard tripped",
        ]
        .map(String::from)
        .to_vec(),
        rows: vec![
            training_row(r.short_training, &r.short),
            training_row(r.protocol.training, &r.subjects),
        ],
    }
}

/// The operators' hand speed: ours, ours with slower hands, beside the paper's means.
fn hands_table(r: &TeleopResults) -> Table {
    let paper_imp = paper_improvements();
    let (paper_pid, paper_nn) = paper_means();
    let hands_row = |label: &str, v: &[SubjectResult]| {
        vec![
            Cell::text(label),
            Cell::Num(m(&pid, v), 3),
            Cell::Num(m(&nn, v), 3),
            Cell::Num(m(&imp, v), 3),
            Cell::text(format!("{} of {}", faster(v), v.len())),
            Cell::Num(m(&pause_pid, v), 3),
            Cell::Num(m(&pause_nn, v), 3),
        ]
    };
    Table {
        name: "hands".into(),
        caption: format!(
            "How fast the operators' hands move: the same subjects and protocol, every hand \
                movement {SLOWER_HANDS} s longer — PID times near Table 3's PID row — beside the \
                paper's means"
        ),
        columns: [
            "subjects",
            "PID, s",
            "PID + NN, s",
            "improvement (%)",
            "faster under PID + NN",
            "pause PID, s",
            "pause PID + NN, s",
        ]
        .map(String::from)
        .to_vec(),
        rows: vec![
            vec![
                Cell::text("paper (Table 3)"),
                Cell::Num(paper_pid, 3),
                Cell::Num(paper_nn, 3),
                Cell::Num(mean(paper_imp.iter().copied()), 3),
                Cell::text("5 of 5"),
                Cell::text(format!("{}–{}", PAPER_PAUSE.0, PAPER_PAUSE.1)),
                Cell::Empty,
            ],
            hands_row("ours", &r.subjects),
            hands_row(&format!("ours, hands {SLOWER_HANDS} s slower"), &r.slow),
        ],
    }
}

/// What Table 3 and Section 5.2 say, and whether our subjects show it.
fn summary_table(r: &TeleopResults) -> Table {
    let paper_imp = paper_improvements();
    let all_pauses: Vec<f64> = r.subjects.iter().map(pause_pid).collect();
    let (pmin, pmax) = all_pauses
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let shrinks = r.subjects.iter().filter(|s| pause_nn(s) < pause_pid(s)).count();
    let n = r.subjects.len();
    let ours_imp = m(&imp, &r.subjects);
    let (imp_lo, imp_hi) = paper_imp
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let yes = |b: bool| Cell::text(if b { "yes" } else { "no" });
    Table {
        name: "summary".into(),
        caption: "What Table 3 and Section 5.2 say, and whether our simulated subjects show it"
            .into(),
        columns: ["result", "paper", "ours", "shown"].map(String::from).to_vec(),
        rows: vec![
            vec![
                Cell::text("every subject faster under PID + NN"),
                Cell::text("5 of 5"),
                Cell::text(format!("{} of {n}", faster(&r.subjects))),
                yes(faster(&r.subjects) == n),
            ],
            vec![
                Cell::text("mean improvement (%), within the paper's subjects' range"),
                Cell::text(format!(
                    "{:.1} ({imp_lo:.1}–{imp_hi:.1})",
                    mean(paper_imp.iter().copied())
                )),
                Cell::Num(ours_imp, 3),
                yes(ours_imp >= imp_lo && ours_imp <= imp_hi),
            ],
            vec![
                Cell::text("settling pause after a move under PID, s"),
                Cell::text(format!("{}–{}", PAPER_PAUSE.0, PAPER_PAUSE.1)),
                Cell::text(format!("{pmin:.2}–{pmax:.2} (subjects' means)")),
                yes(pmin >= PAPER_PAUSE.0 && pmax <= PAPER_PAUSE.1),
            ],
            vec![
                Cell::text("the pause shrinks under PID + NN"),
                Cell::text("observed"),
                Cell::text(format!("{shrinks} of {n} subjects")),
                yes(shrinks == n),
            ],
        ],
    }
}

/// The simulated subjects' parameters.
fn subjects_table(r: &TeleopResults) -> Table {
    Table {
        name: "subjects".into(),
        caption: "The simulated subjects (drawn from the run's seed)".into(),
        columns: [
            "subject",
            "reaction, s",
            "Fitts a, s",
            "Fitts b (s/bit)",
            "aiming noise (mm)",
            "still for, s",
        ]
        .map(String::from)
        .to_vec(),
        rows: r
            .subjects
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let p = &s.subject;
                vec![
                    Cell::Int(k as i64 + 1),
                    Cell::Num(p.reaction, 3),
                    Cell::Num(p.fitts_a, 3),
                    Cell::Num(p.fitts_b, 3),
                    Cell::Num(1e3 * p.aim_noise, 3),
                    Cell::Num(p.still_for, 3),
                ]
            })
            .collect(),
    }
}

/// Every run's task time.
fn runs_figure(r: &TeleopResults) -> Figure {
    Figure {
        name: "runs".into(),
        caption:
            "Task time of every run, in the order done (blocks of PID, PID + NN, PID + NN, PID)"
                .into(),
        x_label: "run".into(),
        y_label: "task time, s".into(),
        series: r
            .subjects
            .iter()
            .enumerate()
            .map(|(k, s)| Series {
                label: format!("subject {}", k + 1),
                style: Style::Line,
                points: s.runs.iter().enumerate().map(|(i, t)| ((i + 1) as f64, t.time)).collect(),
            })
            .collect(),
        ..Figure::default()
    }
}

/// Whether our subjects show the paper's speed-up, with the numbers behind it.
fn verdict_text(r: &TeleopResults) -> String {
    let paper_imp = paper_improvements();
    let (paper_pid, paper_nn) = paper_means();
    let n = r.subjects.len();
    let ours_imp = m(&imp, &r.subjects);
    let shrinks = r.subjects.iter().filter(|s| pause_nn(s) < pause_pid(s)).count();
    let verdict = if faster(&r.subjects) == n && shrinks == n {
        "As in Table 3, every simulated subject finishes faster under PID + NN, and the settling \
            pause after each move shrinks"
    } else if faster(&r.subjects) > n / 2 {
        "Most simulated subjects finish faster under PID + NN, not all"
    } else {
        "Our simulated subjects do not show the paper's speed-up"
    };
    format!(
        "{verdict}: mean task time {:.1} s under PID and {:.1} s under PID + NN, {:.1} % faster \
            (the paper's subjects: {:.1} and {:.1} s, {:.1} %); the mean settling pause falls from \
            {:.2} s to {:.2} s (the paper saw 0.25–1 s under PID). With {:.0} s of training \
            instead of {:.0}, the improvement is {:.1} % ({} of {n} subjects faster). With hands \
            {SLOWER_HANDS} s slower on every move, PID times come to {:.1} s and the improvement \
            to {:.1} % ({} of {n} faster){}.",
        m(&pid, &r.subjects),
        m(&nn, &r.subjects),
        ours_imp,
        paper_pid,
        paper_nn,
        mean(paper_imp.iter().copied()),
        m(&pause_pid, &r.subjects),
        m(&pause_nn, &r.subjects),
        r.short_training,
        r.protocol.training,
        m(&imp, &r.short),
        faster(&r.short),
        m(&pid, &r.slow),
        m(&imp, &r.slow),
        faster(&r.slow),
        if m(&imp, &r.slow) < ours_imp {
            ": the less of a run is spent waiting for the arm, the less the networks save"
        } else {
            ""
        },
    )
}

/// How the subjects are simulated.
fn how_text(r: &TeleopResults) -> String {
    format!(
        "Each simulated subject drives the SM²-like arm (25 Hz PID + per-joint networks, the \
            Newton–Xu set-up) through a Cartesian target and inverse kinematics, as the paper's \
            operators did with the Bird: it reacts after its reaction time, moves its hand to the \
            next mark in a minimum-jerk movement whose duration follows Fitts' law (with aiming \
            noise), then waits until it sees the arm on the mark (move-and-wait), correcting by \
            the offset it sees when the arm stops short. A touch is the tool within the 5 × 5 cm \
            mark (±2.5 cm in height) for 0.12 s; the settling pause of a move is the time from the \
            hand's target coming onto the mark to the touch. The order of the marks \
            (1→2→3→4→1→3→2→4→1) is ours: Fig. 12 is not in the text. Learning happens only in the \
            training periods (pressure 1, learning rate {} at full pressure); the timed runs press \
            nothing. The subjects' hands are slower than free pointing (table `subjects`), as \
            people pace a lagging arm; the same subjects with slower hands are run too (table \
            `hands`). The training period is 'brief' in the paper; {:.0} s here (with {:.0} s the \
            improvement is {:.1} %, table `training`).",
        r.session.max_learning_rate,
        r.protocol.training,
        r.short_training,
        m(&imp, &r.short)
    )
}

/// Runs the experiment and builds its outcome.
///
/// # Errors
/// As [`run`].
pub fn outcome(ctx: &Context<'_>) -> Result<Outcome> {
    let r = run(ctx)?;
    Ok(Outcome { report: report(&r), results: serde_json::to_value(&r)?, artifacts: vec![] })
}
