//! The example's tables: one per workload and size, every cell a median of interleaved
//! rounds with its spread; progress on stderr when it is a terminal.

use std::io::{IsTerminal as _, Write as _};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};

use super::cli::Args;
use super::data::Data;
use super::timing::{measure, paired, Opts, Stats, Summary};
use super::workloads::{Family, Spec, Stream};
use super::{cells, chosen, Cell, Kind, Rows};

/// Runs the tables of the selected workloads, family by family.
pub struct Runner {
    pub args: Args,
    bar: ProgressBar,
    start: Instant,
    summary: Vec<Line>,
}

/// One table in the closing summary: the detected backend's rows.
struct Line {
    key: &'static str,
    n: usize,
    /// Medians, M items/s: serial and parallel, back to back.
    ser: f64,
    par: f64,
    /// Parallel over serial, back to back and idle.
    ps: f64,
    ps_idle: f64,
    /// The lowest parallel over serial of any backend (back to back, idle), and whose.
    worst: (f64, f64, &'static str),
    /// The serial row's share of the 1-thread streaming reference.
    ser_stream: f64,
    /// The parallel row's share of the all-thread streaming reference.
    par_stream: f64,
    /// The fastest peer (any thread count): its name and M items/s.
    best_peer: (String, f64),
    /// The all-thread streaming reference over the 1-thread one.
    stream_scale: f64,
    /// The serial row over the baseline.
    x_base: f64,
}

impl Runner {
    pub fn new(args: Args) -> Runner {
        let tables = (args.workloads.len() * args.sizes.len()) as u64;
        // Drawn only on a terminal: a log gets no escape codes.
        let bar = if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(tables);
            let style = ProgressStyle::with_template(
                "[{elapsed_precise}] {bar:30} {pos}/{len} tables {msg}",
            )
            .expect("a valid template");
            bar.set_style(style);
            bar
        } else {
            ProgressBar::hidden()
        };
        Runner {
            args,
            bar,
            start: Instant::now(),
            summary: Vec::new(),
        }
    }

