//! Record files: what is accepted and how a malformed one is refused (file, line,
//! column named).

// An integration test: helpers may unwrap and panic (clippy.toml allows it in #[test] only).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crash::record;

fn refused(text: &str) -> String {
    record::parse(text.as_bytes(), "r.csv")
        .unwrap_err()
        .to_string()
}

#[test]
fn comments_header_and_blank_lines() {
    let r = record::parse(
        b"# a comment\n\ntime [s], displacement [m]\n0, 0\n0.001, 1e-3\n\n0.002,0.0015\n",
        "r.csv",
    )
    .unwrap();
    assert_eq!(r.t, [0.0, 0.001, 0.002]);
    assert_eq!(r.x, [0.0, 1e-3, 0.0015]);
    // No header is needed either.
    assert_eq!(
        record::parse(b"0,0\n1,1\n2,4\n", "r.csv").unwrap().x,
        [0.0, 1.0, 4.0]
    );
}

#[test]
fn malformed_records_name_file_line_and_column() {
    assert_eq!(
        refused("t,x\n0,0\n0.001,abc\n0.002,0\n"),
        "r.csv, line 3, column 2: \"abc\" is not a finite number"
    );
    assert_eq!(
        refused("0,0\n0.001,nan\n0.002,0\n"),
        "r.csv, line 2, column 2: \"nan\" is not a finite number"
    );
    assert_eq!(
        refused("0,0\n,1\n0.002,0\n"),
        "r.csv, line 2, column 1: empty cell"
    );
    assert_eq!(
        refused("0,0\n0.001,0\n0.001,0\n"),
        "r.csv, line 3, column 1: time 0.001 s does not increase (the sample before is at 0.001 s)"
    );
    assert_eq!(
        refused("0,0\n0.002,0\n0.001,0\n"),
        "r.csv, line 3, column 1: time 0.001 s does not increase (the sample before is at 0.002 s)"
    );
    assert_eq!(
        refused("t,x\n0,0\n0.001,0\n"),
        "r.csv, line 3: the record ends after 2 samples; at least 3 are needed"
    );
    assert_eq!(
        refused("0,0,0\n"),
        "r.csv, line 1: 3 cells, expected 2 (time [s], displacement [m])"
    );
    assert_eq!(refused(""), "r.csv: the record is empty");
    assert_eq!(refused("# nothing\n"), "r.csv: the record is empty");
}

#[test]
fn a_missing_file_is_named() {
    let e = record::read(std::path::Path::new("/no/such/record.csv")).unwrap_err();
    assert!(
        e.message()
            .starts_with("/no/such/record.csv: cannot read: "),
        "{e}"
    );
}
