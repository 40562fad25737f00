//! The fuzz suite: mutated inputs of everything a careless or hostile user hands the
//! daemon, asserting that nothing panics and nothing allocates beyond a bound.
//!
//! - scene files: parse, validate, estimate and (when small) build the engine (here);
//! - checkpoints: resumed by the real `lscd` (`tests/tests/checkpoint_fuzz.rs`);
//! - control requests: raw payloads to a running daemon (`tests/tests/control_fuzz.rs`).
//!
//! Inputs are seed files (`tests/fuzz_corpus/`, the presets, the example scenes) changed by
//! proptest-generated mutations: a number swapped for an extreme value, lines deleted, duplicated
//! or swapped, a section inserted. A failing case shrinks to the fewest mutations and is printed
//! (seed index and mutations). `LSC_FUZZ_CASES` sets the number of cases per target (default
//! 16 000, about 25 s, what CI runs) and `LSC_FUZZ_SEED` the random seed (default fixed, so CI is
//! reproducible; vary it for longer runs). Every allocation of the process is counted, so the
//! targets run one at a time.

use lsc_engine::scene::presets::presets;
use lsc_engine::scene::{BuildOptions, build, estimated_memory_bytes};
use lsc_shared::scene::Scene;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts the bytes held and the most held since the last reset, over all threads.
struct CountingAllocator;

