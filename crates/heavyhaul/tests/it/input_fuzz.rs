//! Property tests over the file kinds beside the scenario and the track CSV (those are in
//! `loader_fuzz`): elevation CSV, TTOBench JSON and railML imports, replay CSVs, shard files and
//! campaign journals, each a valid file mutated at random (bytes replaced, cut, or a number swapped for an extreme
//! one). Every case gives `Ok` or a clean error, never a panic, and nothing it reads makes an
//! allocation in proportion to a number in the file (the test binary would abort).

use heavyhaul::experiments::journal::Journal;
use heavyhaul::experiments::montecarlo::{run_campaign, CampaignConfig};
use heavyhaul::experiments::shard::ShardFile;
use heavyhaul::sim::{run, Overrides};
use heavyhaul::track::import::{import_bytes, ImportOptions, TrackFormat};
use proptest::prelude::*;
use std::path::Path;

use crate::common::{fixture, paper_text};

/// Numbers a typo or another unit makes of a field.
const EXTREMES: [&str; 12] = [
    "1e12",
    "-1e12",
    "1e308",
    "-1e308",
    "0",
    "-0",
    "1e-300",
    "NaN",
    "inf",
    "99999999999999999999",
    "-1",
    "4294967296",
];

/// One mutation of a file's text.
#[derive(Debug, Clone)]
enum Mutation {
    /// Byte `at` (modulo the length) becomes `to`.
    Byte { at: usize, to: u8 },
    /// The text is cut at `at` (modulo the length).
    Cut { at: usize },
    /// The `nth` number of the text (modulo their count; counted from its end if `from_end`)
    /// becomes `EXTREMES[k]`. The first and last rows are where a line's extent is set.
    Number {
        nth: usize,
        k: usize,
        from_end: bool,
    },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(at, to)| Mutation::Byte { at, to }),
        any::<usize>().prop_map(|at| Mutation::Cut { at }),
        (
            prop_oneof![0..8usize, any::<usize>()],
            0..EXTREMES.len(),
            any::<bool>()
        )
            .prop_map(|(nth, k, from_end)| Mutation::Number { nth, k, from_end }),
    ]
}

/// The spans of the numbers (digits with a sign, a point or an exponent) in `text`.
fn numbers(text: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        if text[i].is_ascii_digit() {
            let start = if i > 0 && text[i - 1] == b'-' {
                i - 1
            } else {
                i
            };
            let mut j = i;
            while j < text.len() && (text[j].is_ascii_digit() || b".eE".contains(&text[j])) {
                j += 1;
            }
            out.push((start, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn apply(text: &[u8], mutations: &[Mutation]) -> Vec<u8> {
    let mut t = text.to_vec();
    for m in mutations {
        if t.is_empty() {
            break;
        }
        match *m {
            Mutation::Byte { at, to } => {
                let n = t.len();
                t[at % n] = to;
            }
            Mutation::Cut { at } => t.truncate(at % t.len()),
            Mutation::Number { nth, k, from_end } => {
                let spans = numbers(&t);
                let n = spans.len().max(1);
                let at = if from_end { n - 1 - nth % n } else { nth % n };
                if let Some(&(a, b)) = spans.get(at) {
                    t.splice(a..b, EXTREMES[k].bytes());
                }
            }
        }
    }
    t
}

/// Imports the mutated fixture; a profile that comes out is also written as CSV.
fn import(format: TrackFormat, name: &str, mutations: &[Mutation]) {
    let path = fixture(name);
    let text = std::fs::read(&path).unwrap();
    let bytes = apply(&text, mutations);
    if let Ok(t) = import_bytes(format, &bytes, &path, &ImportOptions::default()) {
        let _ = t.to_csv();
    }
}

/// A replay file of `rows` written beside paper.toml's copy, then 3 steps run with it.
fn replay_run(rows: &[u8]) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("replay.csv"), rows).unwrap();
    let track = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/tracks/default.csv");
    let text = paper_text()
        .replace("../data/tracks/default.csv", track.to_str().unwrap())
        .replace(
            "kind = \"uniform\"",
            "kind = \"replay\"\nreplay_file = \"replay.csv\"",
        );
    let path = dir.path().join("case.toml");
    let Ok(s) = heavyhaul::scenario::parse(&text, &path) else {
        return;
    };
    let o = Overrides {
        steps: Some(3),
        ..Overrides::default()
    };
    if let Ok(spec) = o.run_spec(&s) {
        let _ = run(&s, spec);
    }
}

/// A real shard file, mutated, read back (and merged with itself).
fn shard_read(mutations: &[Mutation]) {
    let dir = tempfile::tempdir().unwrap();
    let text = apply(shard_text().as_bytes(), mutations);
    std::fs::write(
        dir.path().join(heavyhaul::experiments::shard::SHARD_FILE),
        text,
    )
    .unwrap();
    if let Ok(file) = ShardFile::read(dir.path()) {
        let both = [
            (dir.path().to_path_buf(), file.clone()),
            (dir.path().to_path_buf(), file),
        ];
        let _ = heavyhaul::experiments::shard::merge(&both);
    }
}

/// The six-run campaign of 3-step runs the shard and journal files come from: one shard of it,
/// or all of it with its journal in `out` (continued from there with `resume`).
fn small_campaign(shard: Option<&str>, journal: Option<&Path>, resume: bool) -> CampaignConfig {
    CampaignConfig {
        runs: 6,
        overrides: Overrides {
            steps: Some(3),
            ..Overrides::default()
        },
        jobs: Some(1),
        progress: Default::default(),
        shard: shard.map(|k| k.parse().unwrap()),
        record_timing: false,
        journal: journal.map(Journal::in_folder),
        resume,
    }
}

/// The shard file `montecarlo --shard 1/3` writes for the small campaign.
fn shard_text() -> &'static str {
    static TEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TEXT.get_or_init(|| {
        let s = crate::common::paper();
        let c = run_campaign(&s, &small_campaign(Some("1/3"), None, false)).unwrap();
        ShardFile::of(&s, &c).unwrap().to_toml().unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::common::fuzz_cases(1000), failure_persistence: None, .. ProptestConfig::default() })]

    #[test]
    fn mutated_elevation_files_never_panic(m in prop::collection::vec(mutation(), 1..4)) {
        import(TrackFormat::Elevation, "elevation.csv", &m);
    }

    #[test]
    fn mutated_ttobench_files_never_panic(m in prop::collection::vec(mutation(), 1..4), v16 in any::<bool>()) {
        let name = if v16 { "ttobench_v1_6.json" } else { "ttobench_v1_2.json" };
        import(TrackFormat::Ttobench, name, &m);
    }

    #[test]
    fn mutated_railml_files_never_panic(m in prop::collection::vec(mutation(), 1..4)) {
        import(TrackFormat::Railml, "railml.xml", &m);
    }

    #[test]
    fn mutated_shard_files_never_panic(m in prop::collection::vec(mutation(), 1..4)) {
        shard_read(&m);
    }
}

