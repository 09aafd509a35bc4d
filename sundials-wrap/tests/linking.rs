//! The linked SUNDIALS is Debian's 6.4.1, not sundials-sys' vendored 7.x,
//! and the wrapper's matrix indexing matches SUNDIALS' own macros.

#[test]
fn linked_library_reports_6_4_1() {
    assert_eq!(sundials_wrap::library_version(), "6.4.1");
    assert_eq!(sundials_wrap::HEADER_VERSION, "6.4.1");
    assert_eq!(sundials_wrap::kernels_header_version(), "6.4.1");
}

#[test]
fn band_and_dense_indexing_match_sundials_macros() {
    use sundials_wrap::testing::index_mismatches;
    for &(n, u, l) in &[(1, 0, 0), (5, 1, 1), (9, 2, 3), (12, 4, 0), (12, 0, 5)] {
        assert_eq!(index_mismatches(n, Some((u, l))), 0, "band n={n} upper={u} lower={l}");
    }
    for n in [1, 4, 13] {
        assert_eq!(index_mismatches(n, None), 0, "dense n={n}");
    }
}