static HELD: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = HELD.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        HELD.fetch_sub(layout.size(), Ordering::Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            if new_size >= layout.size() {
                let now = HELD.fetch_add(new_size - layout.size(), Ordering::Relaxed)
                    + (new_size - layout.size());
                PEAK.fetch_max(now, Ordering::Relaxed);
            } else {
                HELD.fetch_sub(layout.size() - new_size, Ordering::Relaxed);
            }
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// One target at a time: the allocation counts are the process's.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// How far the scene cases got: refused by the parser or validator, refused by the memory
/// estimate or the build, built (printed at the end, so a suite whose mutations never get past
/// the parser shows it).
static SCENE_OUTCOMES: [AtomicUsize; 4] = [const { AtomicUsize::new(0) }; 4];

/// Most bytes one case may allocate on top of what was held before it.
const MAX_CASE_BYTES: usize = 256 << 20;
/// The memory bound the built scenes get (`--max-memory`), far below [`MAX_CASE_BYTES`]: a scene
/// whose estimate passes but which allocates beyond the bound is an estimate that lies.
const BUILD_MEMORY_BYTES: f64 = 32.0 * 1024.0 * 1024.0;
/// Scenes estimated below this are also built (building is what allocates).
const MAX_BUILT_BYTES: f64 = 8.0 * 1024.0 * 1024.0;

fn cases() -> u32 {
    std::env::var("LSC_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(16_000)
}

/// A runner of [`cases`] cases from the seed `LSC_FUZZ_SEED` (default 0).
fn runner() -> TestRunner {
    let seed: u64 = std::env::var("LSC_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    TestRunner::new_with_rng(
        Config {
            cases: cases(),
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
    )
}

/// Run `case` and return the most bytes it held beyond what was held before.
fn peak_allocation_of(case: impl FnOnce()) -> usize {
    let before = HELD.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    case();
    PEAK.load(Ordering::Relaxed).saturating_sub(before)
}

/// Values that have broken parsers and validators before: zero, signs, subnormals, overflow,
/// non-finite literals, integer limits, wrong types.
const EXTREMES: &[&str] = &[
    "0",
    "-0.0",
    "1",
    "-1",
    "0.5",
    "5e-324",
    "1e-300",
    "1e-12",
    "1e-6",
    "1e6",
    "1e12",
    "1e300",
    "-1e308",
    "1e308",
    "nan",
    "inf",
    "-inf",
    "65536",
    "4294967296",
    "18446744073709551615",
    "-9223372036854775808",
    "\"auto\"",
    "\"x\"",
    "true",
    "[]",
    "[1.0, 2.0, 3.0, 4.0]",
    "{}",
];

/// Sections a mutation may insert: every kind of table a scene has, with extreme contents.
const SNIPPETS: &[&str] = &[
    "[[sphere]]\ndiameter = 0.001\nposition = [0.5, 0.5, 0.5]\n",
    "[[sphere]]\ndiameter = 1e-300\nposition = [1e300, 0.0, 0.0]\nfixed = true\n",
    "[[generate]]\ncount = 1000000000000\ndiameter = 0.001\nregion_min = [0, 0, 0]\nregion_max = [1, 1, 1]\n",
    "[[generate]]\ncount = 3\ndiameter = 0.01\nregion_min = [0, 0, 0]\nregion_max = [0.05, 0.05, 0.05]\narrangement = \"random\"\n",
    "[[body]]\nequivalent_diameter = 0.01\nposition = [5.0, 0.5, 0.5]\n[body.shape]\naspect_ratio = 3.0\nlayout = \"overlapping\"\nsubspheres = 5\n",
    "[[body]]\nequivalent_diameter = 0.01\nposition = [0.05, 0.05, 0.05]\norientation = [0, 0, 0, 0]\n[body.shape]\naspect_ratio = 1e300\nlayout = \"touching\"\nsubspheres = 100000\n",
    "[[fill]]\ncount = 100000000\nequivalent_diameter = 0.001\nregion_min = [0, 0, 0]\nregion_max = [1, 1, 1]\n[fill.shape]\naspect_ratio = 5.0\nlayout = \"overlapping\"\nsubspheres = 9\n",
    "[[plane]]\npoint = [0, 0, 0]\nnormal = [0, 0, 0]\n",
    "[materials]\nsteel = { youngs_modulus = 2e11, density = 7800.0 }\n",
    "[cell]\nlength = 1e12\nwidth = 1e12\nwall_height = 1.0\nwall_sphere_diameter = 1e-6\nshear_velocity = 0.1\n",
    "[guard]\ncheck_interval = 0\n",
    "[neighbour]\nskin_fraction = 1e-300\n",
    "[time]\ndt = 1e-300\nuntil = 1e300\n",
];

/// One change to a seed's text.
#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the `which`-th number (counted modulo the numbers present) with an extreme.
    Number { which: usize, value: usize },
    /// Delete line `line` (modulo the line count).
    DeleteLine { line: usize },
    /// Repeat line `line`.
    DuplicateLine { line: usize },
    /// Swap two lines.
    SwapLines { a: usize, b: usize },
    /// Insert a snippet before line `line`.
    Insert { line: usize, snippet: usize },
    /// Cut the text to `permille` ‰ of its length (on a character boundary).
    Truncate { permille: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), 0..EXTREMES.len())
            .prop_map(|(which, value)| Mutation::Number { which, value }),
        1 => any::<usize>().prop_map(|line| Mutation::DeleteLine { line }),
        1 => any::<usize>().prop_map(|line| Mutation::DuplicateLine { line }),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines { a, b }),
        2 => (any::<usize>(), 0..SNIPPETS.len())
            .prop_map(|(line, snippet)| Mutation::Insert { line, snippet }),
        1 => (0usize..1000).prop_map(|permille| Mutation::Truncate { permille }),
    ]
}