proptest! {
    // Each case runs a scenario's first steps: fewer cases.
    #![proptest_config(ProptestConfig { cases: crate::common::fuzz_cases(48), failure_persistence: None, .. ProptestConfig::default() })]

    #[test]
    fn mutated_replay_files_never_panic(m in prop::collection::vec(mutation(), 1..4)) {
        let valid = b"step,train,w_mps2\n0,2,0.001\n1,3,-0.002\n2,4,0.0005\n";
        replay_run(&apply(valid, &m));
    }

    #[test]
    fn mutated_campaign_journals_never_panic(
        m in prop::collection::vec(mutation(), 1..4),
        file in 0usize..7,
        rename in prop::option::of(prop::sample::select(vec![
            "run-18446744073709551615.json", "run-99999999999999999999.json", "run-6.json",
            "run--1.json", "run-0.json",
        ])),
    ) {
        journal_resume(&m, file, rename);
    }
}

/// The journal files (name, content) of the small campaign, finished.
fn journal_files() -> &'static [(String, Vec<u8>)] {
    static FILES: std::sync::OnceLock<Vec<(String, Vec<u8>)>> = std::sync::OnceLock::new();
    FILES.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let cfg = small_campaign(None, Some(dir.path()), false);
        run_campaign(&crate::common::paper(), &cfg).unwrap();
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir.path().join("journal"))
            .unwrap()
            .map(|e| {
                let path = e.unwrap().path();
                let name = path.file_name().unwrap().to_string_lossy().into_owned();
                (name, std::fs::read(&path).unwrap())
            })
            .collect();
        files.sort();
        files
    })
}

/// The finished small campaign's journal with one of its files mutated (the header, or run
/// `k`'s record, which is also renamed to `rename` when given), resumed.
fn journal_resume(mutations: &[Mutation], file: usize, rename: Option<&str>) {
    let dir = tempfile::tempdir().unwrap();
    let journal = dir.path().join("journal");
    std::fs::create_dir(&journal).unwrap();
    let target = match file {
        0 => "campaign.json".to_string(),
        k => format!("run-{}.json", k - 1),
    };
    for (name, text) in journal_files() {
        let (text, name) = if *name == target {
            let to = rename.filter(|_| file > 0).unwrap_or(name);
            (apply(text, mutations), to)
        } else {
            (text.clone(), name.as_str())
        };
        std::fs::write(journal.join(name), text).unwrap();
    }
    let _ = run_campaign(
        &crate::common::paper(),
        &small_campaign(None, Some(dir.path()), true),
    );
}

/// The mutations reach what they aim at: numbers are found and swapped, and the unmutated
/// shard file reads back (so that mutations reach the merge, not only the parser).
#[test]
fn the_number_mutation_swaps_a_number_and_the_shard_file_is_valid() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(heavyhaul::experiments::shard::SHARD_FILE);
    std::fs::write(path, shard_text()).unwrap();
    assert!(ShardFile::read(dir.path()).is_ok());
    let t = apply(
        b"a,1.5e3\n-2,3",
        &[Mutation::Number {
            nth: 1,
            k: 0,
            from_end: false,
        }],
    );
    assert_eq!(t, b"a,1.5e3\n1e12,3");
    let t = apply(
        b"a,1.5e3\n-2,3",
        &[Mutation::Number {
            nth: 0,
            k: 0,
            from_end: true,
        }],
    );
    assert_eq!(t, b"a,1.5e3\n-2,1e12");
    assert_eq!(numbers(b"x 12 -3.5"), vec![(2, 4), (5, 9)]);
}
