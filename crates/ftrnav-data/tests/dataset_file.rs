//! The dataset file round-trips and refuses bad files.

use ftrnav_data::{DataError, Dataset, DatasetInfo, Sequence, SequenceMeta, Split};

fn sample() -> Dataset {
    let mut sequences = Vec::new();
    for i in 0..5u32 {
        let n = 3 + i as usize;
        let inputs =
            (0..n).map(|t| [5.0, 4.0 - t as f32 * 0.1, 3.0, 2.0, 1.0, 0.1 * i as f32, 0.01 * t as f32]).collect();
        let omega = (0..n).map(|t| 0.05 * t as f32 - 0.1).collect();
        let meta = SequenceMeta {
            episode: i,
            split: if i < 3 { Split::Train } else { Split::Test },
            ..SequenceMeta::example()
        };
        sequences.push(Sequence { meta, inputs, omega });
    }
    sequences.push(sequences[0].mirrored());
    Dataset { info: DatasetInfo { seed: 7, maps: vec!["empty".into()], ..Default::default() }, sequences }
}

#[test]
fn write_then_read_gives_the_same_dataset_and_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("d.mcap");
    let ds = sample();
    ds.write_mcap(&p).unwrap();
    let back = Dataset::read_mcap(&p).unwrap();
    // Test sequences were written where they stand; order within the file
    // is preserved.
    assert_eq!(back, ds);
    assert_eq!(back.digest(), ds.digest());
    let q = dir.path().join("e.mcap");
    back.write_mcap(&q).unwrap();
    assert_eq!(std::fs::read(&p).unwrap(), std::fs::read(&q).unwrap(), "writing is byte-deterministic");
    let st = back.stats(Split::Train);
    assert_eq!((st.sequences, st.mirrored, st.steps), (4, 1, 3 + 4 + 5 + 3));
    // d_L is 5 everywhere but in the mirrored copy, where it is d_R = 1.
    assert_eq!(st.columns[0][..2], [1.0, 5.0]);
    assert!((st.columns[0][2] - (12.0 * 5.0 + 3.0) / 15.0).abs() < 1e-9);
}

#[test]
fn truncated_files_are_refused_at_every_cut() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("d.mcap");
    sample().write_mcap(&p).unwrap();
    let bytes = std::fs::read(&p).unwrap();
    for cut in [0, 4, 8, 100, bytes.len() / 2, bytes.len() - 9, bytes.len() - 1] {
        let t = dir.path().join(format!("cut{cut}.mcap"));
        std::fs::write(&t, &bytes[..cut]).unwrap();
        let e = Dataset::read_mcap(&t).unwrap_err();
        assert!(matches!(e, DataError::Corrupt { .. }), "cut {cut}: {e}");
        assert!(e.to_string().contains(&format!("cut{cut}.mcap")), "{e}");
    }
}

#[test]
fn other_versions_and_other_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    // An MCAP that is not a dataset.
    let p = dir.path().join("other.mcap");
    let mut out = ftrnav_data::mcap_io::McapOut::new(false).unwrap();
    let ch = out.channel("/x", "x", "{}").unwrap();
    out.write(ch, 0, &serde_json::json!({"a": 1})).unwrap();
    out.finish_to(&p).unwrap();
    let e = Dataset::read_mcap(&p).unwrap_err().to_string();
    assert!(e.contains("not an ftrnav dataset"), "{e}");
    // Another version.
    let p = dir.path().join("v2.mcap");
    let mut out = ftrnav_data::mcap_io::McapOut::new(true).unwrap();
    out.metadata(
        "ftrnav.dataset",
        [("format_version".to_string(), "2".to_string()), ("info".to_string(), "{}".to_string())].into(),
    )
    .unwrap();
    out.finish_to(&p).unwrap();
    assert!(matches!(Dataset::read_mcap(&p).unwrap_err(), DataError::Version { found: 2, .. }));
    // Not MCAP at all, and a missing file.
    let p = dir.path().join("text.mcap");
    std::fs::write(&p, "hello, this is not mcap").unwrap();
    assert!(Dataset::read_mcap(&p).unwrap_err().to_string().contains("not an MCAP file"));
    assert!(matches!(Dataset::read_mcap(&dir.path().join("none.mcap")).unwrap_err(), DataError::Io { .. }));
}
