//! `evaluate --shard I/N` and `merge`: the merged shards equal the unsharded evaluation bit for
//! bit, for the float policy (its mean and sampled actions) and for a blob on the HIL control
//! path; incomplete or mixed shard sets are refused. And which episodes a sweep runs.

mod common;

use common::{fails, fresh_dir, ok, s};

#[test]
fn merged_shards_equal_the_whole_evaluation() {
    let (dir, ckpt) = common::tiny_policy("shard", 2);
    let blob = dir.join("p.blob");
    ok(&[
        "export",
        "--policy",
        s(&ckpt),
        "--morphology",
        "1.2",
        "--out",
        s(&blob),
        "--states",
        "200",
        "--episodes",
        "2",
    ]);
    for source in [
        vec!["--policy", s(&ckpt)],
        vec!["--policy", s(&ckpt), "--stochastic"],
        vec!["--blob", s(&blob), "--fidelity", "arm"],
    ] {
        let mut base: Vec<&str> = vec!["evaluate", "--task", "vpush", "--episodes", "7"];
        base.extend(&source);
        let mut whole = base.clone();
        whole.push("--json");
        let expected = ok(&whole);
        let mut files = Vec::new();
        for i in 0..3 {
            let shard = format!("{i}/3");
            let mut args = base.clone();
            args.extend(["--shard", shard.as_str()]);
            let file = dir.join(format!("shard{i}.json"));
            std::fs::write(&file, ok(&args)).unwrap();
            files.push(file);
        }
        let merged = ok(&["merge", s(&files[2]), s(&files[0]), s(&files[1]), "--json"]);
        assert_eq!(merged, expected, "{source:?}");
        let err = fails(&["merge", s(&files[0]), s(&files[2])]);
        assert!(err.contains("shards missing: 1/3"), "{err}");
        let err = fails(&["merge", s(&files[0]), s(&files[0]), s(&files[1])]);
        assert!(err.contains("given twice"), "{err}");
    }
    // Shards of different evaluations do not merge.
    let a = dir.join("a.json");
    let b = dir.join("b.json");
    let ev = |seed: &str, shard: &str| {
        ok(&[
            "evaluate",
            "--task",
            "vpush",
            "--episodes",
            "4",
            "--policy",
            s(&ckpt),
            "--seed",
            seed,
            "--shard",
            shard,
        ])
    };
    std::fs::write(&a, ev("1", "0/2")).unwrap();
    std::fs::write(&b, ev("2", "1/2")).unwrap();
    let err = fails(&["merge", s(&a), s(&b)]);
    assert!(err.contains("another evaluation"), "{err}");
    // Sampled actions are not the mean's, and a blob has no Gaussian to sample.
    let mean = ok(&[
        "evaluate",
        "--task",
        "vpush",
        "--episodes",
        "4",
        "--policy",
        s(&ckpt),
        "--json",
    ]);
    let sampled = ok(&[
        "evaluate",
        "--task",
        "vpush",
        "--episodes",
        "4",
        "--policy",
        s(&ckpt),
        "--json",
        "--stochastic",
    ]);
    assert!(sampled.contains("\"sampling\":\"Stochastic\""), "{sampled}");
    assert_ne!(mean.replace("Mean", "Stochastic"), sampled);
    let err = fails(&[
        "evaluate",
        "--task",
        "vpush",
        "--blob",
        s(&blob),
        "--stochastic",
    ]);
    assert!(
        err.contains("--stochastic") && err.contains("--policy"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_train_shard_trains_its_seeds_exactly_as_single_runs_do() {
    let dir = fresh_dir("train-shard");
    let train = |extra: &[&str], out: &std::path::Path| {
        let mut args = vec!["train", "--task", "vpush", "--steps", "2048", "--quiet"];
        args.extend(extra);
        args.extend(["--out", s(out)]);
        ok(&args);
    };
    // Shard 1/2 of seeds 4,5,6 is seed 5 alone.
    train(
        &["--seeds", "4,5,6", "--shard", "1/2"],
        &dir.join("sharded"),
    );
    assert!(!dir.join("sharded/seed-4").exists() && !dir.join("sharded/seed-6").exists());
    train(&["--seed", "5"], &dir.join("single"));
    let bytes = |p: std::path::PathBuf| std::fs::read(p).unwrap();
    let same_as_single = || {
        bytes(dir.join("sharded/seed-5/checkpoint.bin")) == bytes(dir.join("single/checkpoint.bin"))
    };
    assert!(same_as_single(), "seed 5 differs from its single run");
    // Resubmitted with --resume after a kill: seed 5 (finished) continues to the same end,
    // seed 7 (never started) starts.
    train(&["--seeds", "5,7", "--resume"], &dir.join("sharded"));
    assert!(same_as_single(), "resuming the finished seed 5 changed it");
    assert!(dir.join("sharded/seed-7/checkpoint.bin").exists());
    let e = fails(&[
        "train",
        "--task",
        "vpush",
        "--seeds",
        "1,1",
        "--out",
        s(&dir),
    ]);
    assert!(e.contains("seed 1 is given twice"), "{e}");
    let e = fails(&[
        "train",
        "--task",
        "vpush",
        "--seeds",
        "1,2",
        "--shard",
        "0/3",
        "--out",
        s(&dir),
    ]);
    assert!(e.contains("more shards than the 2 seeds"), "{e}");
    let e = fails(&[
        "train",
        "--task",
        "vpush",
        "--shard",
        "0/2",
        "--out",
        s(&dir),
    ]);
    assert!(e.contains("--seeds"), "{e}");
}

/// `codesign sweep` of a VPush policy at the sigmas, so many episodes each.
fn sweep_args<'a>(ckpt: &'a std::path::Path, sigmas: &'a str, episodes: &'a str) -> Vec<&'a str> {
    vec![
        "sweep",
        "--task",
        "vpush",
        "--policy",
        s(ckpt),
        "--sigmas",
        sigmas,
        "--episodes",
        episodes,
    ]
}

#[test]
fn merged_sweep_shards_equal_the_whole_sweep() {
    let (dir, ckpt) = common::tiny_policy("sweep-shard", 3);
    let base = sweep_args(&ckpt, "0,0.5,0.9", "5");
    let (whole_csv, merged_csv) = (dir.join("whole.csv"), dir.join("merged.csv"));
    let mut whole = base.to_vec();
    whole.extend(["--json", "--csv", s(&whole_csv)]);
    let expected = ok(&whole);
    let mut files = vec![];
    for i in 0..2 {
        let shard = format!("{i}/2");
        let mut args = base.to_vec();
        args.extend(["--shard", shard.as_str()]);
        let file = dir.join(format!("sweep{i}.jsonl"));
        let text = ok(&args);
        assert_eq!(text.lines().count(), 3, "one shard line per sigma: {text}");
        std::fs::write(&file, text).unwrap();
        files.push(file);
    }
    let merged = ok(&[
        "merge",
        s(&files[1]),
        s(&files[0]),
        "--json",
        "--csv",
        s(&merged_csv),
    ]);
    assert_eq!(merged, expected);
    assert_eq!(
        std::fs::read(&merged_csv).unwrap(),
        std::fs::read(&whole_csv).unwrap()
    );
    let err = fails(&["merge", s(&files[0])]);
    assert!(err.contains("shards missing: 1/2"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_policy_seeds_sweep_runs_episodes_of_its_own() {
    let (dir, ckpt) = common::tiny_policy("sweep-seed", 3);
    let sweep = |seed: &[&str]| {
        let mut args = sweep_args(&ckpt, "0,0.5", "4");
        args.push("--json");
        args.extend(seed);
        ok(&args)
    };
    let three = sweep(&["--policy-seed", "3"]);
    assert_eq!(three, sweep(&["--seed", "12348"]), "seed 12345 + 3");
    assert_ne!(three, sweep(&["--policy-seed", "4"]));
    assert_ne!(
        three,
        sweep(&[]),
        "--seed 12345, the default, runs other episodes"
    );
    assert_eq!(sweep(&[]), sweep(&["--policy-seed", "0"]));
    let mut both = sweep_args(&ckpt, "0", "1");
    both.extend(["--seed", "1", "--policy-seed", "1"]);
    let err = fails(&both);
    assert!(err.contains("--policy-seed"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn ga_generations_sharded_and_merged_equal_an_unsharded_search() {
    let (dir, ckpt) = common::tiny_policy("ga-shard", 3);
    let args = |out: &std::path::Path, method: &str, extra: &[&str]| {
        common::optimize_args(&ckpt, out, method, 2, extra)
    };
    let run = |v: Vec<String>| ok(&v.iter().map(String::as_str).collect::<Vec<_>>());
    let refuse = |v: Vec<String>| fails(&v.iter().map(String::as_str).collect::<Vec<_>>());
    let whole = dir.join("whole");
    run(args(&whole, "ga", &[]));

    // Two generations of a population of 4 over 3 shards (2, 1 and 1 designs), each generation
    // merged from its shard lines given in reverse order; then the unsharded command finishes.
    let split = dir.join("split");
    for generation in 0..2 {
        let mut files = Vec::new();
        for i in 0..3 {
            let shard = format!("{i}/3");
            let line = run(args(&split, "ga", &["--shard", &shard]));
            let file = dir.join(format!("g{generation}-{i}.json"));
            std::fs::write(&file, line).unwrap();
            files.push(file);
        }
        if generation == 0 {
            // A generation with a shard missing is refused by name.
            let e = fails(&["merge", "--optimize", s(&split), s(&files[0]), s(&files[2])]);
            assert!(e.contains("shards missing: 1/3"), "{e}");
        }
        let mut merge = vec!["merge", "--optimize", s(&split)];
        merge.extend(files.iter().rev().map(|f| s(f)));
        let printed = ok(&merge);
        assert!(printed.contains("merged from 3 shards"), "{printed}");
        // The same shards cannot be merged twice.
        let e = fails(&merge);
        assert!(e.contains("merged already"), "{e}");
    }
    let e = refuse(args(&split, "ga", &["--shard", "0/3"]));
    assert!(e.contains("all 2 generations are done"), "{e}");
    run(args(&split, "ga", &["--resume"]));
    for file in ["state.json", "history.csv", "best.json"] {
        assert_eq!(
            std::fs::read(split.join(file)).unwrap(),
            std::fs::read(whole.join(file)).unwrap(),
            "{file}"
        );
    }

    // One query per iteration leaves nothing to split.
    let e = refuse(args(&dir.join("m"), "mtbo", &["--shard", "0/2"]));
    assert!(e.contains("splits a GA generation"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn table_shards_then_the_table_equal_an_unsharded_table() {
    let (dir, ckpt) = common::tiny_policy("table-shard", 6);
    let (dir2, ckpt2) = common::tiny_policy("table-shard-2", 7);
    let table = |out: &std::path::Path, extra: &[&str]| {
        let mut args = vec![
            "table",
            "--task",
            "vpush",
            "--mee-policies",
            s(&ckpt),
            "--no-mee-policies",
            s(&ckpt2),
            "--methods",
            "random,bo",
            "--iterations",
            "2",
            "--episodes",
            "1",
            "--test-episodes",
            "2",
            "--out",
            s(out),
            "--quiet",
        ];
        args.extend(extra);
        ok(&args)
    };
    let (whole, sharded) = (dir.join("whole"), dir.join("sharded"));
    table(&whole, &[]);
    // Four searches in three shards: 0 and 3, 1, 2.
    for (i, ran) in [(0, 2), (1, 1), (2, 1)] {
        let shard = format!("{i}/3");
        let printed = table(&sharded, &["--shard", &shard]);
        assert!(
            printed.contains(&format!("shard {i}/3: {ran} searches done")),
            "{printed}"
        );
        assert!(!sharded.join("table.json").exists());
    }
    let printed = table(&sharded, &[]);
    assert!(printed.contains("| RANDOM | w/ MEE |"), "{printed}");
    let read = |d: &std::path::Path| {
        std::fs::read_to_string(d.join("table.json"))
            .unwrap()
            .replace(s(d), "OUT")
    };
    assert_eq!(read(&whole), read(&sharded));
    for search in [
        "random-mee-p0",
        "random-nomee-p0",
        "bo-mee-p0",
        "bo-nomee-p0",
    ] {
        let state = |d: &std::path::Path| std::fs::read(d.join(search).join("state.json")).unwrap();
        assert!(state(&whole) == state(&sharded), "{search} differs");
    }
    let e = fails(&[
        "table",
        "--task",
        "vpush",
        "--mee-policies",
        s(&ckpt),
        "--methods",
        "random",
        "--shard",
        "0/2",
        "--out",
        s(&sharded),
    ]);
    assert!(e.contains("more shards than the table's 1 searches"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&dir2);
}
