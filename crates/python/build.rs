//! Built by maturin (`PYO3_BUILD_EXTENSION_MODULE` set) the extension does not link libpython: the
//! interpreter that imports it provides the symbols. Built by plain `cargo test` the test and
//! example executables do link it; the rpath lets them find it at run time.

fn main() {
    pyo3_build_config::add_libpython_rpath_link_args();
}
