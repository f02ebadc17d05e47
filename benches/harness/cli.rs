//! The example's command line.

use super::workloads::{Spec, WORKLOADS};

pub struct Args {
    pub quick: bool,
    pub sizes: Vec<usize>,
    pub workloads: Vec<&'static Spec>,
    pub rounds: usize,
    /// Also print `tsv` lines (key, N, id, medians) for scripts.
    pub tsv: bool,
}

fn parse_size(s: &str) -> Result<usize, String> {
    let s = s.trim();
    let v: f64 = s
        .parse()
        .map_err(|_| format!("bad size {s:?} (try 1e5 or 100000)"))?;
    if !(1.0..=1e9).contains(&v) {
        return Err(format!("size {s:?} out of range 1..=1e9"));
    }
    Ok(v as usize)
}

pub fn usage(code: i32) -> ! {
    eprintln!(
        "usage: throughput [--quick] [--sizes 1e3,1e5,1e7] [--workload KEY,..] [--rounds R] [--tsv]\n\
         \n\
         --quick      N = 1e3, 5e4, 1e6 and 3 rounds (CI)\n\
         --sizes      element counts (default 1e3, 5e4, 1e5, 1e6, 1e7)\n\
         --workload   keys: {}\n\
         --rounds     interleaved rounds a table (default 5; quick 3); cells report the median\n\
         --tsv        also print machine-readable `tsv` lines of the medians",
        WORKLOADS.iter().map(|w| w.key).collect::<Vec<_>>().join(", ")
    );
    std::process::exit(code)
}

fn fail(msg: &str) -> ! {
    eprintln!("{msg}");
    usage(2)
}

impl Args {
    pub fn parse() -> Args {
        let mut quick = false;
        let mut tsv = false;
        let (mut sizes, mut workloads, mut rounds) = (None, None, None);
        let mut it = std::env::args().skip(1);
        while let Some(a) = it.next() {
            let mut value = || {
                it.next()
                    .unwrap_or_else(|| fail(&format!("{a} needs a value")))
            };
            match a.as_str() {
                "--quick" => quick = true,
                "--tsv" => tsv = true,
                "--sizes" => {
                    let v: Result<Vec<usize>, String> =
                        value().split(',').map(parse_size).collect();
                    sizes = Some(v.unwrap_or_else(|e| fail(&e)));
                }
                "--workload" | "--workloads" => {
                    let v = value();
                    let ws = v.split(',').map(|k| {
                        Spec::by_key(k.trim())
                            .unwrap_or_else(|| fail(&format!("unknown workload {k:?}")))
                    });
                    workloads = Some(ws.collect());
                }
                "--rounds" => {
                    let v = value().parse::<usize>();
                    rounds = Some(v.unwrap_or_else(|_| fail("--rounds takes a count")));
                }
                "-h" | "--help" => usage(0),
                other => fail(&format!("unknown argument {other:?}")),
            }
        }
        // 1e3: L1; 5e4 and 1e5: L2 (1.2 / 2.4 MB at 24 B/pt, 2 MiB L2 a core here); 1e6 and
        // 1e7: past L2 (the VM reports a 300 MiB L3).
        let default_sizes = if quick {
            vec![1_000, 50_000, 1_000_000]
        } else {
            vec![1_000, 50_000, 100_000, 1_000_000, 10_000_000]
        };
        Args {
            quick,
            tsv,
            sizes: sizes.unwrap_or(default_sizes),
            workloads: workloads.unwrap_or_else(|| WORKLOADS.iter().collect()),
            rounds: rounds.unwrap_or(if quick { 3 } else { 5 }).max(1),
        }
    }
}
