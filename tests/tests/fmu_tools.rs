//! Every FMU we ship, checked by two independent real tools: FMPy's validation and
//! the FMU Manipulation Toolbox's conformity and semantic checks (`fmutool -check`),
//! both pinned in tests/requirements.txt.

use e2e::fixtures::fmpy_validate;
use e2e::packed_fmus;

#[test]
fn fmpy_finds_no_problems_in_any_fmu() {
    for fmu in packed_fmus() {
        let problems = fmpy_validate(&fmu);
        assert!(problems.is_empty(), "{}: {problems:?}", fmu.display());
    }
}

#[test]
fn fmutool_finds_every_fmu_compliant_with_no_semantic_error() {
    for fmu in packed_fmus() {
        e2e::fmutool_check(&fmu, "2");
        println!("{}: compliant, no semantic error", fmu.display());
    }
}