    /// The selected workloads of `family`, if any.
    pub fn selected(&self, family: Family) -> Vec<&'static Spec> {
        let w = self.args.workloads.iter().copied();
        w.filter(|s| s.family == family).collect()
    }

    /// Every table of `family`: each selected workload at each size.
    pub fn family(&mut self, family: Family) {
        for spec in self.selected(family) {
            for n in self.args.sizes.clone() {
                self.table(spec, n);
                self.bar.inc(1);
            }
        }
    }

    fn table(&mut self, spec: &'static Spec, n: usize) {
        let key = format!("{} N={}", spec.key, fmt_n(n));
        self.bar.set_message(format!("{key}: data"));
        let d = Data::new(n, spec.needs);
        let tables = self.tables();
        let rows = if tables { Rows::All } else { Rows::Lean };
        let mut cells = cells(spec, &d, true, rows);
        let mut opts = Opts::new(self.args.rounds);
        if self.args.full {
            // Single calls after a sleep vary most: average more of them per sample.
            opts.idle_calls = 16;
            opts.min_wall = std::time::Duration::from_secs(1);
        }
        let (bar, len) = (&self.bar, cells.len());
        let mut done = 0;
        let stats = measure(&mut cells, &opts, &mut |name| {
            done += 1;
            bar.set_message(format!("{key}: round {}, {name}", done / len + 1));
        });
        let line = bar.suspend(|| {
            let line = print_table(spec, n, &cells, &stats, self.args.tsv, tables);
            if let Some(note) = d.column_pages().filter(|_| tables) {
                println!("{note}");
            }
            line
        });
        self.summary.extend(line);
    }

    /// Whether every table is printed (`--full`, `--quick`) or the summary only.
    pub fn tables(&self) -> bool {
        self.args.full || self.args.quick
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
        println!();
        println!(
            "## Summary: {} (chosen), M items/s, medians of {} interleaved rounds, from the main thread",
            chosen().name(),
            self.args.rounds
        );
        println!(
            "ser / par: Engine::new().serial() / Engine::new() (parallel when the call pays); \
             x base: serial over the workload's baseline peer; best peer: the fastest other \
             crate's loop (any thread count); %1T / %2T: serial / parallel over the streaming \
             copy of the same bytes on 1 / {} threads; p/s: parallel over serial, the median of \
             the rounds' ratios (each round times both rows); p/s id: the same with 1 ms idle \
             before each call",
            rayon::current_num_threads()
        );
        println!(
            "{:<12} {:>6} {:>8} {:>8} {:>6} {:>6} {:>7}  {:<44} {:>5} {:>5}",
            "workload", "N", "ser", "par", "p/s", "p/s id", "x base", "best peer", "%1T", "%2T",
        );
        for l in &self.summary {
            println!(
                "{:<12} {:>6} {:>8} {:>8} {:>6.2} {:>6.2} {:>7.2}  {:<44} {:>4.0}% {:>4.0}%",
                l.key,
                fmt_n(l.n),
                fmt_rate(l.ser),
                fmt_rate(l.par),
                l.ps,
                l.ps_idle,
                l.x_base,
                format!("{} {}", fmt_rate(l.best_peer.1), l.best_peer.0),
                100.0 * l.ser_stream,
                100.0 * l.par_stream,
            );
        }
        if self.tables() {
            println!();
            println!("worst p/s of any backend (back to back, idle):");
            for l in &self.summary {
                println!(
                    "{:<12} {:>6} {:.2}, {:.2} {} (2T/1T copy {:.2})",
                    l.key,
                    fmt_n(l.n),
                    l.worst.0,
                    l.worst.1,
                    l.worst.2,
                    l.stream_scale
                );
            }
        }
        eprintln!("done in {:.1} s", self.start.elapsed().as_secs_f64());
    }

    /// The picture: `spec` at every size of `args.sweep`, the chosen backend serial and
    /// parallel, the peers and the 1- and all-thread copies, written as an SVG.
    pub fn picture(&mut self, spec: &'static Spec) {
        let Some(path) = self.args.svg.clone() else {
            return;
        };
        let threads = rayon::current_num_threads();
        let mut series: Vec<super::plot::Series> = Vec::new();
        let colors = [
            "#1f77b4", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#ff7f0e", "#17becf",
            "#7f7f7f", "#bcbd22",
        ];
        for n in self.args.sweep.clone() {
            self.bar
                .set_message(format!("picture: {} N={}", spec.key, fmt_n(n)));
            let d = Data::new(n, spec.needs);
            let mut cells = cells(spec, &d, true, Rows::Lean);
            let opts = Opts::new(self.args.rounds);
            let stats = measure(&mut cells, &opts, &mut |_| {});
            for (c, st) in cells.iter().zip(&stats) {
                let rate = match c.kind {
                    Kind::Stream { bytes } => {
                        bytes as f64 / st.b2b.median / spec.bytes as f64 / 1e6
                    }
                    _ => n as f64 / st.b2b.median / 1e6,
                };
                let name = match c.kind {
                    Kind::Stream { .. } => format!("memory floor: {}", c.name),
                    _ if c.threads > 1 => format!("{} ({threads}T)", c.name),
                    _ => c.name.clone(),
                };
                let i = match series.iter().position(|s| s.name == name) {
                    Some(i) => i,
                    None => {
                        let k = series.len();
                        series.push(super::plot::Series {
                            name,
                            points: Vec::new(),
                            color: colors[k % colors.len()],
                            dashed: matches!(c.kind, Kind::Stream { .. }),
                        });
                        k
                    }
                };
                series[i].points.push((n as f64, rate * 1e6 / 1e6));
            }
        }
        let subtitle = format!(
            "{} chosen, {} threads, medians of {} interleaved rounds, cargo's default release profile",
            chosen().name(),
            threads,
            self.args.rounds
        );
        let text = super::plot::svg(spec.title, &subtitle, &series, spec.bytes);
        match std::fs::write(&path, text) {
            Ok(()) => println!(
                "\npicture: {path} ({} against N, {} lines)",
                spec.key,
                series.len()
            ),
            Err(e) => eprintln!("could not write {path}: {e}"),
        }
    }
}