/// Byte ranges of the numeric literals in `text`.
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            || ((b[i] == b'-' || b[i] == b'+') && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts && !after_word {
            let start = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit()
                    || matches!(b[i], b'.' | b'e' | b'E' | b'_')
                    || ((b[i] == b'-' || b[i] == b'+') && matches!(b[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

fn apply(seed: &str, mutations: &[Mutation]) -> String {
    let mut text = seed.to_string();
    for m in mutations {
        let lines: Vec<&str> = text.lines().collect();
        let n = lines.len().max(1);
        text = match *m {
            Mutation::Number { which, value } => {
                let spans = numbers(&text);
                if spans.is_empty() {
                    continue;
                }
                let (a, b) = spans[which % spans.len()];
                format!("{}{}{}", &text[..a], EXTREMES[value], &text[b..])
            }
            Mutation::DeleteLine { line } => {
                let mut l = lines.clone();
                if !l.is_empty() {
                    l.remove(line % n);
                }
                l.join("\n")
            }
            Mutation::DuplicateLine { line } => {
                let mut l = lines.clone();
                if !l.is_empty() {
                    l.insert(line % n, lines[line % n]);
                }
                l.join("\n")
            }
            Mutation::SwapLines { a, b } => {
                let mut l = lines.clone();
                if !l.is_empty() {
                    l.swap(a % n, b % n);
                }
                l.join("\n")
            }
            Mutation::Insert { line, snippet } => {
                let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
                l.insert(line % (l.len() + 1), SNIPPETS[snippet].to_string());
                l.join("\n")
            }
            Mutation::Truncate { permille } => {
                let mut cut = text.len() * permille / 1000;
                while !text.is_char_boundary(cut) {
                    cut -= 1;
                }
                text[..cut].to_string()
            }
        };
    }
    text
}

/// The seed scenes: the corpus files, the example scenes and every preset.
fn scene_seeds() -> Vec<String> {
    let mut seeds = Vec::new();
    for dir in ["tests/fuzz_corpus/scenes", "../daemon/scenes"] {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
        files.sort();
        seeds.extend(files.iter().map(|p| std::fs::read_to_string(p).unwrap()));
    }
    seeds.extend(presets().iter().map(|p| p.scene.to_toml()));
    seeds
}

/// Parse, validate, estimate and, when small, build: never a panic, and the bytes held stay
/// below [`MAX_CASE_BYTES`].
fn check_scene(text: &str) -> Result<(), TestCaseError> {
    let outcome = std::panic::catch_unwind(|| {
        peak_allocation_of(|| {
            let Ok(scene) = Scene::from_toml(text) else {
                SCENE_OUTCOMES[0].fetch_add(1, Ordering::Relaxed);
                return;
            };
            let outcome = if estimated_memory_bytes(&scene) <= MAX_BUILT_BYTES {
                let options = BuildOptions {
                    max_memory_bytes: BUILD_MEMORY_BYTES,
                    ..BuildOptions::default()
                };
                if build(&scene, options).is_ok() { 3 } else { 2 }
            } else {
                1
            };
            SCENE_OUTCOMES[outcome].fetch_add(1, Ordering::Relaxed);
        })
    });
    match outcome {
        Ok(bytes) if bytes <= MAX_CASE_BYTES => Ok(()),
        Ok(bytes) => Err(TestCaseError::fail(format!(
            "allocated {bytes} bytes (bound {MAX_CASE_BYTES})"
        ))),
        Err(_) => Err(TestCaseError::fail("panicked")),
    }
}

#[test]
fn mutated_scene_files_never_panic_nor_allocate_beyond_the_bound() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let seeds = scene_seeds();
    // Every seed as it is first (the corpus's own cases).
    for (k, seed) in seeds.iter().enumerate() {
        if let Err(e) = check_scene(seed) {
            panic!("seed {k}: {e}\n{seed}");
        }
    }
    let mut runner = runner();
    let strategy = (0..seeds.len(), proptest::collection::vec(mutation(), 1..4));
    let result = runner.run(&strategy, |(seed, mutations)| {
        check_scene(&apply(&seeds[seed], &mutations))
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let [refused, too_big, not_built, built] =
        SCENE_OUTCOMES.each_ref().map(|n| n.load(Ordering::Relaxed));
    eprintln!(
        "scene cases: {refused} refused by parser or validator, {too_big} not built (estimate), \
         {not_built} refused by the build, {built} built"
    );
    assert!(
        built > 0 && refused > 0,
        "the mutations never reach the build or never fail"
    );
}

#[test]
fn the_mutations_change_what_they_say() {
    let seed = "a = 1\nb = [2.5, -3e-4]\nc = \"x1\"\n";
    assert_eq!(numbers(seed).len(), 3);
    let m = apply(
        seed,
        &[Mutation::Number {
            which: 2,
            value: 11,
        }],
    );
    assert_eq!(m, "a = 1\nb = [2.5, 1e300]\nc = \"x1\"\n");
    assert_eq!(
        apply(seed, &[Mutation::DeleteLine { line: 0 }]),
        "b = [2.5, -3e-4]\nc = \"x1\""
    );
    assert_eq!(apply(seed, &[Mutation::Truncate { permille: 0 }]), "");
}