/// 1000 -> "1e3", 50000 -> "5e4"; other sizes as they are.
pub fn fmt_n(n: usize) -> String {
    let (mut m, mut e) = (n, 0);
    while m >= 10 && m.is_multiple_of(10) {
        m /= 10;
        e += 1;
    }
    if e >= 3 && m < 10 {
        format!("{m}e{e}")
    } else {
        n.to_string()
    }
}

fn fmt_rate(r: f64) -> String {
    if r >= 100.0 {
        format!("{r:.0}")
    } else if r >= 10.0 {
        format!("{r:.1}")
    } else {
        format!("{r:.2}")
    }
}

/// Million items a second: (median, "min-max").
fn rates(n: usize, s: &Summary) -> (f64, String) {
    let r = |t: f64| n as f64 / t / 1e6;
    (
        r(s.median),
        format!("{}-{}", fmt_rate(r(s.max)), fmt_rate(r(s.min))),
    )
}

fn print_table(
    spec: &'static Spec,
    n: usize,
    cells: &[Cell<'_>],
    stats: &[Stats],
    tsv: bool,
    print: bool,
) -> Option<Line> {
    // Streaming GB/s (medians), 1 thread and all threads.
    let stream_gbs = |all: bool| {
        cells.iter().zip(stats).find_map(|(c, s)| match c.kind {
            Kind::Stream { bytes } if (c.threads > 1) == all => {
                Some(bytes as f64 / s.b2b.median / 1e9)
            }
            _ => None,
        })
    };
    let (s1, s2) = (
        stream_gbs(false).unwrap_or(f64::NAN),
        stream_gbs(true).unwrap_or(f64::NAN),
    );
    let base = cells
        .iter()
        .zip(stats)
        .find_map(|(c, s)| matches!(c.kind, Kind::Peer { baseline: true }).then_some(s.b2b.median));
    let serial = |backend| {
        let kind = Kind::Engine {
            backend,
            parallel: false,
        };
        stats_of(cells, stats, kind)
    };
    let rounds = stats.iter().map(|s| s.b2b.samples).max().unwrap_or(0);
    if print {
        println!();
        println!(
            "## {} | N = {} | {} B/{} | base: {} | {} {:.1} GB/s 1T, {:.1} GB/s {}T | {} rounds",
            spec.title,
            fmt_n(n),
            spec.bytes,
            spec.unit.trim_end_matches('s'),
            spec.baseline_peer().name,
            match spec.stream {
                Stream::Copy => "stream copy",
                Stream::InPlace => "in-place stream (x = -x)",
            },
            s1,
            s2,
            rayon::current_num_threads(),
            rounds,
        );
        println!(
            "{:<44} {:>3} {:>8} {:>13} {:>8} {:>13} {:>6} {:>6} {:>6} {:>6} {:>8} {:>7}",
            "path",
            "thr",
            format!("M {}/s", spec.unit),
            "(min-max)",
            "idle",
            "(min-max)",
            "p/s",
            "p/s id",
            "%strm",
            "x base",
            "max err",
            "err/tol"
        );
    }
    let mut tsv_lines = Vec::new();
    for (c, s) in cells.iter().zip(stats) {
        let (rate, spread) = rates(n, &s.b2b);
        let (idle, ispread) = match &s.idle {
            Some(i) => {
                let (r, sp) = rates(n, i);
                (fmt_rate(r), sp)
            }
            None => ("-".into(), "".into()),
        };
        // par/ser: this parallel row's median throughput over its backend's serial row, per mode.
        let (ps, psi) = match c.kind {
            Kind::Engine {
                backend,
                parallel: true,
            } => match serial(backend) {
                Some(ser) => (
                    format!("{:.2}", paired(&ser.rounds.0, &s.rounds.0)),
                    match (&ser.idle, &s.idle) {
                        (Some(_), Some(_)) => {
                            format!("{:.2}", paired(&ser.rounds.1, &s.rounds.1))
                        }
                        _ => "-".into(),
                    },
                ),
                None => ("-".into(), "-".into()),
            },
            _ => ("".into(), "".into()),
        };
        let gbs = match c.kind {
            Kind::Stream { bytes } => bytes as f64 / s.b2b.median / 1e9,
            _ => rate * 1e6 * spec.bytes as f64 / 1e9,
        };
        // A row on all threads may use every stream the machine has; small copies do not gain
        // from threads (the fork costs more than the copy), so it gets the better of the two.
        let stream = if c.threads > 1 { s1.max(s2) } else { s1 };
        let (err, tol) = match c.err {
            None => ("-".to_string(), "-".to_string()),
            Some(e) => (
                if e.abs == 0.0 {
                    "0".into()
                } else {
                    format!("{:.1e}", e.abs)
                },
                if e.tol.is_nan() {
                    "-".into()
                } else {
                    format!("{:.2}", e.tol)
                },
            ),
        };
        let xbase = base.map_or("-".into(), |b| format!("{:.2}", b / s.b2b.median));
        let rows_rate = match c.kind {
            // The streaming rows in items a second: the rate at which they move this
            // workload's bytes.
            Kind::Stream { .. } => gbs * 1e9 / spec.bytes as f64 / 1e6,
            _ => rate,
        };
        let name = if s.b2b.samples < rounds {
            format!("{} [{}r]", c.name, s.b2b.samples)
        } else {
            c.name.clone()
        };
        if print {
            println!(
                "{:<44} {:>3} {:>8} {:>13} {:>8} {:>13} {:>6} {:>6} {:>5.0}% {:>6} {:>8} {:>7}",
                name,
                c.threads,
                fmt_rate(rows_rate),
                if matches!(c.kind, Kind::Stream { .. }) {
                    ""
                } else {
                    &spread
                },
                idle,
                ispread,
                ps,
                psi,
                100.0 * gbs / stream,
                xbase,
                err,
                tol
            );
        }
        let idle = s
            .idle
            .map_or("-".into(), |i| format!("{:.3}", n as f64 / i.median / 1e6));
        let line = format!("tsv\t{}\t{}\t{}\t{rows_rate:.3}\t{idle}", spec.key, n, c.id);
        tsv_lines.push(line);
    }
    if tsv {
        tsv_lines.iter().for_each(|l| println!("{l}"));
    }
    let _ = std::io::stdout().flush();

    let rate = |s: &Summary| n as f64 / s.median / 1e6;
    let engine = |b, parallel| {
        stats_of(
            cells,
            stats,
            Kind::Engine {
                backend: b,
                parallel,
            },
        )
    };
    let (ser, par) = (engine(chosen(), false)?, engine(chosen(), true)?);
    let mut worst = (f64::INFINITY, f64::INFINITY, "");
    for b in super::backends() {
        if let (Some(s), Some(p)) = (engine(b, false), engine(b, true)) {
            let r = (
                paired(&s.rounds.0, &p.rounds.0),
                paired(&s.rounds.1, &p.rounds.1),
            );
            if r.0.min(r.1) < worst.0.min(worst.1) {
                worst = (r.0, r.1, b.name());
            }
        }
    }
    // Other crates' loops only (not ours: the engine's own rows, the scalar algebra loops).
    let mut best_peer = ("-".to_string(), f64::NAN);
    for (c, s) in cells.iter().zip(stats) {
        let ours = c.name.starts_with("dualquat") || c.name.starts_with("scalar DualQuat");
        if matches!(c.kind, Kind::Peer { .. }) && !ours {
            let r = rate(&s.b2b);
            if best_peer.1.is_nan() || r > best_peer.1 {
                best_peer = (c.name.clone(), r);
            }
        }
    }
    Some(Line {
        key: spec.key,
        n,
        ser: rate(&ser.b2b),
        par: rate(&par.b2b),
        ps: paired(&ser.rounds.0, &par.rounds.0),
        ps_idle: paired(&ser.rounds.1, &par.rounds.1),
        worst,
        ser_stream: rate(&ser.b2b) * 1e6 * spec.bytes as f64 / 1e9 / s1,
        par_stream: rate(&par.b2b) * 1e6 * spec.bytes as f64 / 1e9 / s1.max(s2),
        best_peer,
        stream_scale: s2 / s1,
        x_base: base.map_or(f64::NAN, |b| b / ser.b2b.median),
    })
}

fn stats_of<'s>(cells: &[Cell<'_>], stats: &'s [Stats], kind: Kind) -> Option<&'s Stats> {
    cells
        .iter()
        .zip(stats)
        .find_map(|(c, s)| (c.kind == kind).then_some(s))
}
